"""A trajectory document as tables for controllers: CSV (time, active joints, operational coordinates), JointTrajectory.

Time law: one row per step time of the trajectory (the union of its robots' step times),
or, with a rate, the grid ``t0 + k / rate`` ending exactly at the last time
(:func:`planner.certify.frame_times`, the grid playback samples its animation on). Between
steps every value is linear in time within the step interval, with the interval and
fraction playback uses (:func:`planner.certify.interpolate_steps`); a robot whose motion
ends earlier (prioritized planning) holds its last value, one that starts later its first.

Values are in the scene's length unit (a robot's lengths times its scale, as the
trajectory's ``scale`` states) and radians; operational coordinates are in the robot's
base frame, as in the trajectory. The JointTrajectory is ROS's ``trajectory_msgs/
JointTrajectory`` as JSON (``joint_names``, ``points`` with ``positions``, ``velocities``,
``time_from_start``) in metres and radians over the active joints; velocities are central
differences over the points (zero at the first and last point: the robot is at rest there).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

import numpy as np

from ..certify import frame_times, interpolate_steps
from ..scene import LENGTH_IN_METRES
from .files import ExportError

__all__ = ["TrajectoryTable", "joint_trajectory", "table_csv", "trajectory_table"]

_LENGTHS = ("x", "y", "z")


@dataclass(frozen=True)
class TrajectoryTable:
    """Columns of a trajectory: time, then per robot its active joints and its operational coordinates."""

    t: np.ndarray
    """Times [s], (n,)."""
    columns: tuple[str, ...]
    """Column names ``robot/label`` (bare labels when one robot is asked for by name)."""
    units: tuple[str, ...]
    """Unit of each column (the scene's length unit, or rad)."""
    values: np.ndarray
    """(n, n_columns) values."""
    active: tuple[bool, ...]
    """Whether each column is an active joint (else an operational coordinate)."""


def _selected(traj: dict, robot: str | None) -> list[dict]:
    entries = traj["robots"]
    if robot is None:
        return entries
    chosen = [e for e in entries if e["name"] == robot]
    if not chosen:
        raise ExportError(f"robot {robot!r} is not in the trajectory; robots: {[e['name'] for e in entries]}")
    return chosen


def trajectory_table(traj: dict, *, rate: float | None = None, robot: str | None = None) -> TrajectoryTable:
    """The table of a trajectory document (read by :func:`planner.certify.read_trajectory`).

    Args:
        traj: the trajectory document.
        rate: resample at this rate [Hz] instead of the step times.
        robot: only this robot (its columns then named by bare labels).
    """
    entries = _selected(traj, robot)
    if not traj.get("found") or not any(e["steps"] for e in entries):
        raise ExportError("the trajectory has no validated steps to export (it is marked as not found)")
    all_t = np.unique(np.concatenate([[s["t"] for s in e["steps"]] for e in entries]))
    if rate is None:
        t = all_t
    elif not (isinstance(rate, int | float) and 0 < rate < math.inf):
        raise ExportError(f"--rate must be a positive number of Hz, got {rate!r}")
    else:
        t = all_t[0] + frame_times(float(all_t[-1] - all_t[0]), float(rate))
    unit = traj.get("length_unit", "m")
    columns, units, blocks, active = [], [], [], []
    for e in entries:
        prefix = "" if robot is not None else f"{e['name']}/"
        kinds = {v["label"]: (v["name"], v["kind"]) for v in e["variables"]}
        labels = [v["label"] for v in e["variables"] if v["kind"] == "active"] + list(e["operational"])
        steps = e["steps"]
        times = np.array([s["t"] for s in steps])
        values = np.array([[s["q"][kinds[lab][0]] for lab in labels] for s in steps], dtype=float)
        is_length = np.array([lab.rsplit(".", 1)[-1] in _LENGTHS for lab in labels])
        values[:, is_length] *= float(e["scale"])
        blocks.append(interpolate_steps(times, values, np.clip(t, times[0], times[-1])))
        columns += [f"{prefix}{lab}" for lab in labels]
        units += [unit if length else "rad" for length in is_length]
        active += [kinds[lab][1] == "active" for lab in labels]
    return TrajectoryTable(t, tuple(columns), tuple(units), np.hstack(blocks), tuple(active))


def table_csv(table: TrajectoryTable) -> str:
    """CSV text: a header ``t [s], name [unit], ...`` then one row per time, numbers that read back exactly."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["t [s]", *(f"{c} [{u}]" for c, u in zip(table.columns, table.units, strict=True))])
    for t, row in zip(table.t, table.values, strict=True):
        writer.writerow([repr(float(t)), *(repr(float(v)) for v in row)])
    return out.getvalue()


def joint_trajectory(table: TrajectoryTable, length_unit: str) -> dict:
    """The active joints of ``table`` as a ROS ``trajectory_msgs/JointTrajectory`` (JSON layout), in m and rad."""
    metres = LENGTH_IN_METRES.get(length_unit)
    if metres is None:
        raise ExportError(f"the scene's length unit {length_unit!r} has no size in metres, and a ROS JointTrajectory "
                          f"is in metres; accepted units: {', '.join(LENGTH_IN_METRES)}")
    cols = [k for k, a in enumerate(table.active) if a]
    q = table.values[:, cols] * np.array([metres if table.units[k] != "rad" else 1.0 for k in cols])
    v = np.zeros_like(q)
    if len(table.t) > 2:
        v[1:-1] = (q[2:] - q[:-2]) / (table.t[2:] - table.t[:-2])[:, None]
    t0 = float(table.t[0])
    points = []
    for k, t in enumerate(table.t):
        ns = round((float(t) - t0) * 1e9)
        points.append({"positions": q[k].tolist(), "velocities": v[k].tolist(), "accelerations": [], "effort": [],
                       "time_from_start": {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}})
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
            "joint_names": [table.columns[k] for k in cols], "points": points}
