"""Diagnose a scene: every robot's kinematic status and collisions at its task's start and goal.

Prints, per robot, whether the closure is solved, limits respected, the sigma of N, A, B,
and every colliding or closest pair by name.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from ..planning import task_vector
from ..scene import load_scene
from ..validity import SceneChecker


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``parakin check``."""
    p.add_argument("scene", metavar="SCENE", help="scene file (.toml)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def check_scene(path: str) -> dict:
    """The report of ``parakin check --json`` as a dict."""
    scene = load_scene(path)
    checker = SceneChecker(scene)
    report = {"scene": str(path), "robots": []}
    per_robot = {r.name: {"name": r.name} for r in checker.moving}
    for which in ("start", "goal"):
        x = np.concatenate([task_vector(r, which) for r in checker.moving]) if checker.moving else np.zeros(0)
        for d in checker.diagnose(x):
            per_robot[d["name"]][which] = {k: v for k, v in d.items() if k != "name"}
    report["robots"] = list(per_robot.values())
    report["static_robots"] = [r.name for r in scene.robots if r not in checker.moving]
    return report


def run(args: argparse.Namespace) -> int:
    """Run ``parakin check``; exit status 1 when a start or goal is invalid."""
    report = check_scene(args.scene)
    ok = all(r[w]["valid"] for r in report["robots"] for w in ("start", "goal"))
    if args.json:
        print(json.dumps(report, indent=2))
        return 0 if ok else 1
    print(f"scene {args.scene}")
    for r in report["robots"]:
        for w in ("start", "goal"):
            d = r[w]
            status = "valid" if d["valid"] else "INVALID"
            s = d["sigma"]
            print(f"  {r['name']:<12} {w:<5} {status:<8} sigma N {s['N']:.3g}  A {s['A']:.3g}  B {s['B']:.3g}  "
                  f"clearance {d['clearance']:.4g} ({' - '.join(d['closest_pair'])})")
            for reason in d["reasons"]:
                print(f"      {reason}")
    if report["static_robots"]:
        print(f"  robots without a task (obstacles at their reference): {', '.join(report['static_robots'])}")
    return 0 if ok else 1
