"""The validity room: kinematic and collision validity of states, and certified validity of motions."""

from .collision import COLLISION_MODES, MAX_NARROW_PAIRS, SceneCollision
from .motion import RAKE, REFINE, bisect_walk, certify_step, rake_order, sweep_bound
from .robot_checker import REASONS, JointSolution, RobotChecker
from .scene_checker import SceneChecker

__all__ = [
    "COLLISION_MODES", "MAX_NARROW_PAIRS", "RAKE", "REASONS", "REFINE", "JointSolution", "RobotChecker",
    "SceneChecker", "SceneCollision", "bisect_walk", "certify_step", "rake_order", "sweep_bound",
]
