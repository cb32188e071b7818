"""``python -m emotional_avatar <command>``: see ``emotional_avatar.cli``."""

import logging
import os
import sys
import traceback

from .cli import main


def leave(code: int) -> None:
    """Exit with ``code`` once output is flushed; under the bpy module, skip its C++ static destructors.

    bpy 4.5 as a module can hang forever in them at exit (after opening a .blend with a Python-expression
    driver, say); the test suite leaves the same way (tests/conftest.py). Every file is written by now.
    """
    if "bpy" not in sys.modules:
        sys.exit(code)
    logging.shutdown()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def run() -> int:
    """``main()``'s exit code, also for argparse's exits and for bugs (traceback printed, code 1)."""
    try:
        return int(main() or 0)
    except SystemExit as exc:                 # --help, usage errors
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except BaseException:                     # noqa: BLE001 - a bug: its traceback, then leave all the same
        traceback.print_exc()
        return 1


if __name__ == "__main__":
    leave(run())
