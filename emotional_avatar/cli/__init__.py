"""Command-line interface: ``python -m emotional_avatar <command> [options]``.

Each command is a module here with ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int``. Add a command by adding its module name to ``COMMANDS``.
Errors the user can act on (``AvatarError``) become one line on stderr and exit code 2;
anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from ..errors import AvatarError

COMMANDS = ["setup", "info", "demo", "analyze", "calibrate", "register", "import_asset", "bake", "record"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m emotional_avatar",
        description="Emotional Avatar: webcam expressions onto a Blender avatar.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        module = importlib.import_module(f".{name}", __name__)
        command = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(command)
        command.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except AvatarError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
