"""The certify room: independent re-validation, the outcome of planning, trajectory documents and their time law.

It shares no code path with :mod:`planner.validity`, the fast checker it audits.
"""

from .audit import RESIDUAL_TOL, ValidationReport, revalidate
from .document import FORMAT, VERSION, TrajectoryFileError, read_trajectory, write_json_atomic
from .outcome import PlanOutcome, certified_outcome, plan_prioritized, plan_scene, write_trajectory
from .simulated import NO_SCENE, is_simulated, motion_document
from .timeline import TimelineError, frame_times, interpolate_steps, step_fractions

__all__ = [
    "FORMAT", "NO_SCENE", "RESIDUAL_TOL", "VERSION", "PlanOutcome", "TimelineError", "TrajectoryFileError",
    "ValidationReport", "certified_outcome", "frame_times", "interpolate_steps", "is_simulated", "motion_document",
    "plan_prioritized", "plan_scene", "read_trajectory", "revalidate", "step_fractions", "write_json_atomic",
    "write_trajectory",
]
