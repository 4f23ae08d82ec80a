"""parakin benchmark writes OMPL's benchmark log; OMPL's own converter turns it into a Planner Arena database."""

from __future__ import annotations

import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
from export_scene import ONE_TRIPOD

from planner import load_scene
from planner.commands.cli import main
from planner.export import PLANNER_STATUSES, RUN_PROPERTIES, ExportError, benchmark_log, log_text, run_benchmark


def converter() -> str:
    """The ompl_benchmark_statistics console script of the ompl wheel (beside this Python, else on PATH)."""
    here = Path(sys.executable).with_name("ompl_benchmark_statistics")
    found = str(here) if here.exists() else shutil.which("ompl_benchmark_statistics")
    assert found, "the ompl wheel's ompl_benchmark_statistics script is missing"
    return found


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    path = tmp_path_factory.mktemp("bench") / "one.toml"
    path.write_text(ONE_TRIPOD, encoding="utf-8")
    return load_scene(path)


def test_log_becomes_a_planner_arena_database(scene, tmp_path):
    """Two planners x two seeded runs: the converter reads every run back, with parakin's own properties."""
    result = run_benchmark(scene, ["RRTConnect", "RRT"], 2, time_limit=5.0)
    log = tmp_path / "one.log"
    log.write_text(log_text(benchmark_log(result, "0.1.0")), encoding="utf-8")
    db = tmp_path / "one.db"
    done = subprocess.run([converter(), str(log), "-d", str(db)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    con = sqlite3.connect(db)
    con.row_factory = sqlite3.Row
    exp = con.execute("SELECT * FROM experiments").fetchone()
    assert (exp["name"], exp["runcount"], exp["timelimit"], exp["seed"]) == ("one-tripod", 2, 5.0, "3")
    assert exp["version"] == "parakin 0.1.0" and exp["robots"] == 1
    runs = con.execute("SELECT plannerConfigs.name AS planner, runs.* FROM runs JOIN plannerConfigs "
                       "ON runs.plannerid = plannerConfigs.id ORDER BY runs.id").fetchall()
    assert [(r["planner"], r["seed"]) for r in runs] == [("geometric_RRTConnect", 3), ("geometric_RRTConnect", 4),
                                                         ("geometric_RRT", 3), ("geometric_RRT", 4)]
    columns = set(runs[0].keys())
    assert {"time", "memory", "status", "solved", "revalidated", "min_sigma_A", "min_clearance",
            "correct_solution_strict", "simplified_solution_length"} <= columns
    rows = result.rows["RRTConnect"] + result.rows["RRT"]
    for r, row in zip(runs, rows, strict=True):
        assert r["revalidated"] == 1 and r["solved"] == 1
        assert r["status"] == PLANNER_STATUSES.index("Exact solution")
        assert r["min_sigma_A"] == pytest.approx(row["min sigma_A"], rel=1e-12) and r["min_sigma_A"] >= 0.05
        assert r["min_clearance"] == pytest.approx(row["min clearance"], rel=1e-12) and r["min_clearance"] > 0
        assert r["time"] == pytest.approx(row["time"], rel=1e-12)
        assert r["solution_length"] is None  # simplified runs report the simplified path only
    statuses = [e["description"] for e in con.execute("SELECT * FROM enums WHERE name = 'status' ORDER BY value")]
    assert statuses == list(PLANNER_STATUSES)


def test_invalid_start_is_reported_as_ompls_status(scene):
    """A start parakin refuses is a run with status Invalid start, not solved, not revalidated."""
    from dataclasses import replace

    sr = scene.robots[0]
    bad = replace(sr, task=replace(sr.task, start={**sr.task.start, "platform.z": 1.0}))
    result = run_benchmark(replace(scene, robots=(bad,)), ["RRTConnect"], 1, time_limit=1.0)
    (row,) = result.rows["RRTConnect"]
    assert row["status"] == PLANNER_STATUSES.index("Invalid start")
    assert row["solved"] is False and row["revalidated"] is False and row["time"] is None


def test_benchmark_command_writes_the_log(scene, tmp_path, capsys):
    """parakin benchmark prints a summary and writes a log whose run properties are the declared ones."""
    log = tmp_path / "cli.log"
    assert main(["benchmark", str(scene.path), "--planners", "RRTConnect", "--runs", "2", "--time", "5",
                 "--log", str(log)]) == 0
    out = capsys.readouterr().out
    assert "RRTConnect" in out and "2/2" in out
    lines = log.read_text().splitlines()
    i = lines.index(f"{len(RUN_PROPERTIES)} properties for each run")
    assert lines[i + 1:i + 1 + len(RUN_PROPERTIES)] == [f"{n} {t}" for n, t in RUN_PROPERTIES]
    assert lines[i + 1 + len(RUN_PROPERTIES)] == "2 runs"
    assert lines[-1] == "."
    assert main(["benchmark", str(scene.path), "--runs", "0", "--log", str(tmp_path / "no.log")]) == 2
    assert "--runs must be a whole number >= 1, got 0" in capsys.readouterr().err
    assert not (tmp_path / "no.log").exists()
    with pytest.raises(ExportError, match="at least one planner"):
        run_benchmark(scene, [], 1)
