"""Sampling-based planning in the operational space of one or several robots, with OMPL.

This is the only module of the project that imports ``ompl``. It knows nothing of
kinematics: the rest of the planner gives it a description of the operational space
(:class:`RobotSpace`), two Python callables on flat coordinate vectors and a start and a
goal, and gets back numpy arrays in a :class:`PlanResult`.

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

Planners
    ``RRTConnect`` (default), ``RRT``, ``RRTstar``, ``BITstar``, ``PRM`` and ``KPIECE1``,
    each checked here with a Python motion validator on a wall-with-a-gap problem (every
    tree vertex and edge, and every returned segment, re-checked at fine resolution).
    OMPL's ``checkMotion(s1, s2, lastValid)`` overload reaches the Python ``checkMotion``
    but never fills ``lastValid``. RRTConnect, RRT, RRTstar, BITstar and PRM never use
    that overload. KPIECE1 uses it to keep the valid part of a rejected motion; it is
    routed safely by setting its minimum valid path fraction to 1, so a rejected motion is
    simply dropped. Refused, with the accepted list: the lazy KPIECE variants
    (LBKPIECE1, the default of OMPL for real-vector spaces, cuts its lazily checked paths
    at ``lastValid``; BKPIECE1), and every planner not verified here.

    RRTstar and BITstar optimise until ``time_limit`` (or ``max_checks``); the others
    stop at the first exact solution. KPIECE1 only approaches the goal, so its default
    ``goal_tolerance`` is 1 % of the space's maximum extent (the path is then completed by
    a checked motion to the exact goal). BITstar with the path-length objective needs
    OMPL's informed sampler, which rejects compound spaces: it is refused with
    ``rotation="so3"``. PRM is multi-threaded inside OMPL: its paths are not reproducible
    and a Python termination condition deadlocks it, so ``max_checks`` is refused for it.

Reproducibility
    ``seed`` reseeds OMPL's random generator (with ``seed + 1``: OMPL ignores 0) at the
    start of each call. A planner that stops at its first exact solution (RRTConnect, RRT,
    KPIECE1) then returns the identical path on every run, in the same process or another.
    Time-limited runs of RRTstar and BITstar are reproducible only with ``max_checks``, a
    budget of validity checks independent of the machine's speed.

Output
    OMPL's console output is silenced unless ``verbose=True``. Every OMPL object lives in
    the scope of one :func:`plan` call and is freed before it returns.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from .exceptions import PlanningError

__all__ = [
    "PLANNERS",
    "Coordinate",
    "PlanResult",
    "PlanStats",
    "RobotSpace",
    "coordinate_bounds",
    "coordinate_labels",
    "interpolate_path",
    "plan",
]

PLANNERS = ("RRTConnect", "RRT", "RRTstar", "BITstar", "PRM", "KPIECE1")
"""Planner names accepted by :func:`plan`."""

OPTIMIZING_PLANNERS = ("RRTstar", "BITstar")
"""Planners that use the objective; the others stop at their first exact solution."""

_EXACT_GOAL_PLANNERS_TOLERANCE = 1e-6
"""Default goal tolerance of planners that reach the goal state itself."""

_KPIECE_TOLERANCE_FRACTION = 0.01
"""KPIECE1's default goal tolerance, as a fraction of the space's maximum extent."""

_PROGRESS_PERIOD = 0.2  # [s] minimum wall time between two progress calls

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


def _as_spaces(spaces: RobotSpace | Sequence[RobotSpace]) -> tuple[RobotSpace, ...]:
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
    return tuple(f"{s.robot}.{c.name}" for s in _as_spaces(spaces) for c in s.coordinates)


def coordinate_bounds(spaces: RobotSpace | Sequence[RobotSpace]) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the flat coordinate vector, each of shape ``(n,)``."""
    coords = [c for s in _as_spaces(spaces) for c in s.coordinates]
    return np.array([c.low for c in coords]), np.array([c.high for c in coords])


# --------------------------------------------------------------------------- rotations


def _euler_xyz_to_quaternion(rx: float, ry: float, rz: float) -> tuple[float, float, float, float]:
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


