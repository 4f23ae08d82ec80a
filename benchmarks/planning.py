"""Planning benchmark: success rate, planning times and validity-check throughput per shipped scene.

For every shipped scene (every task planned jointly; tripod-octet also one robot after
another) and for the narrow passage of tripod-cell alone (tripod_a through its window, the
other robots at their starts), plan with N seeds with each checker, in the same run:

- ``compiled``: compiled kinematics and compiled collisions, each state in one compiled call
  (the default);
- ``fcl``: compiled kinematics and the previous collision path (enclosure pre-check, fcl's
  narrow phase), the checker before the compiled narrow phase;
- ``numpy``: the plain-numpy kinematics of the same semantics (lambdified F and E_k, Python
  Newton, numpy SVDs) with the fcl collision path, the baseline.

Prints a table: success, median and 90th-percentile search time, the simplification time,
the median wall time of the whole ``plan_scene`` (search, simplification, independent
re-validation), validity checks per second, and where the checker's time goes (kinematics,
singularity measures and collisions called one by one, and the one-call state checks).

    python benchmarks/planning.py [--seeds 20] [--fcl-seeds 20] [--baseline-seeds 5] [--octet-seeds 5]
                                  [--time 30] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path

# this folder holds benchmarks/kinematics.py, which must not shadow the kinematics package
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np  # noqa: E402

from planner import RobotChecker, SceneChecker, load_scene, plan_scene, task_vector  # noqa: E402
from planner.validity import SceneCollision  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASES = [  # (label, scene file, robots planned or None for every task, mode)
    ("tripod-cell: tripod_a window", "tripod-cell.toml", ["tripod_a"], "joint"),
    ("tripod-cell: all 3 robots", "tripod-cell.toml", None, "joint"),
    ("stewart-window", "stewart-window.toml", None, "joint"),
    ("delta-pair", "delta-pair.toml", None, "joint"),
    ("tripod-octet: joint", "tripod-octet.toml", None, "joint"),
    ("tripod-octet: prioritized", "tripod-octet.toml", None, "prioritized"),
]
IMPLS = {  # checker -> (kinematics backend, collision path)
    "compiled": ("compiled", "compiled"),
    "fcl": ("compiled", "fcl"),
    "numpy": ("numpy", "fcl"),
}


class Timers:
    """Wall time spent in the checker's stages, by wrapping them (benchmark only)."""

    def __init__(self) -> None:
        self.t = defaultdict(float)
        self.patched = []

    def wrap(self, owner, name, stage):
        original = getattr(owner, name)
        timers = self.t

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                timers[stage] += time.perf_counter() - t0

        setattr(owner, name, timed)
        self.patched.append((owner, name, original))

    def restore(self) -> None:
        for owner, name, original in reversed(self.patched):
            setattr(owner, name, original)
        self.patched.clear()


def percentile(values, q):
    return float(np.percentile(values, q)) if values else float("nan")


def run_case(label, scene, robots, mode, impl, seeds, time_limit):
    backend, collision = IMPLS[impl]
    rows = []
    for seed in range(seeds):
        timers = Timers()
        timers.wrap(SceneChecker, "is_valid", "is_valid")
        timers.wrap(RobotChecker, "solve_fast", "kinematics")
        timers.wrap(RobotChecker, "solve", "kinematics")
        timers.wrap(RobotChecker, "solve_step", "kinematics")
        timers.wrap(RobotChecker, "reference_measures", "singularity")
        timers.wrap(SceneCollision, "touches", "collision")
        timers.wrap(SceneCollision, "clearance", "collision")
        timers.wrap(SceneChecker, "_compiled_edge", "edges")
        try:
            t0 = time.perf_counter()
            out = plan_scene(scene, robots=robots, seed=seed, time_limit=time_limit, backend=backend,
                             collision=collision, mode=mode, factor=10)
            wall = time.perf_counter() - t0
        finally:
            timers.restore()
        checks = out.checker.n_checks if out.checker else 0  # prioritized: space-time checks are not counted here
        rows.append({
            "found": out.found, "search_s": out.timings.get("planning_s", float("nan")),
            "validation_s": out.timings.get("validation_s", float("nan")),
            "simplify_s": out.timings.get("simplify_s", 0.0), "wall_s": wall, "checks": checks,
            "is_valid_s": timers.t["is_valid"], "kinematics_s": timers.t["kinematics"],
            "singularity_s": timers.t["singularity"], "collision_s": timers.t["collision"],
            "fused_s": timers.t["is_valid"] if impl == "compiled" else 0.0, "edges_s": timers.t["edges"],
        })
    found = [r for r in rows if r["found"]]
    search = [r["search_s"] for r in found]
    # kinematics includes the singularity measures it calls (numpy checker): shares of their sum
    tot = sum(r["kinematics_s"] + r["collision_s"] + r["fused_s"] + r["edges_s"] for r in rows) or float("nan")
    sing = sum(r["singularity_s"] for r in rows)
    return {
        "case": label, "backend": impl, "seeds": seeds, "success": len(found),
        "wall_median_s": statistics.median([r["wall_s"] for r in found]) if found else float("nan"),
        "validation_median_s": statistics.median([r["validation_s"] for r in found]) if found else float("nan"),
        "search_median_s": statistics.median(search) if search else float("nan"),
        "search_p90_s": percentile(search, 90),
        "simplify_median_s": statistics.median([r["simplify_s"] for r in found]) if found else float("nan"),
        "checks_per_s": (sum(r["checks"] for r in rows) / sum(r["is_valid_s"] for r in rows)
                         if sum(r["is_valid_s"] for r in rows) > 0 else float("nan")),
        "share_kinematics": (sum(r["kinematics_s"] for r in rows) - sing) / tot,
        "share_singularity": sing / tot,
        "share_collision": sum(r["collision_s"] for r in rows) / tot,
        "share_fused": sum(r["fused_s"] for r in rows) / tot,
        "share_edges": sum(r["edges_s"] for r in rows) / tot,
    }


