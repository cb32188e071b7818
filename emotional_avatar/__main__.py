"""``python -m emotional_avatar <command>``: see ``emotional_avatar.cli``."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
