"""Cost of one state check on states a search rejects: this tree against another (e.g. before a change), same run.

The fast checker counts every state it rejects by reason (and the pair of shapes of a
collision); this measures what that costs where it happens: on states sampled uniformly
in each robot's bounds (most of them rejected), in each shipped scene. Each tree is timed
in its own process, the trees alternating ``--rounds`` times; the table gives the median
over rounds of the median of 5 passes, per tree, and their ratio.

    python benchmarks/rejections.py [--against OTHER_TREE] [--states 2000] [--rounds 3] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CASES = [  # (label, scene file, robots moving or None for every task)
    ("tripod-cell: tripod_a", "tripod-cell.toml", ["tripod_a"]),
    ("tripod-cell: all 3", "tripod-cell.toml", None),
    ("stewart-window", "stewart-window.toml", None),
    ("delta-pair", "delta-pair.toml", None),
]

CHILD = r"""
import json, statistics, sys, time
import numpy as np
tree, scenes, n, cases = sys.argv[1], sys.argv[2], int(sys.argv[3]), json.loads(sys.argv[4])
sys.path.insert(0, tree)
from planner import SceneChecker, load_scene
import planner
assert planner.__file__.startswith(tree), planner.__file__
out = {}
for label, file, robots in cases:
    checker = SceneChecker(load_scene(f"{scenes}/{file}"), moving=robots)
    lo = np.concatenate([[r.bounds[l][0] for l in r.operational_labels] for r in checker.moving])
    hi = np.concatenate([[r.bounds[l][1] for l in r.operational_labels] for r in checker.moving])
    xs = np.random.default_rng(0).uniform(lo, hi, size=(n, len(lo)))
    valid = sum(checker.is_valid(x) for x in xs)
    runs = []
    for _ in range(5):
        t0 = time.perf_counter()
        for x in xs:
            checker.is_valid(x)
        runs.append((time.perf_counter() - t0) / n * 1e6)
    out[label] = {"us": statistics.median(runs), "rejected": 1 - valid / n}
print(json.dumps(out))
"""


def measure(tree: Path, states: int) -> dict:
    """One pass of every case in a fresh process importing ``tree``'s packages."""
    cases = json.dumps(CASES)
    run = subprocess.run([sys.executable, "-c", CHILD, str(tree), str(ROOT / "scenes"), str(states), cases],
                         capture_output=True, text=True, check=True, cwd="/")
    return json.loads(run.stdout.strip().splitlines()[-1])


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--against", type=Path, help="another source tree (e.g. an export of the commit before)")
    p.add_argument("--states", type=int, default=2000)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--json", help="write the results to this file")
    args = p.parse_args()
    trees = {"this tree": ROOT} | ({"other tree": args.against.resolve()} if args.against else {})
    samples: dict[str, list[dict]] = {name: [] for name in trees}
    for r in range(args.rounds):
        for name, tree in trees.items():
            print(f"round {r + 1}/{args.rounds}: {name} ({tree})", flush=True)
            samples[name].append(measure(tree, args.states))
    head = f"{'case':<24} {'rejected':>8} " + " ".join(f"{name + ' [us]':>16}" for name in trees)
    head += f" {'ratio':>7}" if len(trees) == 2 else ""
    print()
    print(head)
    print("-" * len(head))
    table = {}
    for label, _, _ in CASES:
        us = {name: statistics.median(s[label]["us"] for s in samples[name]) for name in trees}
        rejected = samples["this tree"][0][label]["rejected"]
        table[label] = {"rejected": rejected, **us}
        line = f"{label:<24} {rejected:>8.0%} " + " ".join(f"{us[name]:>16.2f}" for name in trees)
        if len(trees) == 2:
            line += f" {us['this tree'] / us['other tree']:>7.3f}"
        print(line)
    print(f"\nmedian over {args.rounds} rounds (trees alternating) of the median of 5 passes over "
          f"{args.states} states sampled in the bounds (seed 0); ratio = this tree / other tree")
    if args.json:
        Path(args.json).write_text(json.dumps({"table": table, "samples": samples}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