def _quaternion_to_euler_xyz(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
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


class _Layout:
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
            q0 = _euler_xyz_to_quaternion(*x0[list(r)])
            q1 = _euler_xyz_to_quaternion(*x1[list(r)])
            d += _rotation_angle(q0, q1)
        return d

    def interpolate(self, x0: np.ndarray, x1: np.ndarray, ts: np.ndarray) -> np.ndarray:
        """States at fractions ``ts`` of the motion ``x0 -> x1``, shape ``(len(ts), n)``.

        Linear in the real-vector part, spherical (slerp) for SO(3) rotations.
        """
        out = x0[None, :] + ts[:, None] * (x1 - x0)[None, :]
        for r in self.rotations:
            q0 = _euler_xyz_to_quaternion(*x0[list(r)])
            q1 = _euler_xyz_to_quaternion(*x1[list(r)])
            for k, t in enumerate(ts):
                out[k, list(r)] = _quaternion_to_euler_xyz(*_slerp(q0, q1, float(t)))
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
    resolution = _number("resolution", resolution)
    layout = _Layout(_as_spaces(spaces), _number("length_scale", length_scale))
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


class _OmplSpace:
    """The OMPL state space of a layout and the conversions between its states and vectors."""

    def __init__(self, layout: _Layout):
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
            values[i], values[j], values[l] = _quaternion_to_euler_xyz(q.x, q.y, q.z, q.w)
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
            q.x, q.y, q.z, q.w = _euler_xyz_to_quaternion(*(float(v) for v in x[list(r)]))

    def new_state(self, x: np.ndarray):
        state = self.space.allocState()
        self.to_state(x, state)
        return state


class _PythonMotionValidator(ob.MotionValidator):
    """OMPL motion validator calling a Python function of two OMPL states."""

    def __init__(self, si, check):
        super().__init__(si)
        self._check = check

    def checkMotion(self, s1, s2):
        return self._check(s1, s2)


class _MaxStateCostObjective(ob.OptimizationObjective):
    """Cost of a path = the largest state cost along it; OMPL minimises it.

    With ``state_cost = -clearance`` the optimal path maximises its minimum clearance.
    Costs combine by ``max``, the identity is ``-inf``, and the cost threshold is ``-inf``
    so no finite cost ends the optimisation early.
    """

    def __init__(self, si, motion_cost, state_cost):
        super().__init__(si)
        self._motion_cost = motion_cost
        self._state_cost = state_cost
        self.setCostThreshold(ob.Cost(-math.inf))

    def stateCost(self, s):
        return ob.Cost(self._state_cost(s))

    def motionCost(self, s1, s2):
        return ob.Cost(self._motion_cost(s1, s2))

    def combineCosts(self, c1, c2):
        a, b = c1.value(), c2.value()
        return ob.Cost(a if a >= b else b)

    def identityCost(self):
        return ob.Cost(-math.inf)


# --------------------------------------------------------------------------- result


@dataclass(frozen=True)
class PlanStats:
    """Counts of one planning run (the planner's search only, not the re-checks)."""

    validity_checks: int
    """Calls of ``is_state_valid`` (including those made for motion checks)."""
    motion_checks: int
    """Motions checked: calls of ``check_motion``, or of OMPL's discrete validator."""
    vertices: int | None
    """Vertices in the planner's data (tree or roadmap), ``None`` if unavailable."""
    ompl_status: str
    """OMPL's planner status (``"Exact solution"``, ``"Timeout"``...)."""


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Outcome of :func:`plan`: a checked path, or a diagnosis of why there is none."""

    found: bool
    """A path from start to goal was found and passed the independent re-check."""
    exact: bool
    """OMPL reported an exact solution (goal reached within ``goal_tolerance``)."""
    path: np.ndarray
    """Waypoints, shape ``(k, n)``, read-only. When found: the checked path from start to
    goal. Otherwise the closest approach if OMPL gave an approximate solution, the path
    that failed the re-check if that happened, or an empty ``(0, n)`` array."""
    planner: str
    """Name of the planner used."""
    seed: int | None
    """Seed given (``None``: OMPL's random seed)."""
    planning_time: float
    """Wall time of the search [s]."""
    simplify_time: float
    """Wall time of the simplification and of the re-checks [s]."""
    stats: PlanStats
    """Counts of the search."""
    message: str
    """One-paragraph diagnosis, for people."""
    spaces: tuple[RobotSpace, ...]
    """The spaces the path lives in."""
    length_scale: float = 1.0
    """Length [m] weighing as much as one radian in distances."""
    cost: float | None = None
    """Objective value of ``path`` when found: its length (OMPL distance) or its largest
    state cost."""

    @property
    def waypoints(self) -> np.ndarray:
        """The waypoints of the path, shape ``(k, n)`` (the same array as ``path``)."""
        return self.path

    def interpolate(self, resolution: float) -> np.ndarray:
        """The path with states inserted at most ``resolution`` apart, see :func:`interpolate_path`."""
        return interpolate_path(self.path, self.spaces, resolution, length_scale=self.length_scale)


def _result(**fields) -> PlanResult:
    path = np.ascontiguousarray(fields.pop("path"), dtype=float)
    path.flags.writeable = False
    return PlanResult(path=path, **fields)


# --------------------------------------------------------------------------- planning


def _planner_name(planner: str) -> str:
    if isinstance(planner, str):
        for name in PLANNERS:
            if name.lower() == planner.lower():
                return name
    refused = {
        "lbkpiece1": "it relies on the lastValid motion check, which Python validators cannot fill",
        "bkpiece1": "it relies on the lastValid motion check, which Python validators cannot fill",
    }
    why = refused.get(str(planner).lower())
    because = f" ({why})" if why else ""
    raise PlanningError(f"planner {planner!r} is not supported{because}; accepted: {list(PLANNERS)}")


def _number(what: str, value, *, minimum: float | None = None, unit: str = "") -> float:
    """``value`` as a finite float above 0 (or at least ``minimum``), else PlanningError."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = math.nan
    if isinstance(value, bool) or not math.isfinite(x) or (x < minimum if minimum is not None else x <= 0):
        which = f"a finite number >= {minimum:g}" if minimum is not None else "a positive finite number"
        raise PlanningError(f"{what} must be {which}{unit}, got {value!r}")
    return x


def _count(what: str, value, *, minimum: int) -> int:
    """``value`` as an integer of at least ``minimum``, else PlanningError."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise PlanningError(f"{what} must be an integer of at least {minimum}, got {value!r}")
    return int(value)


def _ompl_seed(seed: int) -> int:
    return seed % 0xFFFFFFFF + 1


def _make_planner(name: str, si, space: _OmplSpace):
    if name == "KPIECE1":
        if space.compound:
            if space.real_space is None:
                raise PlanningError(
                    "KPIECE1 projects states on the real-vector coordinates, and these "
                    "spaces have none (only SO(3) rotations); choose another planner"
                )
            space.space.registerDefaultProjection(ob.SubspaceProjectionEvaluator(space.space, 0))
        planner = og.KPIECE1(si)
        # A rejected motion is dropped instead of cut at lastValid, which Python
        # motion validators do not fill.
        planner.setMinValidPathFraction(1.0)
        return planner
    return getattr(og, name)(si)


def plan(
    spaces: RobotSpace | Sequence[RobotSpace],
    is_state_valid: Callable[[np.ndarray], bool],
    check_motion: Callable[[np.ndarray, np.ndarray], bool] | None,
    start,
    goal,
    *,
    planner: str = "RRTConnect",
    time_limit: float = 10.0,
    seed: int | None = 0,
    simplify: bool = True,
    objective: Literal["length"] | Callable[[np.ndarray], float] = "length",
    goal_tolerance: float | None = None,
    resolution: float | None = None,
    length_scale: float = 1.0,
    max_checks: int | None = None,
    progress: Callable[[float, int], object] | None = None,
    verbose: bool = False,
) -> PlanResult:
    """Plan a motion from ``start`` to ``goal`` in the compound space of ``spaces``.

    Args:
        spaces: One robot's space, or several moving together; the flat vector is the
            concatenation of their coordinates in order.
        is_state_valid: ``is_state_valid(x) -> bool`` for a flat vector ``x`` of shape ``(n,)``.
        check_motion: ``check_motion(x0, x1) -> bool``: whether the straight motion (slerp
            for SO(3)) from the valid ``x0`` to ``x1`` is valid. It is only asked about
            motions whose end ``x1`` passed ``is_state_valid``. ``None``: OMPL's discrete
            validator checks states every ``resolution`` with ``is_state_valid``.
        start: Start vector, shape ``(n,)``, within the bounds.
        goal: Goal vector, shape ``(n,)``, within the bounds.
        planner: One of :data:`PLANNERS` (case-insensitive).
        time_limit: Maximum search time [s]; the simplification has the same cap.
        seed: Seed of OMPL's random generator, set at each call; ``None`` keeps OMPL's.
        simplify: Shorten the path with OMPL's simplifier (using only the given
            validators), keep it only if it passes the re-check (and, for a state-cost
            objective, does not raise the path's cost).
        objective: ``"length"``, or ``state_cost(x) -> float``: the path's cost is then the
            largest state cost along it (motions sampled every ``resolution``), which
            RRTstar and BITstar minimise (e.g. ``-clearance`` maximises the minimum
            clearance). Needs an optimizing planner.
        goal_tolerance: OMPL distance within which the goal counts as reached (default
            1e-6, KPIECE1 1 % of the maximum extent). A path ending within the tolerance
            is completed by a checked motion to the exact goal when that motion is valid.
        resolution: OMPL distance between the states checked along a motion (and
            sampled for a state-cost objective); default: OMPL's, 1 % of the extent of
            each subspace.
        length_scale: Length [m] weighing as much as one radian.
        max_checks: Stop the search after this many validity checks: a budget that makes
            RRTstar and BITstar reproducible (not available with PRM).
        progress: ``progress(elapsed_s, n_checks)``, called from the validity checks at
            most every 0.2 s of wall time (OMPL holds the GIL while it plans).
        verbose: Show OMPL's console output.

    Returns:
        A :class:`PlanResult`; not finding a path is reported there, not raised.

    Raises:
        PlanningError: For malformed requests (wrong length, NaN, out-of-bounds start or
            goal, unknown planner, bad options) and OMPL failures. Exceptions raised by
            the callables propagate unchanged.
    """
    length_scale = _number("length_scale", length_scale)
    layout = _Layout(_as_spaces(spaces), length_scale)
    x_start = layout.configuration("start", start)
    x_goal = layout.configuration("goal", goal)
    name = _planner_name(planner)
    for what, fn, optional in (
        ("is_state_valid", is_state_valid, False),
        ("check_motion", check_motion, True),
        ("progress", progress, True),
    ):
        if not (callable(fn) or (optional and fn is None)):
            raise PlanningError(f"{what} must be callable{' or None' if optional else ''}, got {fn!r}")
    time_limit = _number("time_limit", time_limit, unit=" of seconds")
    seed = None if seed is None else _count("seed", seed, minimum=0)
    resolution = None if resolution is None else _number("resolution", resolution)
    goal_tolerance = None if goal_tolerance is None else _number("goal_tolerance", goal_tolerance, minimum=0.0)
    if max_checks is not None:
        max_checks = _count("max_checks", max_checks, minimum=1)
        if name == "PRM":
            raise PlanningError(
                "max_checks is not available with PRM: PRM searches its roadmap in a second "
                "thread, where a Python termination condition deadlocks; use time_limit"
            )
    if callable(objective):
        if name not in OPTIMIZING_PLANNERS:
            raise PlanningError(
                f"a state-cost objective needs an optimizing planner {list(OPTIMIZING_PLANNERS)}; "
                f"{name} ignores objectives"
            )
    elif objective != "length":
        raise PlanningError(f"objective must be 'length' or a callable state_cost(x) -> float, got {objective!r}")
    elif name == "BITstar" and layout.rotations:
        raise PlanningError(
            "BITstar with the length objective needs OMPL's informed sampler, which does not "
            "support SO(3) rotations in a compound space; use rotation='euler' or another planner"
        )

    previous_level = ou.getLogLevel()
    try:
        # Reseeding after the first plan of a process is logged by OMPL as an error,
        # although the new seed does take effect for every generator created afterwards.
        ou.setLogLevel(ou.LOG_NONE)
        if seed is not None:
            ou.RNG.setSeed(_ompl_seed(seed))
        ou.setLogLevel(ou.LOG_INFO if verbose else ou.LOG_NONE)
        return _plan(
            layout,
            is_state_valid,
            check_motion,
            x_start,
            x_goal,
            name=name,
            time_limit=time_limit,
            seed=seed,
            simplify=simplify,
            state_cost=objective if callable(objective) else None,
            goal_tolerance=goal_tolerance,
            resolution=resolution,
            max_checks=max_checks,
            progress=progress,
        )
    except BaseException as e:
        _drop_ompl_references(e.__traceback__)
        raise
    finally:
        gc.collect()  # OMPL's destructors run silenced too
        ou.setLogLevel(previous_level)


def _drop_ompl_references(tb) -> None:
    """Clear the finished frames of this module in a traceback, which hold OMPL objects.

    A traceback kept until the interpreter exits (``sys.last_traceback``) would otherwise
    keep OMPL objects alive and make nanobind report them as leaked.
    """
    module_globals = globals()
    while tb is not None:
        frame = tb.tb_frame
        if frame.f_globals is module_globals:
            try:
                frame.clear()
            except RuntimeError:  # still executing
                pass
        tb = tb.tb_next


def _plan(
    layout: _Layout,
    is_state_valid,
    check_motion,
    x_start: np.ndarray,
    x_goal: np.ndarray,
    *,
    name: str,
    time_limit: float,
    seed: int | None,
    simplify: bool,
    state_cost,
    goal_tolerance: float | None,
    resolution: float | None,
    max_checks: int | None,
    progress,
) -> PlanResult:
    space = _OmplSpace(layout)
    to_vector = space.to_vector
    counts = [0, 0]  # validity checks, motion checks
    errors: list[BaseException] = []  # first exception raised by a callable
    clock = time.perf_counter
    t_begin = clock()
    next_report = [t_begin + _PROGRESS_PERIOD]
    rotation_in_bounds = layout.rotation_in_bounds if layout.rotations else None

    def valid_vector(x: np.ndarray) -> bool:
        counts[0] += 1
        try:
            if progress is not None:
                now = clock()
                if now >= next_report[0]:
                    next_report[0] = now + _PROGRESS_PERIOD
                    progress(now - t_begin, counts[0])
            if rotation_in_bounds is not None and not rotation_in_bounds(x):
                return False
            return bool(is_state_valid(x))
        except BaseException as e:
            errors.append(e)
            raise

    def valid_state(state) -> bool:
        return valid_vector(to_vector(state))

    def motion_valid(s1, s2) -> bool:
        counts[1] += 1
        x1 = to_vector(s2)
        if not valid_vector(x1):
            return False
        x0 = to_vector(s1)
        try:
            return bool(check_motion(x0, x1))
        except BaseException as e:
            errors.append(e)
            raise

    def cost_of(x: np.ndarray) -> float:
        try:
            c = float(state_cost(x))
        except BaseException as e:
            errors.append(e)
            raise
        if math.isnan(c):
            e = PlanningError(f"state_cost returned NaN at x={x.tolist()}")
            errors.append(e)
            raise e
        return c

    def motion_cost(s1, s2) -> float:
        x0, x1 = to_vector(s1), to_vector(s2)
        steps = max(1, space.space.validSegmentCount(s1, s2))
        points = layout.interpolate(x0, x1, np.arange(steps + 1) / steps)
        return max(cost_of(p) for p in points)

    def state_cost_of(s) -> float:
        return cost_of(to_vector(s))

    ss = og.SimpleSetup(space.space)
    si = ss.getSpaceInformation()
    if resolution is not None:
        space.set_resolution(float(resolution))
    ss.setStateValidityChecker(valid_state)
    if check_motion is not None:
        si.setMotionValidator(_PythonMotionValidator(si, motion_valid))
    # Only the optimizing planners get an objective: given one, PRM would keep improving
    # its path until the time limit instead of stopping at the first solution.
    if state_cost is not None:
        ss.setOptimizationObjective(_MaxStateCostObjective(si, motion_cost, state_cost_of))
    elif name in OPTIMIZING_PLANNERS:
        ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    if goal_tolerance is None:
        if name == "KPIECE1":
            goal_tolerance = _KPIECE_TOLERANCE_FRACTION * space.space.getMaximumExtent()
        else:
            goal_tolerance = _EXACT_GOAL_PLANNERS_TOLERANCE
    start_state, goal_state = space.new_state(x_start), space.new_state(x_goal)
    ss.setStartAndGoalStates(start_state, goal_state, float(goal_tolerance))
    empty = np.empty((0, layout.n))
    common = {"planner": name, "seed": seed, "spaces": layout.spaces, "length_scale": layout.length_scale}

    def outcome(
        found, exact, path, message, *, planning_time=0.0, simplify_time=0.0, status="", vertices=None, cost=None
    ):
        stats = PlanStats(counts[0], counts[1], vertices, status)
        return _result(
            found=found,
            exact=exact,
            path=path,
            message=message,
            planning_time=planning_time,
            simplify_time=simplify_time,
            stats=stats,
            cost=cost,
            **common,
        )

    for what, x in (("start", x_start), ("goal", x_goal)):
        if not valid_vector(x):
            return outcome(False, False, empty, f"the {what} is invalid: is_state_valid({what}) is False")

    try:
        ss.setPlanner(_make_planner(name, si, space))
        ss.setup()
    except RuntimeError as e:
        raise PlanningError(f"OMPL could not set up {name}: {e}") from e

    termination = ob.plannerOrTerminationCondition(
        ob.timedPlannerTerminationCondition(time_limit),
        ob.exactSolnPlannerTerminationCondition(ss.getProblemDefinition()),
    )
    if max_checks is not None:
        termination = ob.plannerOrTerminationCondition(
            termination, ob.PlannerTerminationCondition(lambda: counts[0] >= max_checks)
        )
    t0 = clock()
    try:
        status = ss.solve(termination)
    except RuntimeError as e:
        if errors:
            raise errors[0] from None
        raise PlanningError(f"OMPL failed while planning with {name}: {e}") from e
    if errors:  # an exception swallowed on the C++ side
        raise errors[0]
    planning_time = clock() - t0
    status_text = status.asString()
    status_type = status.getStatus()
    search_counts = list(counts)
    if check_motion is None:
        search_counts[1] = si.getMotionValidator().getCheckedMotionCount()
    vertices = None
    if name != "BITstar":  # BITstar's getPlannerData keeps the space information alive forever
        data = ob.PlannerData(si)
        ss.getPlannerData(data)
        vertices = data.numVertices()
        del data

    def search_outcome(found, exact, path, message, *, simplify_time=0.0, cost=None):
        counts[:] = search_counts
        return outcome(
            found,
            exact,
            path,
            message,
            planning_time=planning_time,
            simplify_time=simplify_time,
            status=status_text,
            vertices=vertices,
            cost=cost,
        )

    budget_hit = max_checks is not None and search_counts[0] >= max_checks
    limit = f"the budget of {max_checks} validity checks" if budget_hit else f"{time_limit:g} s"
    if vertices is None:
        explored = f"after {search_counts[0]} validity checks"
    else:
        explored = f"after {vertices} states explored ({search_counts[0]} validity checks)"
    if status_type == ob.PlannerStatus.APPROXIMATE_SOLUTION:
        approximate = np.array([to_vector(s) for s in ss.getSolutionPath().getStates()])
        gap = ss.getProblemDefinition().getSolutionDifference()
        return search_outcome(
            False,
            False,
            approximate,
            f"no solution within {limit} {explored}; the closest approach, returned as the "
            f"approximate path, ends at distance {gap:.3g} from the goal",
        )
    if status_type != ob.PlannerStatus.EXACT_SOLUTION:
        return search_outcome(False, False, empty, f"no solution within {limit} {explored} ({status_text})")

    # --- exact solution: simplify, re-check, complete to the exact goal
    t1 = clock()
    raw = ss.getSolutionPath()
    raw_states = list(raw.getStates())

    def segment_valid(x0, x1, s0, s1) -> bool:
        if check_motion is None:
            return bool(si.checkMotion(s0, s1))
        try:
            return bool(check_motion(x0, x1))
        except BaseException as e:
            errors.append(e)
            raise

    def first_failure(vectors, states) -> str | None:
        for i, x in enumerate(vectors):
            if not valid_vector(x):
                return f"waypoint {i} is invalid"
        for i in range(len(vectors) - 1):
            if not segment_valid(vectors[i], vectors[i + 1], states[i], states[i + 1]):
                return f"the motion from waypoint {i} to {i + 1} is invalid"
        return None

    def path_cost(vectors, states) -> float:
        if len(states) < 2:
            return 0.0 if state_cost is None else cost_of(vectors[0])
        if state_cost is None:
            return sum(layout.distance(a, b) for a, b in zip(vectors[:-1], vectors[1:], strict=True))
        return max(motion_cost(a, b) for a, b in zip(states[:-1], states[1:], strict=True))

    what = "length" if state_cost is None else "largest state cost"
    raw_vectors = [to_vector(s) for s in raw_states]
    notes = []
    chosen_vectors, chosen_states = raw_vectors, raw_states
    failure = first_failure(raw_vectors, raw_states)
    if failure is not None:
        return search_outcome(
            False,
            True,
            np.array(raw_vectors),
            f"{name} returned a path that fails the re-check: {failure}; is_state_valid and "
            f"check_motion must give the same answer every time they are asked",
            simplify_time=clock() - t1,
        )
    simplified = None
    if simplify and len(raw_states) > 2:
        simplified = og.PathGeometric(raw)
        try:
            ss.getPathSimplifier().simplify(simplified, ob.timedPlannerTerminationCondition(time_limit))
        except RuntimeError as e:
            if errors:
                raise errors[0] from None
            raise PlanningError(f"OMPL failed while simplifying the path: {e}") from e
        if errors:
            raise errors[0]
        states = list(simplified.getStates())
        vectors = [to_vector(s) for s in states]
        failure = first_failure(vectors, states)
        if failure is not None:
            notes.append(f"the simplified path failed the re-check ({failure}), so the unsimplified path is returned")
        else:
            raw_cost, simplified_cost = path_cost(raw_vectors, raw_states), path_cost(vectors, states)
            if simplified_cost > raw_cost:
                notes.append(
                    f"simplification raised the path's {what} from {raw_cost:.4g} to {simplified_cost:.4g}, "
                    f"so the unsimplified path is returned"
                )
            else:
                notes.append(f"simplified from {len(raw_states)} waypoints ({what} {raw_cost:.4g})")
                chosen_vectors, chosen_states = vectors, states

    # Exact endpoints: the planner's copies went through the OMPL state (and a
    # quaternion for SO(3) rotations).
    chosen_vectors = list(chosen_vectors)
    chosen_states = list(chosen_states)
    chosen_vectors[0] = x_start
    end_gap = space.space.distance(chosen_states[-1], goal_state)
    if end_gap <= 1e-12:
        chosen_vectors[-1] = x_goal
    elif segment_valid(chosen_vectors[-1], x_goal, chosen_states[-1], goal_state):
        chosen_vectors.append(x_goal)
        chosen_states.append(goal_state)
    else:
        notes.append(
            f"the path ends at distance {end_gap:.3g} from the goal (within goal_tolerance); "
            f"the motion to the exact goal is invalid"
        )
    cost = path_cost(chosen_vectors, chosen_states)
    simplify_time = clock() - t1
    del simplified, raw, raw_states, chosen_states
    message = (
        f"{name} found a path of {len(chosen_vectors)} waypoints ({what} {cost:.4g}) in "
        f"{planning_time:.3g} s {explored}"
    )
    if notes:
        message += "; " + "; ".join(notes)
    return search_outcome(True, True, np.array(chosen_vectors), message, simplify_time=simplify_time, cost=cost)
