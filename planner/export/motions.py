"""parakin's joints as chains of one-axis motions: the form MJCF and URDF write them in.

A serial link moves by its joint (R: turn about z; P: slide along z; U: turn about x, then
about the new y; S: x, y, z in turn); a mobile link by its absolute variables, the slides
along the base axes first, then the turns (``Trans(x, y, z) Rx(rx) Ry(ry) Rz(rz)``), each
variable it lacks held at 0. Every motion carries the label of the variable of X it reads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinematics import MobileLink, SerialLink, euler_xyz_to_matrix, homogeneous

__all__ = ["AXES", "Motion", "chain_matrix", "link_motions", "rotation_after", "rpy_from_matrix"]

AXES = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]), "z": np.array([0.0, 0.0, 1.0])}
"""Unit vectors of the local axes."""


@dataclass(frozen=True)
class Motion:
    """One elementary motion of a link: a turn (hinge) or a slide along one local axis."""

    label: str
    """Label of the variable of X it reads, ``"link.component"``."""
    component: str
    """rx, ry, rz (turns [rad]) or x, y, z (slides [length unit])."""

    @property
    def is_slide(self) -> bool:
        """True for a translation, False for a rotation."""
        return not self.component.startswith("r")

    @property
    def axis(self) -> np.ndarray:
        """Unit axis of the motion in the frame it acts in, (3,)."""
        return AXES[self.component[-1]]

    def matrix(self, value: float) -> np.ndarray:
        """The motion by ``value`` [length unit or rad] as a homogeneous matrix, (4, 4)."""
        if self.is_slide:
            return homogeneous(np.eye(3), self.axis * value)
        angles = [value if self.component == c else 0.0 for c in ("rx", "ry", "rz")]
        return homogeneous(euler_xyz_to_matrix(*angles), np.zeros(3))


def link_motions(link: SerialLink | MobileLink) -> tuple[Motion, ...]:
    """The elementary motions of a link, in the order they compose (left to right)."""
    if isinstance(link, SerialLink):
        return tuple(Motion(f"{link.name}.{c}", c) for c in link.joint.kind.components)
    slides = [c for c in ("x", "y", "z") if c in link.variables]
    turns = [c for c in ("rx", "ry", "rz") if c in link.variables]
    return tuple(Motion(f"{link.name}.{c}", c) for c in (*slides, *turns))


def chain_matrix(motions: tuple[Motion, ...] | list[Motion], values: list[float] | np.ndarray) -> np.ndarray:
    """The product of ``motions`` by ``values``, (4, 4); the identity for no motion."""
    T = np.eye(4)
    for motion, value in zip(motions, values, strict=True):
        T = T @ motion.matrix(float(value))
    return T


def rotation_after(motions: tuple[Motion, ...], values: np.ndarray, k: int) -> np.ndarray:
    """Rotation of the motions after the k-th one at ``values``, (3, 3).

    A frame placed at ``chain_matrix(motions, values)`` moves by motion k about (or along)
    ``rotation_after(...).T @ axis_k`` of its own frame: the axes MuJoCo needs when a body's
    joints all start from that frame.
    """
    return chain_matrix(motions[k + 1:], values[k + 1:])[:3, :3]


def rpy_from_matrix(R: np.ndarray) -> tuple[float, float, float]:
    """URDF's roll, pitch, yaw of a rotation: ``R = Rz(yaw) Ry(pitch) Rx(roll)``, pitch in [-pi/2, pi/2].

    At pitch = +-pi/2 roll and yaw are not unique: yaw is set to 0.
    """
    sp = float(np.clip(-R[2, 0], -1.0, 1.0))
    pitch = float(np.arcsin(sp))
    if np.hypot(R[0, 0], R[1, 0]) > 1e-12:
        roll = float(np.arctan2(R[2, 1], R[2, 2]))
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
    else:
        roll = float(np.arctan2(-R[1, 2], R[1, 1]))
        yaw = 0.0
    return roll, pitch, yaw

