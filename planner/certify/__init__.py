"""The certify room: independent re-validation, the reported outcome of planning, trajectory documents.

It shares no code path with :mod:`planner.validity`, the fast checker it audits.
"""

from .audit import RESIDUAL_TOL, ValidationReport, revalidate
from .document import FORMAT, VERSION, TrajectoryFileError, read_trajectory, write_json_atomic
from .outcome import PlanOutcome, certified_outcome, plan_prioritized, plan_scene, write_trajectory
from .simulated import NO_SCENE, is_simulated, motion_document

__all__ = [
    "FORMAT", "NO_SCENE", "RESIDUAL_TOL", "VERSION", "PlanOutcome", "TrajectoryFileError", "ValidationReport",
    "certified_outcome", "is_simulated", "motion_document", "plan_prioritized", "plan_scene", "read_trajectory",
    "revalidate", "write_json_atomic", "write_trajectory",
]
