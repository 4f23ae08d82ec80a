"""Operational spaces as OMPL plans in them: bounded coordinates, scaling, SO(3) parts, and OMPL's state space.

Coordinates
    The flat coordinate vector is the concatenation, in order, of the coordinates of each
    :class:`RobotSpace`. Lengths are divided by ``length_scale`` before OMPL sees them, so
    that ``length_scale`` metres weigh as much as one radian in OMPL's distance, step and
    tolerance. With ``rotation="euler"`` (or ``None``) every coordinate, the rotation
    ``rx, ry, rz`` included, is an ordinary bounded real-vector coordinate: the right choice
    for platforms with small tilt. With ``rotation="so3"`` the rotation is an OMPL SO(3)
    subspace (weight 2, so that its contribution to the distance is the rotation angle);
    the Euler bounds of ``rx, ry, rz`` are then enforced by rejecting states outside them,
    which wastes samples when the bounds are narrow. Euler angles are X-Y-Z intrinsic,
    ``R = Rx(rx) @ Ry(ry) @ Rz(rz)``, the convention of the whole project.

Distance
    OMPL's metric here: the Euclidean norm of the real-vector part (lengths scaled)
    plus, for every SO(3) rotation, the angle of the relative rotation [rad].

Quaternions
    OMPL's SO3 state holds ``(x, y, z, w)``; :func:`euler_xyz_to_quaternion` and
    :func:`quaternion_to_euler_xyz` are the one conversion between it and the Euler angles
    of the coordinate vector.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from ompl import base as ob

from ..exceptions import PlanningError

__all__ = [
    "Coordinate",
    "Layout",
    "as_spaces",
    "OmplSpace",
    "RobotSpace",
    "checked_count",
    "checked_number",
    "coordinate_bounds",
    "coordinate_labels",
    "euler_xyz_to_quaternion",
    "interpolate_path",
    "quaternion_to_euler_xyz",
]

_ROTATION_NAMES = ("rx", "ry", "rz")
_ROTATION_RANGE = {"rx": math.pi, "ry": math.pi / 2, "rz": math.pi}
"""Principal range of the X-Y-Z Euler angles that an SO(3) state converts to."""

_SO3_WEIGHT = 2.0
"""OMPL's SO(3) distance is half the rotation angle; weight 2 makes it the angle."""


# --------------------------------------------------------------------------- description


@dataclass(frozen=True)
class Coordinate:
    """One bounded coordinate of a robot's operational space."""

    name: str
    """Name, unique within its robot (``x``, ``rz``, ``q1``...)."""
    low: float
    """Lower bound [m] or [rad]."""
    high: float
    """Upper bound [m] or [rad], strictly above ``low``."""
    kind: Literal["length", "angle"] = "length"
    """``"length"`` [m] (scaled by ``length_scale``) or ``"angle"`` [rad]."""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise PlanningError(f"coordinate name must be a non-empty string, got {self.name!r}")
        if self.kind not in ("length", "angle"):
            raise PlanningError(f"coordinate {self.name!r}: kind must be 'length' or 'angle', got {self.kind!r}")
        for bound in ("low", "high"):
            value = getattr(self, bound)
            try:
                value = float(value)
            except (TypeError, ValueError) as e:
                raise PlanningError(f"coordinate {self.name!r}: {bound} must be a number, got {value!r}") from e
            if not math.isfinite(value):
                raise PlanningError(f"coordinate {self.name!r}: {bound} must be finite, got {value}")
            object.__setattr__(self, bound, value)
        if not self.low < self.high:
            raise PlanningError(
                f"coordinate {self.name!r}: low must be below high, got low={self.low}, high={self.high}"
            )


