"""Re-run the independent re-validation of a trajectory file; exit non-zero if anything fails.

Checks the scene file's content hash, then every state at FACTOR times the file's
resolution: closure, joint limits, singularity thresholds, working mode, collisions.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from pathlib import Path

from ..certify import TrajectoryFileError, read_trajectory, revalidate
from ..exceptions import PlannerError
from ..scene import load_scene


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``parakin validate``."""
    p.add_argument("trajectory", metavar="TRAJECTORY", help="trajectory file (.json)")
    p.add_argument("--scene", help="scene file (default: the one named in the trajectory)")
    p.add_argument("--factor", type=int, default=10, help="resolution factor (default 10)")


def run(args: argparse.Namespace) -> int:
    """Run ``parakin validate``."""
    data = read_trajectory(args.trajectory)
    scene_path = Path(args.scene or data["scene"])
    if not scene_path.is_file():
        raise TrajectoryFileError(f"{args.trajectory}: scene {str(scene_path)!r} not found (give --scene)")
    sha = hashlib.sha256(scene_path.read_bytes()).hexdigest()
    if sha != data["scene_sha256"]:
        raise PlannerError(f"{args.trajectory}: scene {str(scene_path)!r} changed since planning "
                           f"(sha256 {sha[:12]}..., the trajectory has {data['scene_sha256'][:12]}...)")
    if not data["found"]:
        print(f"{args.trajectory}: the trajectory is marked as not found", file=sys.stderr)
        return 1
    scene = load_scene(scene_path)

    def progress(i: int, n: int) -> None:
        if sys.stderr.isatty() and (i % 50 == 0 or i == n):
            print(f"\rvalidating {i}/{n} states", end="", file=sys.stderr, flush=True)

    report = revalidate(scene, data["robots"], factor=args.factor, progress=progress)
    if sys.stderr.isatty():
        print(file=sys.stderr)
    if report.ok:
        sig = ", ".join(f"{r}: N {s['N']:.3g} A {s['A']:.3g} B {s['B']:.3g}" for r, s in report.min_sigma.items())
        print(f"{args.trajectory}: VALID ({report.checked_states} states at {args.factor}x; min sigma {sig}; "
              f"min clearance {report.min_clearance:.4g} {scene.length_unit}; max|F| {report.max_residual:.2g})")
        return 0
    print(f"{args.trajectory}: INVALID ({len(report.problems)} problems shown)")
    for p in report.problems:
        print(f"  {p}")
    return 1
