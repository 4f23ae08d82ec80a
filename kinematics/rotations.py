"""Elementary rotations and homogeneous transforms, symbolic (sympy) and numeric (numpy).

Conventions (fixed for the whole project): rotation matrices act on column vectors,
frames compose left to right, Euler angles are X-Y-Z intrinsic:
R(rx, ry, rz) = Rx(rx) @ Ry(ry) @ Rz(rz).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import sympy as sp


def sym_rot(axis: str, angle: sp.Expr) -> sp.Matrix:
    """Symbolic 3x3 rotation about a principal axis ('x', 'y' or 'z')."""
    import sympy as sp  # the symbolic twins only: importing the numeric ones stays light

    c, s = sp.cos(angle), sp.sin(angle)
    if axis == "x":
        return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    if axis == "z":
        return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    raise ValueError(f"axis must be 'x', 'y' or 'z', got {axis!r}")


def sym_homogeneous(R: sp.Matrix, t: sp.Matrix | None = None) -> sp.Matrix:
    """Symbolic 4x4 homogeneous transform from a rotation and a translation."""
    import sympy as sp

    T = sp.eye(4)
    T[:3, :3] = R
    if t is not None:
        T[:3, 3] = t
    return T


def rot_x(a: float) -> np.ndarray:
    """Numeric rotation about x by ``a`` [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Numeric rotation about y by ``a`` [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """Numeric rotation about z by ``a`` [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_xyz_to_matrix(rx: float, ry: float, rz: float) -> np.ndarray:
    """R = Rx(rx) Ry(ry) Rz(rz), shape (3, 3)."""
    return rot_x(rx) @ rot_y(ry) @ rot_z(rz)


def matrix_to_euler_xyz(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`euler_xyz_to_matrix`, with ry in [-pi/2, pi/2].

    At gimbal lock (|cos ry| ~ 0) rx and rz are not unique: rz is set to 0.
    """
    sy = float(np.clip(R[0, 2], -1.0, 1.0))
    ry = math.asin(sy)
    if math.sqrt(R[0, 0] ** 2 + R[0, 1] ** 2) > 1e-12:
        rx = math.atan2(-R[1, 2], R[2, 2])
        rz = math.atan2(-R[0, 1], R[0, 0])
    else:
        rx = math.atan2(R[2, 1], R[1, 1])
        rz = 0.0
    return np.array([rx, ry, rz])


def homogeneous(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Numeric 4x4 transform from R (3, 3) and t (3,)."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T