@dataclass(frozen=True)
class RobotSpace:
    """The operational space of one robot: its coordinates, in order, and their rotation."""

    robot: str
    """Name of the robot, unique among the spaces planned together."""
    coordinates: tuple[Coordinate, ...]
    """Coordinates in the order of the flat vector."""
    rotation: Literal["euler", "so3"] | None = None
    """``None``: no special treatment. ``"euler"``: ``rx, ry, rz`` are bounded real
    coordinates (small tilt). ``"so3"``: ``rx, ry, rz`` are planned as an OMPL SO(3)
    rotation, the other coordinates (``x, y, z``...) in the real-vector part."""

    def __post_init__(self) -> None:
        if not isinstance(self.robot, str) or not self.robot:
            raise PlanningError(f"robot name must be a non-empty string, got {self.robot!r}")
        coordinates = tuple(self.coordinates)
        object.__setattr__(self, "coordinates", coordinates)
        if not coordinates:
            raise PlanningError(f"robot {self.robot!r}: at least one coordinate is needed")
        for c in coordinates:
            if not isinstance(c, Coordinate):
                raise PlanningError(f"robot {self.robot!r}: coordinates must be Coordinate objects, got {c!r}")
        names = [c.name for c in coordinates]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise PlanningError(f"robot {self.robot!r}: duplicate coordinate names {duplicates}")
        if self.rotation not in (None, "euler", "so3"):
            raise PlanningError(f"robot {self.robot!r}: rotation must be 'euler', 'so3' or None, got {self.rotation!r}")
        if self.rotation is None:
            return
        missing = [n for n in _ROTATION_NAMES if n not in names]
        if missing:
            raise PlanningError(
                f"robot {self.robot!r}: rotation={self.rotation!r} needs coordinates "
                f"{list(_ROTATION_NAMES)}; missing {missing} (coordinates: {names})"
            )
        for c in coordinates:
            if c.name in _ROTATION_NAMES and c.kind != "angle":
                raise PlanningError(
                    f"robot {self.robot!r}: rotation coordinate {c.name!r} must have kind 'angle', got {c.kind!r}"
                )
            if self.rotation == "so3" and c.name in _ROTATION_NAMES:
                limit = _ROTATION_RANGE[c.name]
                if c.low < -limit or c.high > limit:
                    raise PlanningError(
                        f"robot {self.robot!r}: with rotation='so3' the bounds of {c.name!r} "
                        f"must lie within [{-limit:.6g}, {limit:.6g}] (the principal range of "
                        f"X-Y-Z Euler angles), got [{c.low}, {c.high}]"
                    )

    @property
    def dimension(self) -> int:
        """Number of coordinates."""
        return len(self.coordinates)


def as_spaces(spaces: RobotSpace | Sequence[RobotSpace]) -> tuple[RobotSpace, ...]:
    if isinstance(spaces, RobotSpace):
        return (spaces,)
    try:
        spaces = tuple(spaces)
    except TypeError as e:
        raise PlanningError(f"spaces must be a RobotSpace or a sequence of them, got {spaces!r}") from e
    if not spaces:
        raise PlanningError("spaces is empty: give at least one RobotSpace")
    for s in spaces:
        if not isinstance(s, RobotSpace):
            raise PlanningError(f"spaces must contain RobotSpace objects, got {s!r}")
    robots = [s.robot for s in spaces]
    duplicates = sorted({r for r in robots if robots.count(r) > 1})
    if duplicates:
        raise PlanningError(f"robot names must be unique among the spaces, repeated: {duplicates}")
    return spaces


def coordinate_labels(spaces: RobotSpace | Sequence[RobotSpace]) -> tuple[str, ...]:
    """Labels ``"robot.coordinate"`` of the flat coordinate vector, in order."""
    return tuple(f"{s.robot}.{c.name}" for s in as_spaces(spaces) for c in s.coordinates)


def coordinate_bounds(spaces: RobotSpace | Sequence[RobotSpace]) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the flat coordinate vector, each of shape ``(n,)``."""
    coords = [c for s in as_spaces(spaces) for c in s.coordinates]
    return np.array([c.low for c in coords]), np.array([c.high for c in coords])


# --------------------------------------------------------------------------- rotations


def euler_xyz_to_quaternion(rx: float, ry: float, rz: float) -> tuple[float, float, float, float]:
    """Quaternion of ``Rx(rx) @ Ry(ry) @ Rz(rz)``, in OMPL's SO3 order ``(x, y, z, w)``."""
    cx, sx = math.cos(0.5 * rx), math.sin(0.5 * rx)
    cy, sy = math.cos(0.5 * ry), math.sin(0.5 * ry)
    cz, sz = math.cos(0.5 * rz), math.sin(0.5 * rz)
    return (
        sx * cy * cz + cx * sy * sz,
        cx * sy * cz - sx * cy * sz,
        sx * sy * cz + cx * cy * sz,
        cx * cy * cz - sx * sy * sz,
    )


