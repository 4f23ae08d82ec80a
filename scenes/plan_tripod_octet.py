"""Plan the tripod-octet scene through the Python API.

Eight 3-SPS tripods, in two rows of four, 0.7 m apart, share one plate with a window over
each; every tripod lifts its platform point from under the plate up through its window,
where its three legs only just fit (tripod-cell's passage, eight times). The scene
measures how planning scales with the number of robots; the eight are planned together
(pass ``mode="prioritized"`` to ``plan_and_write`` to plan them one after another).

``python scenes/plan_tripod_octet.py`` plans with seed 0, prints a summary (found, planning time,
path steps, smallest sigma of N, A, B per robot, smallest clearance) and writes
``tripod-octet.trajectory.json``, the animation ``tripod-octet.html`` and the plot
``tripod-octet_margins.png`` into ``out/`` under the current directory; the scene file is
found beside this script. Import the module to call ``main(seed, time_limit, out_dir)``.
"""

from __future__ import annotations

from pathlib import Path

from planner import plan_and_write

SCENE = Path(__file__).resolve().parent / "tripod-octet.toml"
"""The scene file, beside this script."""


def main(seed: int = 0, time_limit: float = 30.0, out_dir: str = "out") -> int:
    """Plan the scene, print a summary, write trajectory and outputs; 0 when a path was found, else 1."""
    return plan_and_write(SCENE, seed=seed, time_limit=time_limit, out=Path(out_dir) / f"{SCENE.stem}.trajectory.json")


if __name__ == "__main__":
    raise SystemExit(main())
