"""Where the camera of a view stands: the scene's bounding box seen from about 30 deg above, from the best side.

Every view (``show``, ``animate``, the HTML pages) is framed by the boxes of what it draws:
the robots (at every pose they take), their operational bounds, and the obstacles that
matter (those near the robots). The camera looks at the centre of that box from
``ELEVATION`` above the horizontal, from the azimuth (every ``AZIMUTH_STEP``) that best
shows the scene:

- the robots apart from each other (two robots seen one behind the other overlap),
- the obstacles that matter seen broadside (a thin plate seen face-on, not edge-on),
- no robot hidden behind an opaque obstacle,

with a slight preference for a view from the front right (``PREFERRED_AZIMUTH``). A
scene's ``[view]`` table fixes any of target, azimuth, elevation, distance or position.
The distance is left to the page, which fits the boxes' corners into the window it
actually has and centres their picture (:mod:`planner.playback.overlay`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..scene import View
from .visuals import ShapeKind, VisualShape

ELEVATION = math.radians(30.0)
"""Default height of the camera above the horizontal plane through the target [rad]."""
AZIMUTH_STEP = math.radians(15.0)
"""Azimuths tried [rad]."""
PREFERRED_AZIMUTH = math.radians(-60.0)
"""Among equally good sides, the camera prefers this one (front right, +x to the right) [rad]."""
MATTER_DISTANCE = 0.5
"""An obstacle matters when its box comes within this fraction of the robots' box diagonal of it."""


@dataclass(frozen=True)
class Box:
    """An oriented box: centre, rotation (columns: its axes in the world) and half sizes [scene unit]."""

    centre: np.ndarray
    """(3,)."""
    R: np.ndarray
    """(3, 3)."""
    half: np.ndarray
    """(3,)."""

    def corners(self) -> np.ndarray:
        """The 8 corners in the world, (8, 3)."""
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        return self.centre + (signs * self.half) @ self.R.T

    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (low, high) in the world."""
        extent = np.abs(self.R) @ self.half
        return self.centre - extent, self.centre + extent

    def projected_area(self, d: np.ndarray) -> float:
        """Area of the box's shadow on a plane perpendicular to the unit vector ``d``."""
        a, b, c = 2 * self.half
        faces = np.array([b * c, a * c, a * b])
        return float(np.sum(np.abs(self.R.T @ d) * faces))

    def largest_area(self) -> float:
        """The largest shadow over every direction."""
        a, b, c = 2 * self.half
        return float(np.linalg.norm([b * c, a * c, a * b]))

    def hit_by(self, p0: np.ndarray, p1: np.ndarray) -> bool:
        """Whether the segment p0 -> p1 crosses the box (slab test in the box's frame)."""
        a, b = self.R.T @ (p0 - self.centre), self.R.T @ (p1 - self.centre)
        lo, hi = 0.0, 1.0
        for k in range(3):
            d = b[k] - a[k]
            if abs(d) < 1e-15:
                if abs(a[k]) > self.half[k]:
                    return False
                continue
            t0, t1 = sorted(((-self.half[k] - a[k]) / d, (self.half[k] - a[k]) / d))
            lo, hi = max(lo, t0), min(hi, t1)
            if lo > hi:
                return False
        return True


def shape_box(shape: VisualShape, T: np.ndarray) -> Box | None:
    """The oriented box around ``shape`` posed at ``T`` (None for frames, which are not scene objects)."""
    s = shape.size
    kind = shape.kind
    if kind is ShapeKind.FRAME:
        return None
    if kind is ShapeKind.BOX:
        half = np.array(s) / 2
    elif kind is ShapeKind.SPHERE:
        half = np.full(3, s[0])
    elif kind is ShapeKind.CYLINDER:
        half = np.array([s[0], s[0], s[1] / 2])
    elif kind is ShapeKind.CAPSULE:
        half = np.array([s[0], s[0], s[1] / 2 + s[0]])
    else:  # mesh, line: the box of the vertices, in the shape's frame
        lo, hi = shape.vertices.min(axis=0), shape.vertices.max(axis=0)
        centre = T[:3, :3] @ ((lo + hi) / 2) + T[:3, 3]
        return Box(centre, T[:3, :3].copy(), np.maximum((hi - lo) / 2, 1e-9))
    return Box(T[:3, 3].copy(), T[:3, :3].copy(), half)


@dataclass(frozen=True)
class Framed:
    """What a view frames, sorted by role."""

    robots: dict[str, list[Box]]
    """Robot name -> the boxes of its shapes (at every pose drawn)."""
    obstacles: list[tuple[Box, bool]]
    """Obstacle boxes, each with whether it is opaque."""
    extra: list[Box]
    """Other boxes to keep in the frame (operational bounds)."""


@dataclass(frozen=True)
class Camera:
    """A view's camera (world frame, z up) and the box it frames."""

    target: np.ndarray
    """Point looked at, (3,) [scene unit]."""
    direction: np.ndarray
    """Unit vector from the target towards the camera, (3,)."""
    distance: float | None
    """Camera distance from the target [scene unit]; None: fit ``corners`` into the window."""
    corners: np.ndarray
    """Corners of the boxes framed (each robot's, each obstacle that matters, the bounds), (n, 3) [scene unit]."""
    azimuth: float
    """[rad] about z from +x."""
    elevation: float
    """[rad] above the horizontal."""
    fixed_target: bool = False
    """The target was given (the scene's [view]): the page keeps it instead of centring the picture."""


