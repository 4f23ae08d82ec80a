"""Plan the stewart-window scene through the Python API.

A Gough-Stewart platform (6-UPS) lifts its platform from under a thick plate to above
it, through a slot narrower than the platform disc but wide enough for the legs: the
platform gets through only tilted about y (by roughly 15 deg or more) and levels again
above the plate.

``python scenes/plan_stewart_window.py`` plans with seed 0, prints a summary (found, planning time,
path steps, smallest sigma of N, A, B per robot, smallest clearance) and writes
``stewart-window.trajectory.json``, the animation ``stewart-window.html`` and the plot
``stewart-window_margins.png`` into ``out/`` under the current directory; the scene file is
found beside this script. Import the module to call ``main(seed, time_limit, out_dir)``.
"""

from __future__ import annotations

from pathlib import Path

from planner import plan_and_write

SCENE = Path(__file__).resolve().parent / "stewart-window.toml"
"""The scene file, beside this script."""


def main(seed: int = 0, time_limit: float = 30.0, out_dir: str = "out") -> int:
    """Plan the scene, print a summary, write trajectory and outputs; 0 when a path was found, else 1."""
    return plan_and_write(SCENE, seed=seed, time_limit=time_limit, out=Path(out_dir) / f"{SCENE.stem}.trajectory.json")


if __name__ == "__main__":
    raise SystemExit(main())
