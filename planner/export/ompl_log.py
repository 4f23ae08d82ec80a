"""OMPL's benchmark log format, which ``ompl_benchmark_statistics`` turns into a Planner Arena database.

The grammar is OMPL's (``doc/markdown/benchmark.md``): a preamble (library and version,
experiment name and numeric properties, host, date, the setup and CPU as multi-line
strings, seed, time and memory limits, runs per planner, total time, the ``status`` enum,
the number of planners), then per planner its name, its common properties, its run
properties as ``name TYPE`` lines and one line of ``value; `` fields per run, ended by a
line ``.``. Types are REAL, INTEGER, BOOLEAN (written 1 / 0) and ENUM (the index of a
value of an enum of the preamble); a value that was not measured is left empty.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from .files import ExportError

__all__ = ["PLANNER_STATUSES", "PROPERTY_TYPES", "BenchmarkLog", "log_text"]

PLANNER_STATUSES = ("Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type", "Timeout",
                    "Approximate solution", "Exact solution", "Crash", "Abort", "Infeasible")
"""The values of the ``status`` enum, in the order of OMPL's ``PlannerStatus::StatusType`` (so the numbers agree)."""

PROPERTY_TYPES = ("REAL", "INTEGER", "BOOLEAN", "ENUM")


@dataclass(frozen=True)
class BenchmarkLog:
    """Everything a log states."""

    library: str
    """Name of the library that ran the experiment."""
    version: str
    """Its version."""
    experiment: str
    """Experiment name (no line breaks)."""
    host: str
    date: str
    setup: str
    """Multi-line description of the problem and settings."""
    cpuinfo: str
    seed: int
    time_limit: float
    """[s] per run."""
    memory_limit: float
    """[MB] per run (inf: none)."""
    runs_per_planner: int
    total_time: float
    """[s] spent collecting the data."""
    properties: Sequence[tuple[str, str]]
    """Run properties (name, TYPE), in column order."""
    runs: Mapping[str, Sequence[Mapping[str, object]]]
    """Planner name -> its runs, each a property name -> value (missing or None: not measured)."""
    experiment_properties: Sequence[tuple[str, str, float]] = ()
    """(name, INTEGER or REAL, value)."""
    planner_settings: Mapping[str, Mapping[str, str]] = field(default_factory=dict)
    """Planner name -> its common properties."""


def _single_line(text: str, what: str) -> str:
    if not text or "\n" in text or "\r" in text:
        raise ExportError(f"benchmark log: {what} must be a non-empty single line, got {text!r}")
    return text


def _value(value: object, kind: str, name: str) -> str:
    """One run value as the log writes it (empty when not measured)."""
    if value is None:
        return ""
    if kind == "BOOLEAN":
        return "1" if value else "0"
    if kind in ("INTEGER", "ENUM"):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ExportError(f"benchmark log: property {name!r} ({kind}) needs an integer, got {value!r}")
        return str(value)
    v = float(value)
    if math.isnan(v):
        return "nan"
    return ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)


def log_text(log: BenchmarkLog) -> str:
    """The log's text."""
    for name, kind in log.properties:
        if kind not in PROPERTY_TYPES or not name or ";" in name or "\n" in name:
            raise ExportError(f"benchmark log: run property {name!r} {kind!r}: the name must be one line without "
                              f"';' and the type one of {list(PROPERTY_TYPES)}")
    lines = [f"{_single_line(log.library, 'library')} version {_single_line(log.version, 'version')}",
             f"Experiment {_single_line(log.experiment, 'experiment name')}",
             f"{len(log.experiment_properties)} experiment properties"]
    lines += [f"{name} {kind} = {value!r}" for name, kind, value in log.experiment_properties]
    lines += [f"Running on {_single_line(log.host, 'host')}", f"Starting at {_single_line(log.date, 'date')}",
              "<<<|", *log.setup.rstrip("\n").splitlines(), "|>>>", "<<<|", *log.cpuinfo.rstrip("\n").splitlines(),
              "|>>>", f"{log.seed} is the random seed", f"{log.time_limit!r} seconds per run",
              f"{_value(log.memory_limit, 'REAL', 'memory limit')} MB per run",
              f"{log.runs_per_planner} runs per planner", f"{log.total_time!r} seconds spent to collect the data",
              "1 enum type", "|".join(("status", *PLANNER_STATUSES)), f"{len(log.runs)} planners"]
    for planner, runs in log.runs.items():
        settings = log.planner_settings.get(planner, {})
        lines += [_single_line(planner, "planner name"), f"{len(settings)} common properties"]
        lines += [f"{k} = {v}" for k, v in sorted(settings.items())]
        lines += [f"{len(log.properties)} properties for each run"]
        lines += [f"{name} {kind}" for name, kind in log.properties]
        lines += [f"{len(runs)} runs"]
        for run in runs:
            lines.append("".join(f"{_value(run.get(name), kind, name)}; " for name, kind in log.properties))
        lines.append(".")
    return "\n".join(lines) + "\n"
