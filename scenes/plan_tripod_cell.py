"""Plan the default scene, tripod-cell, through the Python API.

Two 3-SPS tripods lift their platform points from under a perforated plate up through
their windows, while a Gough-Stewart platform moves and turns its platform next to a
rock; a table stands between the robots. The three robots are planned together.

``python scenes/plan_tripod_cell.py`` plans with seed 0, prints a summary (found, planning time,
path steps, smallest sigma of N, A, B per robot, smallest clearance) and writes
``tripod-cell.trajectory.json``, the animation ``tripod-cell.html`` and the plot
``tripod-cell_margins.png`` into ``out/`` under the current directory; the scene file is
found beside this script. Import the module to call ``main(seed, time_limit, out_dir)``.
"""

from __future__ import annotations

from pathlib import Path

from planner import plan_and_write

SCENE = Path(__file__).resolve().parent / "tripod-cell.toml"
"""The scene file, beside this script."""


def main(seed: int = 0, time_limit: float = 60.0, out_dir: str = "out") -> int:
    """Plan the scene, print a summary, write trajectory and outputs; 0 when a path was found, else 1."""
    return plan_and_write(SCENE, seed=seed, time_limit=time_limit, out=Path(out_dir) / f"{SCENE.stem}.trajectory.json")


if __name__ == "__main__":
    raise SystemExit(main())
