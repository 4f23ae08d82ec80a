"""Symbolic and numeric kinematics of parallel (closed-chain) robots."""

from .analysis import ModelAnalysis, analyze
from .assembly import AssemblyResult, assemble, solve_closure
from .builder import MechanismBuilder
from .elimination import eliminate, left_null_space
from .exceptions import AssemblyError, KinematicsError, RobotDefinitionError, UnknownRobotError
from .library import library_names, library_path, load_mechanism, resolve_robot
from .robot import Robot
from .robot_file import load_robot_file, parse_robot
from .rotations import euler_xyz_to_matrix, homogeneous, matrix_to_euler_xyz
from .singularity import (
    DEFAULT_THRESHOLD,
    KINDS,
    SingularityMeasure,
    SingularityReport,
    scaled_blocks,
    singularity_report,
)
from .symbolic import Equation, SymbolicModel, Variable
from .topology import (
    Constraint,
    ConstraintKind,
    Joint,
    JointKind,
    JointLimits,
    Mechanism,
    MobileLink,
    Placement,
    SerialLink,
    VariableKind,
)

__all__ = [
    "AssemblyError", "AssemblyResult", "Constraint", "ConstraintKind", "Equation", "Joint",
    "JointKind", "JointLimits", "KinematicsError", "Mechanism", "MechanismBuilder",
    "MobileLink", "ModelAnalysis", "Placement", "Robot", "RobotDefinitionError",
    "SerialLink", "SingularityMeasure", "SingularityReport", "SymbolicModel",
    "UnknownRobotError", "Variable", "VariableKind", "analyze", "assemble", "eliminate",
    "left_null_space", "library_names", "load_mechanism", "load_robot_file", "parse_robot",
    "singularity_report", "solve_closure", "library_path", "resolve_robot", "euler_xyz_to_matrix",
    "homogeneous", "matrix_to_euler_xyz", "DEFAULT_THRESHOLD", "KINDS", "scaled_blocks",
    "Chain", "attached_poses",
    "Kernels", "Motion", "MotionStop", "Solution", "Velocities", "WorkingMode",
    "check_configuration", "forward_kinematics", "forward_velocity", "inverse_kinematics",
    "inverse_velocity", "load_kernels", "motion_to_dict", "passive_velocity", "simulate_motion",
    "working_mode",
]

# The numeric layer (compiled kernels, solvers, velocities, motion) imports numba; it is
# loaded on first use so that ``import kinematics`` stays as light as the symbolic core.
_LAZY = {
    "Kernels": "kernels", "load_kernels": "kernels",
    "Solution": "solvers", "WorkingMode": "solvers", "check_configuration": "solvers",
    "forward_kinematics": "solvers", "inverse_kinematics": "solvers", "working_mode": "solvers",
    "Velocities": "velocity", "forward_velocity": "velocity", "inverse_velocity": "velocity",
    "passive_velocity": "velocity",
    "Motion": "motion", "MotionStop": "motion", "motion_to_dict": "motion",
    "simulate_motion": "motion",
    "Chain": "chain", "attached_poses": "chain",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