def _union(boxes: list[Box]) -> tuple[np.ndarray, np.ndarray]:
    bounds = [b.aabb() for b in boxes]
    return np.min([lo for lo, _ in bounds], axis=0), np.max([hi for _, hi in bounds], axis=0)


def _gap(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    """Distance between two axis-aligned boxes (0 when they overlap)."""
    return float(np.linalg.norm(np.maximum(0.0, np.maximum(a[0] - b[1], b[0] - a[1]))))


def mattering(framed: Framed) -> list[tuple[Box, bool]]:
    """The obstacles near the robots (all of them when there is no robot)."""
    robot_boxes = [b for boxes in framed.robots.values() for b in boxes] + framed.extra
    if not robot_boxes:
        return list(framed.obstacles)
    around = _union(robot_boxes)
    reach = MATTER_DISTANCE * float(np.linalg.norm(around[1] - around[0]))
    return [(b, opaque) for b, opaque in framed.obstacles if _gap(b.aabb(), around) <= reach]


def direction(azimuth: float, elevation: float) -> np.ndarray:
    """Unit vector from the target towards a camera at ``azimuth`` and ``elevation`` [rad]."""
    return np.array([math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth),
                     math.sin(elevation)])


def side_score(framed: Framed, near: list[tuple[Box, bool]], target: np.ndarray, radius: float,
               azimuth: float, elevation: float) -> float:
    """How well a camera at ``azimuth`` shows the scene (the terms of the module docstring); higher is better."""
    d = direction(azimuth, elevation)
    centres = {name: np.mean([b.centre for b in boxes], axis=0) for name, boxes in framed.robots.items() if boxes}
    names = sorted(centres)
    apart = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            v = centres[b] - centres[a]
            n = float(np.linalg.norm(v))
            if n > 1e-12:
                apart.append(float(np.linalg.norm(np.cross(v, d))) / n)
    separation = float(np.mean(apart)) if apart else 1.0
    broadside = float(np.mean([b.projected_area(d) / max(b.largest_area(), 1e-300) for b, _ in near])) \
        if near else 1.0
    eye = target + 3.0 * radius * d
    hidden = [any(b.hit_by(eye, c) for b, opaque in near if opaque) for c in centres.values()]
    seen = 1.0 - (float(np.mean(hidden)) if hidden else 0.0)
    front = 0.5 * (1.0 + math.cos(azimuth - PREFERRED_AZIMUTH))
    return separation + broadside + 2.0 * seen + 0.25 * front


def choose_camera(framed: Framed, view: View | None = None) -> Camera:
    """The camera of a view of ``framed`` (module docstring); ``view`` fixes what the scene file gives."""
    view = view or View()
    near = mattering(framed)
    items = [_box_of(bs) for bs in framed.robots.values() if bs] + framed.extra + [b for b, _ in near]
    if not items:
        items = [Box(np.zeros(3), np.eye(3), np.full(3, 0.5))]
    corners = np.concatenate([b.corners() for b in items])
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    target = np.array(view.target, dtype=float) if view.target is not None else (lo + hi) / 2
    if view.position is not None:
        offset = np.array(view.position, dtype=float) - target
        distance = float(np.linalg.norm(offset))
        d = offset / distance
        return Camera(target, d, distance, corners, math.atan2(d[1], d[0]), math.asin(max(-1.0, min(1.0, d[2]))),
                      True)
    elevation = ELEVATION if view.elevation is None else view.elevation
    if view.azimuth is not None:
        azimuth = view.azimuth
    else:
        radius = 0.5 * float(np.linalg.norm(hi - lo))
        tries = np.arange(0.0, 2 * math.pi - 1e-9, AZIMUTH_STEP)
        scores = [side_score(framed, near, target, radius, a, elevation) for a in tries]
        azimuth = float(tries[int(np.argmax(np.round(scores, 9)))])
    d = direction(azimuth, elevation)
    if view.target is None:
        target = _centred(target, d, corners)
    return Camera(target, d, view.distance, corners, azimuth, elevation, view.target is not None)


def _box_of(boxes: list[Box]) -> Box:
    """The axis-aligned box around ``boxes``."""
    lo, hi = _union(boxes)
    return Box((lo + hi) / 2, np.eye(3), np.maximum((hi - lo) / 2, 1e-9))


def _centred(target: np.ndarray, d: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """``target`` moved across the view so that the corners' picture is centred (seen from far along ``d``)."""
    right = np.cross([0.0, 0.0, 1.0], d)
    right = right / np.linalg.norm(right) if np.linalg.norm(right) > 1e-9 else np.array([1.0, 0.0, 0.0])
    up = np.cross(d, right)
    v = corners - target
    x, y = v @ right, v @ up
    return target + right * (x.max() + x.min()) / 2 + up * (y.max() + y.min()) / 2


def grid_cell(framed_corners: np.ndarray) -> float:
    """The round grid spacing (1, 2 or 5 times a power of ten) nearest a tenth of the framed box's largest side."""
    extent = float(np.max(np.ptp(framed_corners, axis=0)))
    raw = max(extent / 10.0, 1e-12)
    power = 10.0 ** math.floor(math.log10(raw))
    return min((m * power for m in (1.0, 2.0, 5.0, 10.0)), key=lambda c: abs(math.log(c / raw)))
