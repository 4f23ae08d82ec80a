"""The validity room: kinematic and collision validity of states, and certified validity of motions."""

from .motion import REFINE, bisect_walk, certify_step, sweep_bound
from .rejections import MOTION_REASONS, STATE_REASONS, WORDS, Rejections
from .robot_checker import REASONS, JointSolution, RobotChecker
from .scene_checker import MAX_NARROW_PAIRS, SceneChecker

__all__ = [
    "MAX_NARROW_PAIRS", "MOTION_REASONS", "REASONS", "REFINE", "STATE_REASONS", "WORDS", "JointSolution",
    "Rejections", "RobotChecker", "SceneChecker",
    "bisect_walk", "certify_step", "sweep_bound",
]
