"""The scene room: scene files read and validated into a :class:`Scene`, and where its robots sit."""

from .model import LENGTH_IN_METRES, Obstacle, PlanningSettings, Scene, SceneRobot, Task, View
from .placement import base_disc, default_link_radius, rest_configuration
from .reader import load_scene, resolve_model, robot_scene

__all__ = [
    "LENGTH_IN_METRES", "Obstacle", "PlanningSettings", "Scene", "SceneRobot", "Task", "View",
    "base_disc", "default_link_radius", "load_scene", "resolve_model", "rest_configuration", "robot_scene",
]
