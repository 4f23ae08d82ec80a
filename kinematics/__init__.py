"""Symbolic and numeric kinematics of parallel (closed-chain) robots."""

from .analysis import ModelAnalysis, analyze
from .assembly import AssemblyResult, assemble
from .builder import MechanismBuilder
from .elimination import eliminate, left_null_space
from .exceptions import AssemblyError, KinematicsError, RobotDefinitionError, UnknownRobotError
from .library import library_names, load_mechanism
from .robot import Robot
from .robot_file import load_robot_file, parse_robot
from .singularity import SingularityMeasure, SingularityReport, singularity_report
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
    "singularity_report",
]
