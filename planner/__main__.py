"""``python -m planner``: the ``parakin`` command line."""

import sys

from .commands.cli import main

if __name__ == "__main__":
    sys.exit(main())
