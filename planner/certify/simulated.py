"""A simulated motion (``parakin move``) as a trajectory document, so that ``parakin animate`` plays it.

The document follows the trajectory schema (:mod:`planner.certify.document`) with one
robot at the world origin in its own unit, and says what it is: ``"mode": "simulated"``,
no scene (``"scene"`` is :data:`NO_SCENE`), and a validation that did not run — a
simulated motion has no obstacles to re-check it against, so ``parakin validate``
refuses it (its scene cannot be found). The motion's stop report travels with it.
"""

from __future__ import annotations

import math

import numpy as np

from .document import FORMAT, VERSION

NO_SCENE = "none (a simulated motion of parakin move: no scene, no obstacles)"
"""The ``scene`` of a simulated motion's document."""
SPEED = 0.25
"""Playback speed: characteristic lengths (or rad) of the driven coordinates per second."""


def motion_document(robot, model: str, motion, thresholds: dict[str, float], waypoints: np.ndarray) -> dict:
    """The trajectory document of ``motion`` (a ``kinematics.Motion`` of ``robot``, loaded as ``model``).

    Times are the path's own distance travelled at :data:`SPEED` in the scaled operational
    space; samples that do not move (the stop state repeated) are dropped.
    """
    m = robot.model
    L = robot.mechanism.length_scale()
    scale = np.array([L if m.variables[i].is_length else 1.0 for i in m.operational])
    x_op = motion.x[:, list(m.operational)]
    keep = [0] + [k for k in range(1, len(x_op)) if np.max(np.abs(motion.x[k] - motion.x[k - 1])) > 0.0]
    dist = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(x_op[keep], axis=0) / scale, axis=1))]
    steps = []
    for t, k in zip(dist / SPEED, keep, strict=True):
        sigma = {key: float(v) for key, v in zip("NAB", motion.sigma[k], strict=True)}
        steps.append({"t": float(t), "x_op": [float(v) for v in x_op[k]],
                      "q": {v.name: float(motion.x[k, v.index]) for v in m.variables},
                      "sigma": {key: (v if math.isfinite(v) else 0.0) for key, v in sigma.items()}})
    st = motion.stop
    entry = {
        "name": robot.name, "model": model, "base_pose": np.eye(4).tolist(), "scale": 1.0,
        "color": [0.2, 0.45, 0.8, 1.0],
        "operational": [m.variables[i].label for i in m.operational],
        "variables": [{"name": v.name, "label": v.label, "kind": v.kind.value} for v in m.variables],
        "thresholds": dict(thresholds), "clearance": 0.0, "steps": steps,
    }
    return {
        "format": FORMAT, "version": VERSION, "found": bool(motion.completed),
        "scene": NO_SCENE, "scene_sha256": "", "length_unit": robot.mechanism.length_unit,
        "planner": "parakin move", "seed": 0, "mode": "simulated", "drive": motion.drive,
        "waypoints": np.asarray(waypoints).tolist(),
        "stop": {"reason": st.reason, "message": st.message, "s": st.s, "matrix": st.matrix, "kind": st.kind},
        "timings": {}, "stats": {"steps": motion.steps, "rejected": motion.rejected},
        "robots": [entry],
        "validation": {"ok": False, "factor": 0, "checked_states": 0,
                       "problems": ["a simulated motion has no scene: it was not re-validated"],
                       "min_sigma": {robot.name: {k: float(np.nanmin(motion.history_sigma[:, j]))
                                                  for j, k in enumerate("NAB")}},
                       "min_clearance": None, "max_residual": None},
    }


def is_simulated(document: dict) -> bool:
    """Whether a trajectory document holds a simulated motion (no scene)."""
    return document.get("mode") == "simulated" and document.get("scene") == NO_SCENE
