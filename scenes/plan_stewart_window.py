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

from planner.planning import plan_scene, write_trajectory
from planner.playback import write_outputs
from planner.scene import load_scene

SCENE = Path(__file__).resolve().parent / "stewart-window.toml"
"""The scene file, beside this script."""


def main(seed: int = 0, time_limit: float = 30.0, out_dir: str = "out") -> int:
    """Plan the scene, print a summary, write trajectory and outputs; 0 when a path was found, else 1."""
    scene = load_scene(SCENE)
    print(f"planning {scene.name}: {len(scene.robots)} robots, {len(scene.obstacles)} obstacles "
          f"(seed {seed}, at most {time_limit:g} s)")
    outcome = plan_scene(scene, seed=seed, time_limit=time_limit)
    planning_s = outcome.timings.get("planning_s", 0.0)
    if not outcome.found or outcome.trajectory is None:
        print(f"found: no ({planning_s:.2f} s of planning)")
        print(outcome.message)
        return 1
    traj = outcome.trajectory
    validation = traj["validation"]
    print(f"found: yes, in {planning_s:.2f} s of planning")
    print(f"path: {len(traj['robots'][0]['steps'])} steps, {traj['robots'][0]['steps'][-1]['t']:.2f} s of motion")
    for name, s in validation["min_sigma"].items():
        print(f"  {name:<12} min sigma  N {s['N']:.3g}  A {s['A']:.3g}  B {s['B']:.3g}")
    print(f"min clearance: {validation['min_clearance']:.4g} {scene.length_unit}")
    path = write_trajectory(outcome, Path(out_dir) / f"{SCENE.stem}.trajectory.json")
    print(f"wrote {path}")
    for written in write_outputs(traj, scene, path):
        print(f"wrote {written}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
