"""Design-study benchmark: designs per second on 1 and 2 local Dask workers, the Dask path's overhead, the first design.

A study of the paper's 3-SPS alone (base side, base point 3 and the stroke varied; N
Sobol' designs; the workspace on a 20 x 20 x 20 grid with the margins over it, and the
task planned with 3 seeds) is run three times in this process, in one window: as a plain
loop (:class:`planner.studies.LoopEngine`), then on a local Dask cluster of 1 and of 2
worker processes. Printed: wall time and designs per second of each (the cluster's start
apart, and the Pareto plot), the speed-up of 2 workers over 1, the Dask path's overhead per design against
the loop (time outside the designs' own measurement, over the designs' time), the speed-up
2 processes of a fixed workload get on this machine just before and after (the ceiling
while other work shares the cores), and the
first design of a fresh worker (its compiled code loaded from the disk cache, or compiled
with ``--cold``) against the median of the others (the loop's first design runs in this
process, already warmed by reading the study). The three runs' rows must agree on every
column that does not depend on time.

    python benchmarks/sweep.py [--designs 200] [--resolution 20] [--seeds 3] [--cold] [--json FILE]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

# this folder holds benchmarks/kinematics.py, which must not shadow the kinematics package
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from planner.studies import TIMING_COLUMNS, DaskEngine, LoopEngine, load_study, run_study  # noqa: E402

STUDY = """name = "sweep-benchmark"
[robot]
name = "tripod"
model = "3sps-paper"
thresholds = {{ N = 0.05, A = 0.05, B = 0.05 }}
bounds = {{ "platform.x" = [-10, 50], "platform.y" = [-10, 60], "platform.z" = [5, 60] }}
[robot.task]
start = {{ "platform.x" = 14, "platform.y" = 25, "platform.z" = 20 }}
goal = {{ "platform.x" = 25, "platform.y" = 30, "platform.z" = 45 }}
[design]
method = "sobol"
samples = {designs}
seed = 0
[[parameters]]
name = "side"
robot = "tripod"
parameter = "side"
range = [40.0, 60.0]
[[parameters]]
name = "hx"
robot = "tripod"
parameter = "hx"
range = [35.0, 50.0]
[[parameters]]
name = "stroke_max"
robot = "tripod"
parameter = "stroke_max"
range = [60.0, 90.0]
[metrics.workspace]
resolution = {resolution}
[metrics.margins]
[metrics.plan]
seeds = {seeds}
time = 10.0
"""


def _spin(n: int) -> float:
    """A fixed pure-Python workload; its wall time [s]."""
    t0 = time.perf_counter()
    x = 0.0
    for i in range(n):
        x += (i % 7) * 0.5
    return time.perf_counter() - t0


def parallel_ceiling(n: int = 20_000_000) -> float:
    """How much faster 2 processes finish 2 copies of a fixed workload than 1 process finishes 1, on this machine now.

    The speed-up 2 workers can reach while other work shares the cores: 2.0 on two idle cores.
    """
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(2) as pool:
        pool.map(_spin, [1000, 1000])  # started
        one = pool.apply(_spin, (n,))
        t0 = time.perf_counter()
        pool.map(_spin, [n, n], chunksize=1)
        two = time.perf_counter() - t0
    return 2 * one / two


def rows_of(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def measure(label: str, study, out: Path, engine) -> dict:
    """One run of the study on ``engine`` (entered here; its start timed apart)."""
    t0 = time.perf_counter()
    with engine:
        started = time.perf_counter()
        run = run_study(study, out, engine, restart=True)
    wall = run.measuring  # the designs measured and results.csv written, without the Pareto plot
    rows = rows_of(run.csv)
    work = sum(float(r["seconds"]) for r in rows if r["seconds"])
    firsts = {}
    for r in rows:  # each worker's first design (its process's first: loading or compiling the kernels)
        firsts.setdefault(r["worker"], r)
    first = [float(r["seconds"]) for r in firsts.values()]
    rest = [float(r["seconds"]) for r in rows if r not in firsts.values()]
    return {"label": label, "workers": engine.workers, "start_s": started - t0, "wall_s": wall,
            "designs": len(rows), "designs_per_s": len(rows) / wall, "work_s": work,
            "outside_s": wall * engine.workers - work, "first_design_s": statistics.median(first),
            "other_design_median_s": statistics.median(rest) if rest else None,
            "statuses": run.statuses, "rows": rows}


def main(designs: int, resolution: int, seeds: int, cold: bool, json_path: str | None) -> None:
    tmp = Path(tempfile.mkdtemp(prefix="parakin-sweep-bench-"))
    path = tmp / "study.toml"
    path.write_text(STUDY.format(designs=designs, resolution=resolution, seeds=seeds), encoding="utf-8")
    study = load_study(path)
    ceiling = [parallel_ceiling()]
    runs = [measure("loop in one process", study, tmp / "loop", LoopEngine())]
    for n in (1, 2):
        label = f"local Dask, {n} worker{'s' if n > 1 else ''}"
        cache = str(tmp / f"cache{n}") if cold else None
        runs.append(measure(label, study, tmp / f"dask{n}", DaskEngine(workers=n, cache_dir=cache)))
    ceiling.append(parallel_ceiling())
    steady = [[{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in run["rows"]] for run in runs]
    agree = all(s == steady[0] for s in steady[1:])
    loop, one, two = runs
    # the Dask path's cost per design beyond the loop's, over a design's own time (1 worker: same work in both)
    overhead = (one["outside_s"] - loop["outside_s"]) / one["work_s"]
    summary = {"designs": designs, "resolution": resolution, "seeds": seeds, "cold": cold,
               "load_average": os.getloadavg(), "rows_agree": agree, "parallel_ceiling_before_after": ceiling,
               "speedup_2_over_1": two["designs_per_s"] / one["designs_per_s"], "dask_overhead_fraction": overhead,
               "runs": [{k: v for k, v in r.items() if k != "rows"} for r in runs]}
    print(f"{designs} designs of a 3-SPS: workspace {resolution}^3 + margins, plan {seeds} seeds; load average "
          f"{', '.join(f'{x:.2f}' for x in summary['load_average'])}")
    print(f"{'engine':24s} {'start [s]':>9s} {'wall [s]':>9s} {'designs/s':>10s} {'outside designs [s]':>20s} "
          f"{'first design [s]':>17s} {'other designs, median [s]':>26s}")
    for r in runs:
        print(f"{r['label']:24s} {r['start_s']:9.2f} {r['wall_s']:9.1f} {r['designs_per_s']:10.3f} "
              f"{r['outside_s']:20.2f} {r['first_design_s']:17.3f} {r['other_design_median_s'] or 0:26.3f}")
    print(f"speed-up, 2 workers over 1: {summary['speedup_2_over_1']:.2f}x (2 processes of a fixed workload on this "
          f"machine, before and after: {ceiling[0]:.2f}x, {ceiling[1]:.2f}x); Dask path overhead per design against "
          f"the loop: {100 * overhead:.2f} % of the designs' time; rows of the three runs agree: {agree}")
    if json_path:
        Path(json_path).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {json_path}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=200)
    parser.add_argument("--resolution", type=int, default=20, help="workspace grid points per coordinate")
    parser.add_argument("--seeds", type=int, default=3, help="planning seeds per design")
    parser.add_argument("--cold", action="store_true", help="workers use an empty kernel cache (compile first)")
    parser.add_argument("--json", metavar="FILE")
    args = parser.parse_args()
    main(args.designs, args.resolution, args.seeds, args.cold, args.json)
