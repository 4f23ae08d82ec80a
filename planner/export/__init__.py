"""The export room: robots and scenes as MJCF and URDF, trajectories as CSV and JointTrajectory, OMPL benchmark logs."""

from .files import ExportError, write_files_atomic
from .mjcf import SPHERICAL, MjcfJoint, MjcfModel, holding_gain, lone_scene_robot, robot_mjcf, scene_mjcf

__all__ = [
    "SPHERICAL", "ExportError", "MjcfJoint", "MjcfModel", "holding_gain", "lone_scene_robot", "robot_mjcf",
    "scene_mjcf", "write_files_atomic",
]
