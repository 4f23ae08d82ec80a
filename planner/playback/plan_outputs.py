"""Planning a scene file end to end: plan, re-validate, print a summary, write trajectory, animation and plots.

What ``parakin plan`` and the scripts in ``scenes/`` run.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..certify import plan_scene, write_trajectory
from ..scene import load_scene
from .scene_view import write_outputs


class Progress:
    """One status line on the terminal (stderr), rewritten in place."""

    def __init__(self) -> None:
        self.tty = sys.stderr.isatty()
        self.last = 0.0

    def __call__(self, stage: str, elapsed: float, count: int) -> None:
        now = time.perf_counter()
        if now - self.last < 0.2:
            return
        self.last = now
        unit = "validity checks" if stage == "planning" else "states"
        line = f"{stage}: {elapsed:6.1f} s, {count} {unit}"
        if self.tty:
            print(f"\r{line:<60}", end="", file=sys.stderr, flush=True)

    def done(self) -> None:
        if self.tty:
            print("\r" + " " * 60 + "\r", end="", file=sys.stderr, flush=True)


def plan_and_write(
    scene_path: str | Path,
    *,
    planner: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    objective: str | None = None,
    simplify: bool | None = None,
    mode: str | None = None,
    out: str | Path | None = None,
    html: bool = True,
    plots: bool = True,
    verbose: bool = False,
) -> int:
    """Plan a scene file, print a summary, write the trajectory (and HTML, plots); 0 when found, else 1.

    The trajectory goes to ``out`` (default ``out/<scene>.trajectory.json``), the HTML
    animation and the margin plot beside it. Options left None take the scene's
    ``[planning]`` settings.
    """
    scene = load_scene(scene_path)
    print(f"planning {scene.name}: {len(scene.robots)} robots, {len(scene.obstacles)} obstacles", flush=True)
    progress = Progress()
    outcome = plan_scene(
        scene, planner=planner, time_limit=time_limit, seed=seed, simplify=simplify, objective=objective,
        progress=progress, verbose=verbose, mode=mode,
    )
    progress.done()
    if not outcome.found:
        print(f"no solution: {outcome.message}")
        return 1
    traj = outcome.trajectory
    out = Path(out or f"out/{Path(scene_path).stem}.trajectory.json")
    write_trajectory(outcome, out)
    _print_summary(traj, outcome.timings, scene.length_unit)
    print(f"wrote {out}")
    if html or plots:
        for path in write_outputs(traj, scene, out, html=html, plots=plots):
            print(f"wrote {path}")
    return 0


def _print_summary(traj: dict, t: dict[str, float], length_unit: str) -> None:
    v = traj["validation"]
    print(f"found a path with {traj['planner']} (seed {traj['seed']}, {traj['mode']} mode) in "
          f"{t['planning_s']:.2f} s (+{t['simplify_s']:.2f} s simplification); "
          f"{traj['stats']['validity_checks']} validity checks")
    duration = traj["robots"][0]["steps"][-1]["t"]
    print(f"  {len(traj['robots'][0]['steps'])} steps, {duration:.2f} s of motion")
    for name, s in v["min_sigma"].items():
        print(f"  {name:<12} min sigma along the path: N {s['N']:.3g}  A {s['A']:.3g}  B {s['B']:.3g}")
    print(f"  min clearance {v['min_clearance']:.4g} {length_unit}")
    print(f"  re-validated independently: {v['checked_states']} states at {v['factor']}x resolution, "
          f"max|F| {v['max_residual']:.2g} ({t['validation_s']:.2f} s)")
