"""The export room: robots and scenes as MJCF and URDF, trajectories as CSV and JointTrajectory, OMPL benchmark logs."""

from .files import ExportError, write_files_atomic
from .mjcf import SPHERICAL, MjcfJoint, MjcfModel, holding_gain, lone_scene_robot, robot_mjcf, scene_mjcf
from .urdf import CLOSURES_FORMAT, UrdfJoint, UrdfModel, robot_urdf

__all__ = [
    "CLOSURES_FORMAT", "SPHERICAL", "ExportError", "MjcfJoint", "MjcfModel", "UrdfJoint", "UrdfModel", "holding_gain",
    "lone_scene_robot", "robot_mjcf", "robot_urdf", "scene_mjcf", "write_files_atomic",
]
