"""``python -m planner.cli``: the ``parakin`` command line, defined in :mod:`planner.commands.cli`."""

from __future__ import annotations

import sys

from .commands.cli import main

__all__ = ["main"]

if __name__ == "__main__":
    sys.exit(main())
