"""Plan the tasks of a scene with OMPL, re-validate the path, write trajectory, animation and plots.

The path is re-checked independently at 10x resolution before anything is written; a
path that fails is never presented as a solution.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..planning import plan_scene, write_trajectory
from ..scene import load_scene


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``parakin plan``."""
    p.add_argument("scene", metavar="SCENE", help="scene file (.toml)")
    p.add_argument("--planner", help="RRTConnect (default), RRT, RRTstar, BITstar, PRM, KPIECE1")
    p.add_argument("--time", type=float, help="time limit [s] (default: the scene's)")
    p.add_argument("--seed", type=int, help="random seed (default: the scene's)")
    p.add_argument("--mode", choices=("joint", "prioritized"),
                   help="robots together, or one after another in space-time (default: the scene's)")
    p.add_argument("--objective", choices=("length", "margin"), help="path length, or maximise the singularity margin")
    p.add_argument("--no-simplify", action="store_true", help="keep the raw planner path")
    p.add_argument("--out", help="trajectory file (default: out/<scene>.trajectory.json)")
    p.add_argument("--no-html", action="store_true", help="do not write the HTML animation")
    p.add_argument("--no-plots", action="store_true", help="do not write the plots")
    p.add_argument("--verbose", action="store_true", help="show OMPL's output")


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


def run(args: argparse.Namespace) -> int:
    """Run ``parakin plan``."""
    return plan_and_write(
        args.scene, planner=args.planner, time_limit=args.time, seed=args.seed, objective=args.objective,
        simplify=False if args.no_simplify else None, mode=args.mode, out=args.out,
        html=not args.no_html, plots=not args.no_plots, verbose=args.verbose,
    )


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
    t = outcome.timings
    v = traj["validation"]
    print(f"found a path with {traj['planner']} (seed {traj['seed']}, {traj['mode']} mode) in "
          f"{t['planning_s']:.2f} s (+{t['simplify_s']:.2f} s simplification); "
          f"{traj['stats']['validity_checks']} validity checks")
    duration = traj["robots"][0]["steps"][-1]["t"]
    print(f"  {len(traj['robots'][0]['steps'])} steps, {duration:.2f} s of motion")
    for name, s in v["min_sigma"].items():
        print(f"  {name:<12} min sigma along the path: N {s['N']:.3g}  A {s['A']:.3g}  B {s['B']:.3g}")
    print(f"  min clearance {v['min_clearance']:.4g} {scene.length_unit}")
    print(f"  re-validated independently: {v['checked_states']} states at {v['factor']}x resolution, "
          f"max|F| {v['max_residual']:.2g} ({t['validation_s']:.2f} s)")
    print(f"wrote {out}")
    if html or plots:
        from ..playback import write_outputs

        for path in write_outputs(traj, scene, out, html=html, plots=plots):
            print(f"wrote {path}")
    return 0
