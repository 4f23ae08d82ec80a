"""Compile shared steps into the disk cache in a process of its own (started by the runtime).

``python -m kinematics.kernels.compile_worker NAME ...`` compiles the named steps of
:mod:`kinematics.kernels.routines` (checked and recorded like any other compile); the
process that started it compiles the other steps meanwhile, then loads these from the cache.
"""

from __future__ import annotations

import sys


def main(names: list[str]) -> int:
    """Compile the steps ``names``; the exit status is 0 when all compiled."""
    from .runtime import compile_steps

    compile_steps(names)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
