"""Trajectory documents (JSON): built from planned steps, written atomically, read with schema checks.

Schema (version 1)::

    {
      "format": "parakin-trajectory", "version": 1,
      "found": true,
      "scene": "scenes/tripod-cell.toml", "scene_sha256": "<hex>",
      "length_unit": "m",
      "planner": "RRTConnect", "seed": 0, "mode": "joint",
      "timings": {"planning_s": ..., "simplify_s": ..., "validation_s": ..., "total_s": ...},
      "robots": [{
          "name": "tripod_a", "model": "3sps-paper",
          "base_pose": [[...4 rows...]],        # world from base, scene unit
          "scale": 0.01,                        # scene length per robot length
          "operational": ["platform.x", ...],   # labels of X_op
          "variables": [{"name": "x0", "label": "leg1_s.rx", "kind": "passive"}, ...],
          "thresholds": {"N": ..., "A": ..., "B": ...},
          "clearance": 0.0,                     # its safety distance, scene unit
          "steps": [{"t": 0.0, "x_op": [...],
                     "q": {"x0": ..., ...},     # every variable, robot base frame, robot unit / rad
                     "sigma": {"N": ..., "A": ..., "B": ...},
                     "clearance": ...,          # scene unit
                     "closest": ["a", "b"]}, ...]  # the pair of shapes at that clearance
      }, ...],
      "validation": {"ok": true, "factor": 10, "checked_states": ..., "problems": [...],
                     "min_sigma": {...}, "min_clearance": ...}
    }
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

from ..exceptions import PlannerError
from ..planning import RobotSteps
from ..scene import Scene

FORMAT = "parakin-trajectory"
VERSION = 1


class TrajectoryFileError(PlannerError):
    """A trajectory file is missing, unreadable or does not follow the schema."""


def write_json_atomic(path: str | Path, data: Any) -> Path:
    """Write JSON to ``path`` through a temporary file in the same folder: never half-written."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=1, allow_nan=False)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def robot_entries(steps: list[RobotSteps]) -> list[dict]:
    """The "robots" entries of a trajectory document, one per robot's planned steps."""
    return [_robot_entry(s) for s in steps]


def _robot_entry(steps: RobotSteps) -> dict:
    r = steps.robot
    m = r.robot.model
    return {
        "name": r.name, "model": r.model,
        "base_pose": r.T_world_base.tolist(), "scale": r.scale,
        "color": list(r.color),
        "operational": list(r.operational_labels),
        "variables": [{"name": v.name, "label": v.label, "kind": v.kind.value} for v in m.variables],
        "thresholds": dict(r.thresholds),
        "clearance": r.clearance,
        "steps": [
            {
                "t": float(t),
                "x_op": [float(v) for v in x_op],
                "q": {v.name: float(q[v.index]) for v in m.variables},
                "sigma": {key: float(sigma[key]) for key in "NAB"},
                "clearance": float(clearance),
                "closest": list(pair) if pair else None,
            }
            for t, x_op, q, sigma, clearance, pair in zip(steps.t, steps.x_op, steps.q, steps.sigma,
                                                          steps.clearance, _pairs(steps), strict=True)
        ],
    }


def _pairs(steps: RobotSteps) -> list:
    """The closest pair per step (None where it was not recorded)."""
    return steps.closest if len(steps.closest) == len(steps.t) else [None] * len(steps.t)


def trajectory_document(scene: Scene, robots: list[dict], *, found: bool, header: dict, timings: dict,
                        stats: dict, validation: dict) -> dict:
    """A trajectory document (schema above) of the entries ``robots`` planned in ``scene``."""
    return {
        "format": FORMAT, "version": VERSION,
        "found": found,
        "scene": str(scene.path) if scene.path else scene.name,
        "scene_sha256": scene.sha256,
        "length_unit": scene.length_unit,
        **header,
        "timings": timings,
        "stats": stats,
        "robots": robots,
        "validation": validation,
    }


def _require(d: Any, key: str, kind: type | tuple, where: str, file: str) -> Any:
    if not isinstance(d, dict) or key not in d:
        raise TrajectoryFileError(f"{file}: {where}: missing key {key!r}")
    v = d[key]
    if not isinstance(v, kind) or (kind in (int, float) and isinstance(v, bool)):
        raise TrajectoryFileError(f"{file}: {where}.{key}: expected {getattr(kind, '__name__', kind)}, got {v!r:.80}")
    return v


def read_trajectory(path: str | Path) -> dict:
    """Read and check a trajectory file; raises TrajectoryFileError naming the file and key."""
    path = Path(path)
    f = str(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise TrajectoryFileError(f"{f}: trajectory file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise TrajectoryFileError(f"{f}: cannot read: {e}") from None
    except json.JSONDecodeError as e:
        raise TrajectoryFileError(f"{f}: not valid JSON: {e.msg} at line {e.lineno}, column {e.colno}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise TrajectoryFileError(f"{f}: not a parakin trajectory (key 'format' must be {FORMAT!r})")
    if data.get("version") != VERSION:
        raise TrajectoryFileError(f"{f}: version {data.get('version')!r} unsupported; accepted: {VERSION}")
    for key, kind in (("found", bool), ("scene", str), ("scene_sha256", str), ("planner", str),
                      ("seed", int), ("robots", list), ("validation", dict)):
        _require(data, key, kind, "trajectory", f)
    _require(data["validation"], "ok", bool, "validation", f)
    for i, r in enumerate(data["robots"]):
        w = f"robots[{i}]"
        for key, kind in (("name", str), ("model", str), ("base_pose", list), ("operational", list),
                          ("variables", list), ("thresholds", dict), ("steps", list), ("scale", (int, float))):
            _require(r, key, kind, w, f)
        bp = r["base_pose"]
        if len(bp) != 4 or any(not isinstance(row, list) or len(row) != 4 for row in bp):
            raise TrajectoryFileError(f"{f}: {w}.base_pose: expected a 4x4 matrix")
        names = [v.get("name") for v in r["variables"] if isinstance(v, dict)]
        last_t = -math.inf
        for k, s in enumerate(r["steps"]):
            ws = f"{w}.steps[{k}]"
            t = _require(s, "t", (int, float), ws, f)
            if not math.isfinite(t) or t < last_t:
                raise TrajectoryFileError(f"{f}: {ws}.t: times must increase, got {t} after {last_t}")
            last_t = t
            q = _require(s, "q", dict, ws, f)
            missing = [n for n in names if n not in q]
            if missing:
                raise TrajectoryFileError(f"{f}: {ws}.q: missing variables {missing[:5]}")
            bad = [n for n, v in q.items()
                   if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)]
            if bad:
                raise TrajectoryFileError(f"{f}: {ws}.q.{bad[0]}: expected a finite number, got {q[bad[0]]!r}")
            xop = _require(s, "x_op", list, ws, f)
            if len(xop) != len(r["operational"]):
                raise TrajectoryFileError(f"{f}: {ws}.x_op: expected {len(r['operational'])} values, got {len(xop)}")
            _require(s, "sigma", dict, ws, f)
    return data
