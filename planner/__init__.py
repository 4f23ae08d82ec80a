"""Scenes of several parallel robots: collision geometry, validity, OMPL planning, re-validation, playback.

The public names are loaded on first use, so that ``import planner`` (and the command
line) does not import OMPL, FCL and meshcat before they are needed.
"""

from .exceptions import CollisionGeometryError, PlannerError, SceneError

_LAZY = {
    "Scene": "scene", "SceneRobot": "scene", "Obstacle": "scene", "Task": "scene", "load_scene": "scene",
    "SceneChecker": "validity", "RobotChecker": "validity",
    "PlanOutcome": "planning", "plan_scene": "planning", "write_trajectory": "planning",
    "plan_prioritized": "prioritized",
    "revalidate": "revalidate", "ValidationReport": "revalidate",
    "read_trajectory": "trajectory", "TrajectoryFileError": "trajectory",
    "CollisionWorld": "collision", "derive_geometry": "robot_geometry",
    "write_animation_html": "playback", "scene_visuals": "playback",
    "plot_margins": "plots", "plot_measure_map": "plots",
}

__all__ = ["CollisionGeometryError", "PlannerError", "SceneError", *sorted(_LAZY)]


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
