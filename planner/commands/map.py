"""Draw a map of a singularity measure over a slice of a robot's operational space (PNG).

Example: ``parakin map 3sps-paper --slice z=5 --grid x=-10:50 y=-10:60`` (labels or their
unique component names). Dark regions are where the measure vanishes: the singular loci.
"""

from __future__ import annotations

import argparse

import numpy as np

from kinematics import Robot

from ..exceptions import PlannerError
from ..playback import plot_measure_map


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``parakin map``."""
    p.add_argument("robot", metavar="ROBOT", help="library name or robot file")
    p.add_argument("--slice", nargs="+", default=[], metavar="LABEL=VALUE",
                   help="fixed operational coordinates, e.g. platform.z=5 (default: the reference)")
    p.add_argument("--grid", nargs=2, metavar="LABEL=LO:HI", help="the two free coordinates and their ranges")
    p.add_argument("--measure", choices=("N", "A", "B", "min"), default="min")
    p.add_argument("--n", type=int, default=60, help="grid points per axis")
    p.add_argument("--out", default="out/map.png")


def _pair(text: str, what: str, labels: list[str]) -> tuple[str, str]:
    """LABEL=VALUE with LABEL an operational label ("platform.z") or its unique component ("z")."""
    if "=" not in text:
        raise PlannerError(f"{what} {text!r}: expected LABEL=VALUE")
    a, b = (t.strip() for t in text.split("=", 1))
    if a not in labels:
        short = [lab for lab in labels if lab.rsplit(".", 1)[-1] == a]
        if len(short) != 1:
            raise PlannerError(f"{what} {text!r}: {a!r} is not an operational coordinate; accepted: {labels}")
        a = short[0]
    return a, b


def run(args: argparse.Namespace) -> int:
    """Run ``parakin map``."""
    robot = Robot.load(args.robot)
    m = robot.model
    labels = [m.variables[i].label for i in m.operational]
    ref = {lab: float(robot.analysis.x[i]) for lab, i in zip(labels, m.operational, strict=True)}
    fixed = {}
    for s in args.slice:
        k, v = _pair(s, "--slice", labels)
        fixed[k] = float(v)
    if args.grid:
        grid = [_pair(g, "--grid", labels) for g in args.grid]
    else:
        free = [lab for lab in labels if lab not in fixed][:2]
        L = robot.mechanism.length_scale()
        grid = [(lab, f"{ref[lab] - L}:{ref[lab] + L}") for lab in free]
    axes = []
    for _, rng in grid:
        lo, hi = (float(v) for v in rng.split(":"))
        axes.append(np.linspace(lo, hi, args.n))
    for lab in labels:
        if lab not in fixed and lab not in (grid[0][0], grid[1][0]):
            fixed[lab] = ref[lab]
    out = plot_measure_map(robot, fixed, axes[0], axes[1], (grid[0][0], grid[1][0]), args.measure, args.out)
    print(f"wrote {out}")
    return 0