def single_state_us(scene, robot, impl, n=3000):
    """Median-of-5 time of one state check of ``robot`` alone near its start [us]."""
    backend, collision = IMPLS[impl]
    checker = SceneChecker(scene, moving=[robot], backend=backend, collision=collision)
    sr = scene.robot(robot)
    a, b = task_vector(sr, "start"), task_vector(sr, "goal")
    rng = np.random.default_rng(0)
    xs = [a + (b - a) * rng.uniform() for _ in range(n)]
    checker.is_valid(a)
    runs = []
    for _ in range(5):
        t0 = time.perf_counter()
        for x in xs:
            checker.is_valid(x)
        runs.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(runs)


def warm_up() -> None:
    """Compile (or load from the caches) every checker's code once, so that no timed run pays for it."""
    scene = load_scene(ROOT / "scenes" / "tripod-cell.toml")
    for backend, collision in IMPLS.values():
        checker = SceneChecker(scene, backend=backend, collision=collision)
        a = np.concatenate([task_vector(r, "start") for r in checker.moving])
        b = np.concatenate([task_vector(r, "goal") for r in checker.moving])
        checker.is_valid(a)
        checker.check_motion(a, a + 0.05 * (b - a))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--fcl-seeds", type=int, default=None, help="seeds of the fcl checker (default: --seeds)")
    p.add_argument("--baseline-seeds", type=int, default=5)
    p.add_argument("--octet-seeds", type=int, default=5, help="seeds per checker of the tripod-octet cases")
    p.add_argument("--time", type=float, default=30.0, help="time limit per plan [s]")
    p.add_argument("--cases", help="only the cases whose label contains this text")
    p.add_argument("--json", help="write the rows to this file")
    args = p.parse_args()
    seeds = {"compiled": args.seeds, "fcl": args.seeds if args.fcl_seeds is None else args.fcl_seeds,
             "numpy": args.baseline_seeds}
    warm_up()
    results = []
    for label, file, robots, mode in CASES:
        path = ROOT / "scenes" / file
        if args.cases and args.cases not in label:
            continue
        if not path.is_file():
            print(f"skipping {label}: {path} not found")
            continue
        scene = load_scene(path)
        for impl, n in seeds.items():
            n = min(n, args.octet_seeds) if "octet" in label else n
            if n <= 0 or ("octet" in label and impl == "numpy"):
                continue
            print(f"{label} [{impl}] x{n} ...", flush=True)
            results.append(run_case(label, scene, robots, mode, impl, n, args.time))
    scene = load_scene(ROOT / "scenes" / "tripod-cell.toml")
    single = {b: single_state_us(scene, "tripod_a", b, n=3000 if b != "numpy" else 300) for b in IMPLS}
    print_table(results, single)
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": results, "single_state_us": single}, indent=1))
    return 0


def print_table(results: list[dict], single: dict[str, float]) -> None:
    head = (f"{'case':<30} {'checker':<9} {'solved':>7} {'median s':>9} {'p90 s':>8} {'simplify s':>10} "
            f"{'wall s':>7} {'reval s':>7} {'checks/s':>10} {'kin':>5} {'sing':>5} {'coll':>5} {'fused':>5} "
            f"{'edges':>5}")
    print()
    print(head)
    print("-" * len(head))
    for r in results:
        print(f"{r['case']:<30} {r['backend']:<9} {r['success']:>3}/{r['seeds']:<3} {r['search_median_s']:>9.3f} "
              f"{r['search_p90_s']:>8.3f} {r['simplify_median_s']:>10.3f} {r['wall_median_s']:>7.2f} "
              f"{r['validation_median_s']:>7.2f} {r['checks_per_s']:>10.0f} "
              f"{r['share_kinematics']:>5.0%} {r['share_singularity']:>5.0%} {r['share_collision']:>5.0%} "
              f"{r['share_fused']:>5.0%} {r['share_edges']:>5.0%}")
    print()
    print("wall: the whole plan_scene (search, simplification, steps, independent re-validation); reval: the latter.")
    print("kin/sing/coll: share of the checker's time in kinematics, singularity measures and collisions")
    print("(the compiled kernels fuse the singularity measures into the inverse kinematics: counted in kin);")
    print("fused: the one-call state checks (kinematics and collisions together); edges: the one-call motion")
    print("checks (compiled checker only; the others walk motions through the separate calls).")
    print("one 3-SPS state check in tripod-cell (tripod_a alone): " + ", ".join(
        f"{k} {v:.1f} us ({1e6 / v:.0f} checks/s)" for k, v in single.items()))
    for label in dict.fromkeys(r["case"] for r in results):
        by = {r["backend"]: r for r in results if r["case"] == label}
        c = by.get("compiled")
        if not c or not c["search_median_s"] > 0:
            continue
        ratios = [f"{k}/compiled = {by[k]['search_median_s'] / c['search_median_s']:.1f}x"
                  for k in ("fcl", "numpy") if k in by and by[k]["search_median_s"] > 0]
        if ratios:
            print(f"{label}: median search time " + ", ".join(ratios))


if __name__ == "__main__":
    raise SystemExit(main())
