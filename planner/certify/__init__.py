"""The certify room: independent re-validation, the reported outcome of planning, trajectory documents.

It shares no code path with :mod:`planner.validity`, the fast checker it audits.
"""

from .audit import RESIDUAL_TOL, SIGMA_TOL, ValidationReport, revalidate
from .claim import TASK_TOLERANCE, Problem
from .document import scene_candidates, write_json_atomic
from .outcome import PlanOutcome, certified_outcome, plan_prioritized, plan_scene, write_trajectory
from .reader import FORMAT, VERSION, TrajectoryFileError, read_trajectory

__all__ = [
    "FORMAT", "RESIDUAL_TOL", "SIGMA_TOL", "TASK_TOLERANCE", "VERSION", "PlanOutcome", "Problem",
    "TrajectoryFileError", "ValidationReport", "certified_outcome", "plan_prioritized", "plan_scene",
    "read_trajectory", "revalidate", "scene_candidates", "write_json_atomic", "write_trajectory",
]
