"""Topology and geometry of a mechanism: links, joints, constraints (paper §2)."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from ..rotations import euler_xyz_to_matrix, homogeneous


class JointKind(enum.Enum):
    """Joint kinds and the order of their variables (DESIGN.md conventions)."""

    R = "R"
    """Revolute: one rotation about the local z axis."""
    P = "P"
    """Prismatic: one translation along the local z axis."""
    U = "U"
    """Universal: rotation about x, then about the new y."""
    S = "S"
    """Spherical: rotations about x, then y, then z (Euler X-Y-Z)."""

    @property
    def components(self) -> tuple[str, ...]:
        """Names of the joint's variables, in order."""
        return _JOINT_COMPONENTS[self]


_JOINT_COMPONENTS = {
    JointKind.R: ("rz",),
    JointKind.P: ("z",),
    JointKind.U: ("rx", "ry"),
    JointKind.S: ("rx", "ry", "rz"),
}

MOBILE_COMPONENTS: tuple[str, ...] = ("rx", "ry", "rz", "x", "y", "z")
"""The 6 absolute variables of a mobile link: 3 orientation then 3 position (paper §5)."""

LENGTH_COMPONENTS = frozenset({"x", "y", "z"})
"""Components measured in the file's length unit (the others are angles)."""


class ConstraintKind(enum.Enum):
    """Closure constraints between two links (paper §2.2)."""

    POINT = "point"
    """Coincidence of two points (eq. 1): 3 equations."""
    PARALLEL = "parallel"
    """Parallelism of two vectors (eq. 4): 3 equations, generically 2 independent."""
    LINK = "link"
    """Coincidence of two links, ``iT_j = T_c`` (eq. 6-7): 6 equations."""


class VariableKind(enum.Enum):
    """Role of a variable of X (eq. 11)."""

    ACTIVE = "active"
    PASSIVE = "passive"
    OPERATIONAL = "operational"
    IDLE = "idle"


@dataclass(frozen=True)
class Placement:
    """A constant rigid transform: translation then Euler X-Y-Z rotation."""

    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Offset of the child frame in the parent frame [length unit]."""
    rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Euler X-Y-Z angles of the child frame in the parent frame [rad]."""

    def matrix(self) -> np.ndarray:
        """Homogeneous matrix, shape (4, 4)."""
        return homogeneous(euler_xyz_to_matrix(*self.rotation), np.array(self.translation))

    @property
    def is_identity(self) -> bool:
        """True when both translation and rotation are zero."""
        return not any(self.translation) and not any(self.rotation)


@dataclass(frozen=True)
class JointLimits:
    """Limits of a joint's variables; ``None`` means unlimited."""

    lower: tuple[float | None, ...] = ()
    """Lower bound per variable [length unit or rad]."""
    upper: tuple[float | None, ...] = ()
    """Upper bound per variable [length unit or rad]."""
    cone: float | None = None
    """U and S joints: maximal angle between the joint's outgoing z axis and its rest z axis [rad]."""


@dataclass(frozen=True)
class Joint:
    """The joint between a serial link and its father link."""

    kind: JointKind
    """R, P, U or S."""
    active: tuple[str, ...] = ()
    """Components of the joint that are actuated (subset of ``kind.components``)."""
    limits: JointLimits = field(default_factory=JointLimits)
    """Stroke, range or cone angle."""


@dataclass(frozen=True)
class LinkGeometry:
    """Collision and display hints of a link."""

    radius: float | None = None
    """Radius of the link's body (legs are cylinders of this radius) [length unit]."""
    mesh: str | None = None
    """Mesh file replacing the derived shape, relative to the robot file."""


@dataclass(frozen=True)
class SerialLink:
    """A link attached to its father through one joint (paper §2.1.2).

    ``T_base_link = T_base_father @ placement @ joint_motion(q)``.
    """

    name: str
    """Unique link name."""
    father: str
    """Name of the father link (the base, another serial link or a mobile link)."""
    joint: Joint
    """Joint between father and this link."""
    placement: Placement = field(default_factory=Placement)
    """Constant transform from the father's frame to the joint frame."""
    geometry: LinkGeometry = field(default_factory=LinkGeometry)
    """Collision and display hints."""