def quaternion_to_euler_xyz(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """X-Y-Z Euler angles ``(rx, ry, rz)`` [rad] of a quaternion in OMPL's order ``(x, y, z, w)``.

    The one conversion from OMPL's SO3 state to the coordinate vector. Every matrix entry
    used is a homogeneous quadratic of the quaternion, so the result does not depend on
    its norm. Angles are in the principal range ``rx, rz`` in ``[-pi, pi]``, ``ry`` in
    ``[-pi/2, pi/2]``.
    """
    r00 = w * w + x * x - y * y - z * z
    r01 = 2.0 * (x * y - z * w)
    r02 = 2.0 * (x * z + y * w)
    r12 = 2.0 * (y * z - x * w)
    r22 = w * w - x * x - y * y + z * z
    return math.atan2(-r12, r22), math.atan2(r02, math.hypot(r00, r01)), math.atan2(-r01, r00)


def _slerp(q0: tuple, q1: tuple, t: float) -> tuple[float, float, float, float]:
    """Spherical interpolation along the shorter arc between two ``(x, y, z, w)`` quaternions."""
    dot = sum(a * b for a, b in zip(q0, q1, strict=True))
    if dot < 0.0:
        q1, dot = tuple(-b for b in q1), -dot
    if dot > 1.0 - 1e-12:
        out = [a + t * (b - a) for a, b in zip(q0, q1, strict=True)]
        norm = math.sqrt(sum(v * v for v in out))
        return tuple(v / norm for v in out)  # type: ignore[return-value]
    theta = math.acos(dot)
    s0 = math.sin((1.0 - t) * theta) / math.sin(theta)
    s1 = math.sin(t * theta) / math.sin(theta)
    return tuple(s0 * a + s1 * b for a, b in zip(q0, q1, strict=True))  # type: ignore[return-value]


def _rotation_angle(q0: tuple, q1: tuple) -> float:
    """Angle [rad] of the rotation between two unit quaternions."""
    dot = abs(sum(a * b for a, b in zip(q0, q1, strict=True)))
    return 2.0 * math.acos(min(1.0, dot))


# --------------------------------------------------------------------------- layout (numpy)


class Layout:
    """Where each coordinate of the flat vector goes: the real-vector part or an SO(3)."""

    def __init__(self, spaces: tuple[RobotSpace, ...], length_scale: float):
        self.spaces = spaces
        self.length_scale = length_scale
        coords = [c for s in spaces for c in s.coordinates]
        self.n = len(coords)
        self.labels = coordinate_labels(spaces)
        self.low, self.high = coordinate_bounds(spaces)
        self.scale = np.array([length_scale if c.kind == "length" else 1.0 for c in coords])
        real, rotations = [], []
        offset = 0
        for s in spaces:
            names = [c.name for c in s.coordinates]
            for i, name in enumerate(names):
                if s.rotation != "so3" or name not in _ROTATION_NAMES:
                    real.append(offset + i)
            if s.rotation == "so3":
                rotations.append(tuple(offset + names.index(n) for n in _ROTATION_NAMES))
            offset += len(names)
        self.real = np.array(real, dtype=int)
        self.rotations: tuple[tuple[int, int, int], ...] = tuple(rotations)
        self._rotation_bounds = [(i, float(self.low[i]), float(self.high[i])) for r in rotations for i in r]

    def configuration(self, what: str, value) -> np.ndarray:
        """``value`` as a checked float vector of shape ``(n,)``; ``what`` names it in errors."""
        try:
            x = np.array(value, dtype=float)
        except (TypeError, ValueError) as e:
            raise PlanningError(f"{what} must be a vector of {self.n} numbers, got {value!r}") from e
        if x.shape != (self.n,):
            raise PlanningError(
                f"{what} must have shape ({self.n},) for coordinates {list(self.labels)}, got shape {x.shape}"
            )
        for i in range(self.n):
            if not math.isfinite(x[i]):
                raise PlanningError(f"{what}[{i}] ({self.labels[i]}) is {x[i]}: must be finite")
            if not self.low[i] <= x[i] <= self.high[i]:
                raise PlanningError(
                    f"{what}[{i}] ({self.labels[i]}) = {x[i]:.6g} is outside its bounds "
                    f"[{self.low[i]:.6g}, {self.high[i]:.6g}]"
                )
        return x

    def rotation_in_bounds(self, x: np.ndarray) -> bool:
        """Whether the Euler angles of the SO(3) rotations of ``x`` lie within their bounds."""
        for i, low, high in self._rotation_bounds:
            if not low <= x[i] <= high:
                return False
        return True

    def distance(self, x0: np.ndarray, x1: np.ndarray) -> float:
        """OMPL's distance between two coordinate vectors (see the module docstring)."""
        d = float(np.linalg.norm((x1[self.real] - x0[self.real]) / self.scale[self.real]))
        for r in self.rotations:
            q0 = euler_xyz_to_quaternion(*x0[list(r)])
            q1 = euler_xyz_to_quaternion(*x1[list(r)])
            d += _rotation_angle(q0, q1)
        return d

    def interpolate(self, x0: np.ndarray, x1: np.ndarray, ts: np.ndarray) -> np.ndarray:
        """States at fractions ``ts`` of the motion ``x0 -> x1``, shape ``(len(ts), n)``.

        Linear in the real-vector part, spherical (slerp) for SO(3) rotations.
        """
        out = x0[None, :] + ts[:, None] * (x1 - x0)[None, :]
        for r in self.rotations:
            q0 = euler_xyz_to_quaternion(*x0[list(r)])
            q1 = euler_xyz_to_quaternion(*x1[list(r)])
            for k, t in enumerate(ts):
                out[k, list(r)] = quaternion_to_euler_xyz(*_slerp(q0, q1, float(t)))
        return out


def interpolate_path(
    path: np.ndarray,
    spaces: RobotSpace | Sequence[RobotSpace],
    resolution: float,
    *,
    length_scale: float = 1.0,
) -> np.ndarray:
    """Insert states between waypoints so that consecutive states are ``resolution`` apart at most.

    Distances are OMPL's (module docstring): lengths divided by ``length_scale``, SO(3)
    rotations measured by their angle and interpolated by slerp, Euler coordinates
    interpolated linearly. Every waypoint is kept.

    Args:
        path: Waypoints, shape ``(k, n)``.
        spaces: The spaces the path lives in.
        resolution: Maximum distance between consecutive states [rad, or m / length_scale].
        length_scale: Length [m] that weighs as much as one radian.

    Returns:
        The interpolated path, shape ``(m, n)`` with ``m >= k``.
    """
    resolution = checked_number("resolution", resolution)
    layout = Layout(as_spaces(spaces), checked_number("length_scale", length_scale))
    path = np.asarray(path, dtype=float)
    if path.ndim != 2 or path.shape[1] != layout.n:
        raise PlanningError(f"path must have shape (k, {layout.n}), got {path.shape}")
    if len(path) < 2:
        return path.copy()
    pieces = [path[:1]]
    for x0, x1 in zip(path[:-1], path[1:], strict=True):
        steps = max(1, math.ceil(layout.distance(x0, x1) / resolution))
        ts = np.arange(1, steps + 1) / steps
        piece = layout.interpolate(x0, x1, ts)
        piece[-1] = x1  # the waypoint itself, without a round trip through a quaternion
        pieces.append(piece)
    return np.concatenate(pieces)


# --------------------------------------------------------------------------- OMPL space


class OmplSpace:
    """The OMPL state space of a layout and the conversions between its states and vectors."""

    def __init__(self, layout: Layout):
        self.layout = layout
        m = len(layout.real)
        self.real_count = m
        self.real_scale = layout.scale[layout.real]
        self.unscaled = bool(np.all(self.real_scale == 1.0))
        self.compound = bool(layout.rotations)
        self._real_slots = [(j, int(i), float(layout.scale[i])) for j, i in enumerate(layout.real)]
        self.real_space = None
        if m:
            rv = ob.RealVectorStateSpace(m)
            bounds = ob.RealVectorBounds(m)
            for j, i in enumerate(layout.real):
                bounds.setLow(j, float(layout.low[i] / layout.scale[i]))
                bounds.setHigh(j, float(layout.high[i] / layout.scale[i]))
                rv.setDimensionName(j, layout.labels[i])
            rv.setBounds(bounds)
            self.real_space = rv
        self.rotation_spaces = [ob.SO3StateSpace() for _ in layout.rotations]
        if self.compound:
            space = ob.CompoundStateSpace()
            if self.real_space is not None:
                space.addSubspace(self.real_space, 1.0)
            for so3 in self.rotation_spaces:
                space.addSubspace(so3, _SO3_WEIGHT)
            self.space = space
        else:
            self.space = self.real_space
        self.rotation_offset = 1 if self.real_space is not None else 0

    def set_resolution(self, resolution: float) -> None:
        """Check motions every ``resolution`` (OMPL distance) in each subspace."""
        if self.real_space is not None:
            extent = self.real_space.getMaximumExtent()
            self.real_space.setLongestValidSegmentFraction(min(1.0, resolution / extent))
        for so3 in self.rotation_spaces:
            # An SO(3) distance d is a rotation of 2 d [rad].
            fraction = 0.5 * resolution / so3.getMaximumExtent()
            so3.setLongestValidSegmentFraction(min(1.0, fraction))

    def to_vector(self, state) -> np.ndarray:
        """The flat coordinate vector of an OMPL state, shape ``(n,)``."""
        m = self.real_count
        if not self.compound:
            u = np.fromiter(map(state.__getitem__, range(m)), float, m)
            return u if self.unscaled else u * self.real_scale
        values = [0.0] * self.layout.n
        if m:
            real = state[0]
            for j, i, scale in self._real_slots:
                values[i] = real[j] * scale
        for k, (i, j, l) in enumerate(self.layout.rotations):
            q = state[self.rotation_offset + k]
            values[i], values[j], values[l] = quaternion_to_euler_xyz(q.x, q.y, q.z, q.w)
        return np.array(values)

    def to_state(self, x: np.ndarray, state) -> None:
        """Write the coordinate vector ``x`` into the OMPL state ``state``."""
        layout = self.layout
        u = x[layout.real] / self.real_scale
        if not self.compound:
            for j in range(self.real_count):
                state[j] = float(u[j])
            return
        if self.real_count:
            real = state[0]
            for j in range(self.real_count):
                real[j] = float(u[j])
        for k, r in enumerate(layout.rotations):
            q = state[self.rotation_offset + k]
            q.x, q.y, q.z, q.w = euler_xyz_to_quaternion(*(float(v) for v in x[list(r)]))

    def new_state(self, x: np.ndarray):
        state = self.space.allocState()
        self.to_state(x, state)
        return state


# --------------------------------------------------------------------------- arguments


def checked_number(what: str, value, *, minimum: float | None = None, unit: str = "") -> float:
    """``value`` as a finite float above 0 (or at least ``minimum``), else PlanningError."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = math.nan
    if isinstance(value, bool) or not math.isfinite(x) or (x < minimum if minimum is not None else x <= 0):
        which = f"a finite number >= {minimum:g}" if minimum is not None else "a positive finite number"
        raise PlanningError(f"{what} must be {which}{unit}, got {value!r}")
    return x


def checked_count(what: str, value, *, minimum: int) -> int:
    """``value`` as an integer of at least ``minimum``, else PlanningError."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise PlanningError(f"{what} must be an integer of at least {minimum}, got {value!r}")
    return int(value)
