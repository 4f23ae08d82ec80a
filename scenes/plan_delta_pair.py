"""Plan the delta-pair scene through the Python API.

Two Delta robots hanging side by side from a frame swap the ends of a lane they
share: moved straight, their platforms and facing parallelogram bars would collide,
so one steps aside while the other passes. Both are planned together.

``python scenes/plan_delta_pair.py`` plans with seed 0, prints a summary (found, planning time,
path steps, smallest sigma of N, A, B per robot, smallest clearance) and writes
``delta-pair.trajectory.json``, the animation ``delta-pair.html`` and the plot
``delta-pair_margins.png`` into ``out/`` under the current directory; the scene file is
found beside this script. Import the module to call ``main(seed, time_limit, out_dir)``.
"""

from __future__ import annotations

from pathlib import Path

from planner import plan_and_write

SCENE = Path(__file__).resolve().parent / "delta-pair.toml"
"""The scene file, beside this script."""


def main(seed: int = 0, time_limit: float = 30.0, out_dir: str = "out") -> int:
    """Plan the scene, print a summary, write trajectory and outputs; 0 when a path was found, else 1."""
    return plan_and_write(SCENE, seed=seed, time_limit=time_limit, out=Path(out_dir) / f"{SCENE.stem}.trajectory.json")


if __name__ == "__main__":
    raise SystemExit(main())
