"""The validity room: kinematic and collision validity of states, and certified validity of motions."""

from .motion import REFINE, bisect_walk, certify_step, sweep_bound
from .robot_checker import REASONS, JointSolution, RobotChecker
from .scene_checker import MAX_NARROW_PAIRS, SceneChecker

__all__ = [
    "MAX_NARROW_PAIRS", "REASONS", "REFINE", "JointSolution", "RobotChecker", "SceneChecker",
    "bisect_walk", "certify_step", "sweep_bound",
]
