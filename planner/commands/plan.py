"""Plan the tasks of a scene with OMPL, re-validate the path, write trajectory, animation and plots.

The path is re-checked independently at 10x resolution before anything is written; a
path that fails is never presented as a solution.
"""

from __future__ import annotations

import argparse

from ..playback import plan_and_write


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


def run(args: argparse.Namespace) -> int:
    """Run ``parakin plan``."""
    return plan_and_write(
        args.scene, planner=args.planner, time_limit=args.time, seed=args.seed, objective=args.objective,
        simplify=False if args.no_simplify else None, mode=args.mode, out=args.out,
        html=not args.no_html, plots=not args.no_plots, verbose=args.verbose,
    )