@dataclass(frozen=True)
class MobileLink:
    """A link placed by absolute variables relative to the base link (paper §2.1.3).

    ``T_base_link = Trans(x, y, z) @ Rx(rx) @ Ry(ry) @ Rz(rz)``.
    """

    name: str
    """Unique link name."""
    variables: tuple[str, ...] = MOBILE_COMPONENTS
    """Which of rx, ry, rz, x, y, z are variables (the others are held at 0)."""
    operational: tuple[str, ...] = ()
    """Variables chosen as outputs X_op."""
    geometry: LinkGeometry = field(default_factory=LinkGeometry)
    """Collision and display hints."""


Link = SerialLink | MobileLink


@dataclass(frozen=True)
class Constraint:
    """A closure constraint between links ``first`` and ``second`` (paper §2.2).

    POINT: ``T_first @ a == T_second @ b`` with a, b points.
    PARALLEL: ``R_first @ a == R_second @ b`` with a, b vectors.
    LINK: ``inv(T_first) @ T_second == placement``.
    """

    kind: ConstraintKind
    """Point coincidence, vector parallelism or link coincidence."""
    first: str
    """Name of the first link."""
    second: str
    """Name of the second link."""
    a: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Point or vector in the first link's frame (POINT, PARALLEL)."""
    b: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Point or vector in the second link's frame (POINT, PARALLEL)."""
    placement: Placement = field(default_factory=Placement)
    """Constant ``T_c`` of a LINK constraint."""
    name: str = ""
    """Label used in reports (default: "kind(first, second)")."""

    @property
    def label(self) -> str:
        """Name used in reports."""
        return self.name or f"{self.kind.value}({self.first}, {self.second})"


@dataclass(frozen=True)
class Mechanism:
    """A robot: its base link, serial and mobile links, constraints and metadata."""

    name: str
    """Robot name."""
    links: tuple[Link, ...]
    """Serial and mobile links in declaration order (this fixes the order of X)."""
    constraints: tuple[Constraint, ...]
    """Closure constraints."""
    base: str = "base"
    """Name of the base link."""
    length_unit: str = "m"
    """Unit of every length in the model."""
    reference: tuple[tuple[str, float], ...] = ()
    """Approximate reference configuration: (variable label, value) pairs [unit, rad];
    unlisted variables start at 0. It fixes the working mode."""
    characteristic_length: float | None = None
    """Length used to make singularity measures unit-consistent; derived when None."""
    parameters: tuple[tuple[str, float], ...] = ()
    """Named geometric parameters the description was built with (for reports)."""
    description: str = ""
    """Free text."""
    source: str | None = None
    """File the mechanism was read from, if any."""

    def link(self, name: str) -> Link:
        """Return the link called ``name``."""
        for link in self.links:
            if link.name == name:
                return link
        raise KeyError(name)

    @property
    def link_names(self) -> tuple[str, ...]:
        """Names of the base and of every link."""
        return (self.base, *(link.name for link in self.links))

    def variable_labels(self) -> tuple[str, ...]:
        """Labels ``link.component`` of every variable of X, in order."""
        labels: list[str] = []
        for link in self.links:
            comps = link.joint.kind.components if isinstance(link, SerialLink) else link.variables
            labels.extend(f"{link.name}.{c}" for c in comps)
        return tuple(labels)

    def length_scale(self) -> float:
        """Characteristic length L [length unit] (stated or derived).

        Derived as the largest distance that appears in the geometry (placement
        offsets, constraint points, reference values of length variables), so a
        rotation of 1 rad is compared with a displacement of L.
        """
        if self.characteristic_length is not None:
            return self.characteristic_length
        sizes = [1e-12]
        for link in self.links:
            if isinstance(link, SerialLink):
                sizes.append(math.dist((0, 0, 0), link.placement.translation))
        for c in self.constraints:
            if c.kind is ConstraintKind.POINT:
                sizes += [math.dist((0, 0, 0), c.a), math.dist((0, 0, 0), c.b)]
            elif c.kind is ConstraintKind.LINK:
                sizes.append(math.dist((0, 0, 0), c.placement.translation))
        for label, value in self.reference:
            if label.rsplit(".", 1)[-1] in LENGTH_COMPONENTS:
                sizes.append(abs(value))
        return max(sizes) if max(sizes) > 1e-9 else 1.0
