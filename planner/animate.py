"""Draw named shapes posed by world transforms over time, as a static HTML page or live."""

from __future__ import annotations

import atexit
import base64
import enum
import functools
import html as html_lib
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType, MappingProxyType, TracebackType
from typing import Any

import numpy as np
import umsgpack
import zmq
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation, Slerp

from .exceptions import PlannerError

with warnings.catch_warnings():
    # meshcat 0.3.2 imports the deprecated zmq.eventloop.ioloop when it loads its server.
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg

__all__ = [
    "AnimationError",
    "Keyframes",
    "LiveViewer",
    "Recording",
    "ShapeKind",
    "ViewerError",
    "VisualShape",
    "frame_times",
    "record",
    "record_scene",
    "write_html",
]

_ROTATION_TOL = 1e-6  # max |R^T R - I| accepted for a rotation block
_BOTTOM_ROW_TOL = 1e-9  # max deviation of a pose's last row from [0, 0, 0, 1]
_TIME_TOL = 1e-9  # [s] slack when snapping the frame grid onto the trajectory's end

# meshcat's msgpack codec (msgpack-lite) maps extension type 0x18 to a Float64Array.
_EXT_FLOAT64 = 0x18
# three.js AnimationAction loop mode.
_THREE_LOOP_REPEAT = 2201

# Child names under a shape's node. The node at the shape's own path is a plain group that
# carries the pose (static or animated); the drawn geometry hangs below it, so geometry
# that needs a fixed offset (three.js cylinders run along +Y) never fights the pose.
_GEOMETRY = "geometry"
_CAP_PLUS_Z = "cap_plus_z"
_CAP_MINUS_Z = "cap_minus_z"

# Rotation by +90 deg about X: takes three.js' cylinder axis (+Y) onto the shape's +Z.
_T_Z_FROM_Y = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


class AnimationError(PlannerError, ValueError):
    """A shape, pose or keyframe given to the animation functions is invalid."""


class ViewerError(PlannerError, RuntimeError):
    """The live meshcat server could not be started or stopped answering."""


class ShapeKind(enum.StrEnum):
    """Kinds of shapes that can be drawn, with the meaning of `VisualShape.size`."""

    BOX = "box"
    """`size` = (x, y, z) full edge lengths [m], centred on the shape frame."""
    CYLINDER = "cylinder"
    """`size` = (radius, length) [m]; axis along local +Z, centred."""
    SPHERE = "sphere"
    """`size` = (radius,) [m]."""
    CAPSULE = "capsule"
    """`size` = (radius, length) [m]; cylinder part along local +Z, centred, plus two caps."""
    MESH = "mesh"
    """`vertices` (n, 3) [m] and `faces` (m, 3); `size` = ()."""
    FRAME = "frame"
    """Red/green/blue axis triad; `size` = (axis_length,) [m]. `color` is not used."""
    LINE = "line"
    """Polyline through `vertices` (k, 3) [m], optional `vertex_colors`; `size` = ()."""


_SIZE_NAMES: dict[ShapeKind, tuple[str, ...]] = {
    ShapeKind.BOX: ("x", "y", "z"),
    ShapeKind.CYLINDER: ("radius", "length"),
    ShapeKind.SPHERE: ("radius",),
    ShapeKind.CAPSULE: ("radius", "length"),
    ShapeKind.MESH: (),
    ShapeKind.FRAME: ("axis_length",),
    ShapeKind.LINE: (),
}


def _readonly(a: NDArray[Any]) -> NDArray[Any]:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class VisualShape:
    """One drawable shape, posed in the world by a 4x4 transform world-from-shape.

    Prefer the constructors (`VisualShape.box(...)`, `.cylinder(...)`, ...), which name
    the size parameters.
    """

    path: str
    """meshcat path below the scene root, e.g. ``"robots/tripod1/leg1_inner"``. No path
    may be a prefix (ancestor) of another: every pose is world-from-shape, not relative."""
    kind: ShapeKind
    """What to draw; a plain string such as ``"box"`` is accepted."""
    size: tuple[float, ...] = ()
    """Dimensions [m]; their meaning depends on `kind` (see `ShapeKind`)."""
    color: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)
    """RGBA in [0, 1]; alpha < 1 draws the shape transparent. RGB alone means alpha 1."""
    vertices: NDArray[np.float64] | None = None
    """(n, 3) mesh vertices or line points [m] in the shape frame; only for mesh / line."""
    faces: NDArray[np.int64] | None = None
    """(m, 3) vertex indices of the mesh triangles; only for mesh."""
    vertex_colors: NDArray[np.float64] | None = None
    """(n, 3) RGB in [0, 1] per vertex (mesh) or point (line); optional."""

    def __post_init__(self) -> None:
        """Check and normalise every field; raise `AnimationError` with the culprit."""
        _check_path(self.path)
        try:
            kind = ShapeKind(self.kind)
        except ValueError:
            accepted = [k.value for k in ShapeKind]
            raise AnimationError(f"shape '{self.path}': unknown kind {self.kind!r}; accepted: {accepted}") from None
        object.__setattr__(self, "kind", kind)

        names = _SIZE_NAMES[kind]
        size = tuple(float(s) for s in np.ravel(np.asarray(self.size, dtype=float)))
        if len(size) != len(names) or not all(np.isfinite(s) and s > 0 for s in size):
            raise AnimationError(
                f"shape '{self.path}' ({kind.value}): size {self.size!r} is invalid; "
                f"expected {len(names)} positive finite value(s) {names}"
            )
        object.__setattr__(self, "size", size)

        color = tuple(float(c) for c in np.ravel(np.asarray(self.color, dtype=float)))
        if len(color) == 3:
            color = (*color, 1.0)
        if len(color) != 4 or not all(0.0 <= c <= 1.0 for c in color):
            raise AnimationError(
                f"shape '{self.path}': color {self.color!r} is invalid; expected RGBA (or RGB)"
                " with every component in [0, 1]"
            )
        object.__setattr__(self, "color", color)

        needs_vertices = kind in (ShapeKind.MESH, ShapeKind.LINE)
        if not needs_vertices:
            for name in ("vertices", "faces", "vertex_colors"):
                if getattr(self, name) is not None:
                    raise AnimationError(
                        f"shape '{self.path}' ({kind.value}) takes no {name}; only mesh and line shapes do"
                    )
            return

        if self.vertices is None:
            raise AnimationError(f"shape '{self.path}' ({kind.value}) needs vertices (n, 3)")
        vertices = np.asarray(self.vertices, dtype=float)
        minimum = 3 if kind is ShapeKind.MESH else 2
        if vertices.ndim != 2 or vertices.shape[1] != 3 or vertices.shape[0] < minimum:
            raise AnimationError(
                f"shape '{self.path}' ({kind.value}): vertices have shape {vertices.shape};"
                f" expected (n, 3) with n >= {minimum}"
            )
        if not np.all(np.isfinite(vertices)):
            raise AnimationError(f"shape '{self.path}': vertices contain NaN or inf")
        object.__setattr__(self, "vertices", _readonly(vertices))

        if kind is ShapeKind.MESH:
            if self.faces is None:
                raise AnimationError(f"shape '{self.path}' (mesh) needs faces (m, 3)")
            faces_in = np.asarray(self.faces)
            if (
                faces_in.ndim != 2
                or faces_in.shape[1] != 3
                or faces_in.shape[0] == 0
                or not np.issubdtype(faces_in.dtype, np.integer)
            ):
                raise AnimationError(
                    f"shape '{self.path}' (mesh): faces have shape {faces_in.shape} and dtype"
                    f" {faces_in.dtype}; expected integer indices of shape (m, 3), m >= 1"
                )
            faces = faces_in.astype(np.int64)
            if faces.min() < 0 or faces.max() >= len(vertices):
                raise AnimationError(
                    f"shape '{self.path}' (mesh): face indices span [{faces.min()},"
                    f" {faces.max()}] but there are {len(vertices)} vertices"
                )
            object.__setattr__(self, "faces", _readonly(faces))
        elif self.faces is not None:
            raise AnimationError(f"shape '{self.path}' (line) takes no faces")

        if self.vertex_colors is not None:
            colors = np.asarray(self.vertex_colors, dtype=float)
            if colors.shape != vertices.shape or not np.all((colors >= 0) & (colors <= 1)):
                raise AnimationError(
                    f"shape '{self.path}': vertex_colors have shape {colors.shape}; expected"
                    f" {vertices.shape} (RGB per vertex) with values in [0, 1]"
                )
            object.__setattr__(self, "vertex_colors", _readonly(colors))

    @classmethod
    def box(cls, path: str, size: ArrayLike, color: Sequence[float] = (0.7, 0.7, 0.7, 1.0)) -> VisualShape:
        """A box of full edge lengths `size` = (x, y, z) [m], centred."""
        return cls(path, ShapeKind.BOX, tuple(np.ravel(size)), tuple(color))

    @classmethod
    def cylinder(
        cls,
        path: str,
        radius: float,
        length: float,
        color: Sequence[float] = (0.7, 0.7, 0.7, 1.0),
    ) -> VisualShape:
        """A cylinder along local +Z, centred; `radius`, `length` [m]."""
        return cls(path, ShapeKind.CYLINDER, (radius, length), tuple(color))

    @classmethod
    def sphere(cls, path: str, radius: float, color: Sequence[float] = (0.7, 0.7, 0.7, 1.0)) -> VisualShape:
        """A sphere of `radius` [m]."""
        return cls(path, ShapeKind.SPHERE, (radius,), tuple(color))

    @classmethod
    def capsule(
        cls,
        path: str,
        radius: float,
        length: float,
        color: Sequence[float] = (0.7, 0.7, 0.7, 1.0),
    ) -> VisualShape:
        """A capsule whose cylinder part of `length` [m] runs along local +Z, centred."""
        return cls(path, ShapeKind.CAPSULE, (radius, length), tuple(color))

    @classmethod
    def mesh(
        cls,
        path: str,
        vertices: ArrayLike,
        faces: ArrayLike,
        color: Sequence[float] = (0.7, 0.7, 0.7, 1.0),
        vertex_colors: ArrayLike | None = None,
    ) -> VisualShape:
        """A triangle mesh: `vertices` (n, 3) [m], `faces` (m, 3) indices."""
        return cls(
            path,
            ShapeKind.MESH,
            (),
            tuple(color),
            np.asarray(vertices),
            np.asarray(faces),
            None if vertex_colors is None else np.asarray(vertex_colors),
        )

    @classmethod
    def frame(cls, path: str, axis_length: float = 0.1) -> VisualShape:
        """An x/y/z axis triad (red/green/blue) with axes `axis_length` [m] long."""
        return cls(path, ShapeKind.FRAME, (axis_length,))

    @classmethod
    def line(
        cls,
        path: str,
        points: ArrayLike,
        color: Sequence[float] = (0.7, 0.7, 0.7, 1.0),
        point_colors: ArrayLike | None = None,
    ) -> VisualShape:
        """A polyline through `points` (k, 3) [m], optionally coloured per point (k, 3)."""
        return cls(
            path,
            ShapeKind.LINE,
            (),
            tuple(color),
            np.asarray(points),
            None,
            None if point_colors is None else np.asarray(point_colors),
        )


def _check_path(path: object) -> None:
    if not isinstance(path, str) or not path:
        raise AnimationError(f"shape path must be a non-empty string, got {path!r}")
    parts = path.split("/")
    if any(not p for p in parts):
        raise AnimationError(
            f"shape path {path!r} has an empty component (leading, trailing or doubled '/');"
            " write it like 'robots/tripod1/leg1'"
        )


def _check_rigid(T: NDArray[np.float64], what: str) -> None:
    """Raise unless every T[..., :, :] is a finite rigid transform (rotation + translation)."""
    if not np.all(np.isfinite(T)):
        bad = np.argwhere(~np.isfinite(T.reshape(-1, 16)).all(axis=1))[:, 0]
        raise AnimationError(f"{what}: pose(s) at index {bad[:5].tolist()} contain NaN or inf")
    bottom = np.abs(T[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0])).max(axis=-1)
    if np.any(bottom > _BOTTOM_ROW_TOL):
        i = int(np.argmax(bottom.reshape(-1)))
        raise AnimationError(
            f"{what}: pose at index {i} has last row {T.reshape(-1, 4, 4)[i, 3].tolist()}; expected [0, 0, 0, 1]"
        )
    R = T[..., :3, :3]
    ortho = np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max(axis=(-2, -1))
    det = np.linalg.det(R)
    bad = (ortho > _ROTATION_TOL) | (det <= 0)
    if np.any(bad):
        i = int(np.argmax(bad.reshape(-1)))
        raise AnimationError(
            f"{what}: pose at index {i} has a rotation block that is not a proper rotation"
            f" (|R^T R - I| = {ortho.reshape(-1)[i]:.2e}, det = {det.reshape(-1)[i]:.6f});"
            f" tolerance {_ROTATION_TOL:g}, det must be +1"
        )


def _quaternions_xyzw(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit quaternions (x, y, z, w) of rotations R (n, 3, 3) — three.js' and scipy's order.

    This is the one place a quaternion order is chosen; successive quaternions are made
    to lie in the same hemisphere so the recorded track has no sign jumps.
    """
    q = Rotation.from_matrix(R).as_quat()
    if len(q) > 1:
        same = np.where(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0.0, -1.0, 1.0)
        q[1:] *= np.cumprod(same)[:, None]
    return q


@dataclass(frozen=True, eq=False)
class Keyframes:
    """World-from-shape poses of some shapes at strictly increasing times.

    Between keyframes, translations are interpolated linearly and rotations by slerp
    (constant angular velocity along the shortest arc) — see `at`.
    """

    times: NDArray[np.float64]
    """(k,) strictly increasing times [s], k >= 2. The animation starts at ``times[0]``."""
    poses: Mapping[str, NDArray[np.float64]]
    """Shape path -> (k, 4, 4) transforms world-from-shape at `times`."""
    _slerps: Mapping[str, Slerp] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        """Check shapes and values; store read-only copies."""
        times = np.asarray(self.times, dtype=float)
        if times.ndim != 1 or len(times) < 2:
            raise AnimationError(f"keyframe times have shape {times.shape}; expected (k,) with k >= 2")
        if not np.all(np.isfinite(times)):
            raise AnimationError("keyframe times contain NaN or inf")
        steps = np.diff(times)
        if np.any(steps <= 0):
            i = int(np.argmax(steps <= 0))
            raise AnimationError(
                f"keyframe times must be strictly increasing; times[{i}] = {float(times[i])!r} is"
                f" followed by times[{i + 1}] = {float(times[i + 1])!r}"
            )
        if not isinstance(self.poses, Mapping) or not self.poses:
            raise AnimationError("keyframe poses must be a non-empty mapping shape path -> (k, 4, 4) array")
        k = len(times)
        poses: dict[str, NDArray[np.float64]] = {}
        slerps: dict[str, Slerp] = {}
        for path, value in self.poses.items():
            _check_path(path)
            T = np.asarray(value, dtype=float)
            if T.shape != (k, 4, 4):
                raise AnimationError(
                    f"keyframe poses of '{path}' have shape {T.shape}; expected ({k}, 4, 4) to match {k} keyframe times"
                )
            _check_rigid(T, f"keyframe poses of '{path}'")
            poses[path] = _readonly(T)
            slerps[path] = Slerp(times, Rotation.from_matrix(T[:, :3, :3]))
        object.__setattr__(self, "times", _readonly(times))
        object.__setattr__(self, "poses", MappingProxyType(poses))
        object.__setattr__(self, "_slerps", MappingProxyType(slerps))

    @property
    def duration(self) -> float:
        """``times[-1] - times[0]`` [s]."""
        return float(self.times[-1] - self.times[0])

    def at(self, times: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """Interpolated poses at `times` (n,) [s] within [times[0], times[-1]].

        Returns:
            Shape path -> (n, 4, 4) world-from-shape transforms: translation linear in
            time, rotation by slerp, within each keyframe interval.
        """
        t = np.atleast_1d(np.asarray(times, dtype=float))
        lo, hi = self.times[0], self.times[-1]
        if t.ndim != 1 or not np.all((t >= lo) & (t <= hi)):
            raise AnimationError(
                f"times to interpolate must be a 1-D array within [{lo}, {hi}] s; got"
                f" min {float(np.min(t))!r}, max {float(np.max(t))!r}"
            )
        i = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        u = (t - self.times[i]) / (self.times[i + 1] - self.times[i])
        out: dict[str, NDArray[np.float64]] = {}
        for path, T in self.poses.items():
            Ts = np.zeros((len(t), 4, 4))
            Ts[:, 3, 3] = 1.0
            Ts[:, :3, 3] = (1.0 - u)[:, None] * T[i, :3, 3] + u[:, None] * T[i + 1, :3, 3]
            Ts[:, :3, :3] = self._slerps[path](t).as_matrix()
            out[path] = Ts
        return out


def frame_times(duration: float, fps: float) -> NDArray[np.float64]:
    """Times [s] from 0 at which an animation of `duration` is sampled at `fps`.

    The grid is ``0, 1/fps, 2/fps, ...``; its last sample is exactly `duration` (appended
    when `duration` is not a whole number of frames, snapped when it is within 1 ns).
    """
    if not (0 <= duration < np.inf and 0 < fps < np.inf):
        raise AnimationError(
            f"frame_times needs a finite duration >= 0 and fps > 0; got duration {duration!r}, fps {fps!r}"
        )
    n = int(np.floor(duration * fps + _TIME_TOL * fps))
    grid = np.arange(n + 1, dtype=float) / fps
    if duration - grid[-1] > _TIME_TOL:
        grid = np.append(grid, duration)
    else:
        grid[-1] = duration
    return grid


class _PackedAnimation:
    """A meshcat animation lowered straight from arrays.

    Same wire format as `meshcat.animation.Animation` (three.js AnimationClip JSON, key
    times in frames, clip ``fps``) but each track carries whole ``times`` / ``values``
    arrays as Float64Array instead of one dict per key, and the clip states its exact
    ``duration`` [s], so recording costs a few array copies rather than Python work per
    frame and per shape.
    """

    def __init__(self, fps: float, duration: float) -> None:
        self.fps = fps
        self.duration = duration
        self.clips: list[dict[str, Any]] = []

    def add(
        self,
        path: str,
        frames: NDArray[np.float64],
        positions: NDArray[np.float64],
        quaternions_xyzw: NDArray[np.float64],
    ) -> None:
        times = _float64_ext(frames)
        self.clips.append(
            {
                "path": path,
                "clip": {
                    "fps": self.fps,
                    "name": "default",
                    "duration": self.duration,
                    "tracks": [
                        {
                            "name": ".position",
                            "type": "vector3",
                            "times": times,
                            "values": _float64_ext(positions),
                        },
                        {
                            "name": ".quaternion",
                            "type": "quaternion",
                            "times": times,
                            "values": _float64_ext(quaternions_xyzw),
                        },
                    ],
                },
            }
        )

    def lower(self) -> list[dict[str, Any]]:
        return self.clips


def _float64_ext(a: NDArray[np.float64]) -> umsgpack.Ext:
    return umsgpack.Ext(_EXT_FLOAT64, np.ascontiguousarray(a, dtype="<f8").tobytes())


@dataclass(frozen=True)
class _Scene:
    """Validated input, ready to be sent to a meshcat visualizer."""

    shapes: tuple[VisualShape, ...]
    initial_poses: Mapping[str, NDArray[np.float64]]
    animation: _PackedAnimation | None


def _prepare(
    shapes: Iterable[VisualShape],
    static_poses: Mapping[str, ArrayLike] | None,
    keyframes: Keyframes | None,
    fps: float,
) -> _Scene:
    shapes = tuple(shapes)
    for s in shapes:
        if not isinstance(s, VisualShape):
            raise AnimationError(f"shapes must be VisualShape instances, got {type(s).__name__}")
    paths = [s.path for s in shapes]
    seen: set[str] = set()
    for p in paths:
        if p in seen:
            raise AnimationError(f"shape path '{p}' is used by more than one shape")
        seen.add(p)
    for p in paths:
        parts = p.split("/")
        for j in range(1, len(parts)):
            ancestor = "/".join(parts[:j])
            if ancestor in seen:
                raise AnimationError(
                    f"shape path '{ancestor}' is an ancestor of shape path '{p}'; poses are"
                    " world-from-shape, so shapes must not be nested: rename one of them"
                )
    if isinstance(fps, bool) or not isinstance(fps, int | float) or not 0 < fps < np.inf:
        raise AnimationError(f"fps must be a positive finite number, got {fps!r}")
    fps = float(fps)

    static_poses = {} if static_poses is None else static_poses
    unknown = sorted(set(static_poses) - seen)
    if unknown:
        raise AnimationError(f"static_poses name unknown shape path(s) {unknown}; available: {sorted(seen)}")
    initial: dict[str, NDArray[np.float64]] = {}
    for p, value in static_poses.items():
        T = np.asarray(value, dtype=float)
        if T.shape != (4, 4):
            raise AnimationError(f"static pose of '{p}' has shape {T.shape}; expected (4, 4)")
        _check_rigid(T, f"static pose of '{p}'")
        initial[p] = T

    animation = None
    if keyframes is not None:
        if not isinstance(keyframes, Keyframes):
            raise AnimationError(f"keyframes must be a Keyframes instance, got {type(keyframes).__name__}")
        unknown = sorted(set(keyframes.poses) - seen)
        if unknown:
            raise AnimationError(f"keyframes name unknown shape path(s) {unknown}; available: {sorted(seen)}")
        both = sorted(set(keyframes.poses) & set(initial))
        if both:
            raise AnimationError(f"shape(s) {both} have both a static pose and keyframes; give one of the two")
        grid = frame_times(keyframes.duration, fps)
        # Key times are recorded in frames (time * fps) with the clip's fps, so three.js
        # reads them back in seconds; the clip's explicit duration is the exact
        # trajectory duration even where float32 key times would round it.
        frames = np.arange(len(grid), dtype=float)
        frames[-1] = grid[-1] * fps
        animation = _PackedAnimation(fps, keyframes.duration)
        sampled = keyframes.at(keyframes.times[0] + grid)
        for p in paths:
            if p not in sampled:
                continue
            Ts = sampled[p]
            Ts[0] = keyframes.poses[p][0]
            Ts[-1] = keyframes.poses[p][-1]
            initial[p] = Ts[0]
            animation.add(f"/meshcat/{p}", frames, Ts[:, :3, 3], _quaternions_xyzw(Ts[:, :3, :3]))
    return _Scene(shapes, MappingProxyType(initial), animation)


def _hex_color(rgba: tuple[float, ...]) -> int:
    r, g, b = (int(round(255 * c)) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _material(shape: VisualShape) -> mg.Material:
    alpha = shape.color[3]
    return mg.MeshLambertMaterial(color=_hex_color(shape.color), opacity=alpha, transparent=alpha < 1.0)


def _draw_shape(vis: meshcat.Visualizer, shape: VisualShape) -> None:
    """Send the geometry of one shape below its node (geometry only, no pose)."""
    node = vis[shape.path]
    kind = shape.kind
    if kind is ShapeKind.BOX:
        node[_GEOMETRY].set_object(mg.Box(list(shape.size)), _material(shape))
    elif kind is ShapeKind.SPHERE:
        node[_GEOMETRY].set_object(mg.Sphere(shape.size[0]), _material(shape))
    elif kind in (ShapeKind.CYLINDER, ShapeKind.CAPSULE):
        radius, length = shape.size
        node[_GEOMETRY].set_object(mg.Cylinder(length, radius), _material(shape))
        node[_GEOMETRY].set_transform(_T_Z_FROM_Y)
        if kind is ShapeKind.CAPSULE:
            for name, z in ((_CAP_PLUS_Z, 0.5 * length), (_CAP_MINUS_Z, -0.5 * length)):
                T = np.eye(4)
                T[2, 3] = z
                node[name].set_object(mg.Sphere(radius), _material(shape))
                node[name].set_transform(T)
    elif kind is ShapeKind.MESH:
        assert shape.vertices is not None and shape.faces is not None
        geometry = mg.TriangularMeshGeometry(shape.vertices, shape.faces, shape.vertex_colors)
        material = _material(shape)
        if shape.vertex_colors is not None:
            material.color = 0xFFFFFF
            material.vertexColors = True
        node[_GEOMETRY].set_object(geometry, material)
    elif kind is ShapeKind.FRAME:
        node[_GEOMETRY].set_object(mg.triad(shape.size[0]))
    elif kind is ShapeKind.LINE:
        assert shape.vertices is not None
        colors = None if shape.vertex_colors is None else shape.vertex_colors.T.astype("f4")
        alpha = shape.color[3]
        material = mg.LineBasicMaterial(
            color=0xFFFFFF if colors is not None else _hex_color(shape.color),
            vertexColors=colors is not None,
            opacity=alpha,
            transparent=alpha < 1.0,
        )
        geometry = mg.PointsGeometry(shape.vertices.T.astype("f4"), colors)
        node[_GEOMETRY].set_object(mg.Line(geometry, material))
    else:  # pragma: no cover - ShapeKind is exhaustive
        raise AssertionError(kind)


def _send(vis: meshcat.Visualizer, scene: _Scene, *, play: bool, loop: bool) -> None:
    for shape in scene.shapes:
        _draw_shape(vis, shape)
        vis[shape.path].set_transform(scene.initial_poses.get(shape.path, np.eye(4)))
    if scene.animation is not None:
        vis.set_animation(scene.animation, play=play, repetitions=float("inf") if loop else 1)


class _RecordingWindow:
    """Stands in for meshcat's server connection: keeps the lowered commands, sends nothing."""

    def __init__(self) -> None:
        self.commands: list[dict[str, Any]] = []

    def send(self, command: Any) -> None:
        self.commands.append(command.lower())


@functools.cache
def _viewer_js() -> str:
    js_path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return js_path.read_text(encoding="utf-8")


_HTML_HEAD = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
"""

# Commands are decoded and applied synchronously, in recording order (meshcat's own
# static page fetches data: URLs, whose completion order is not guaranteed).
_HTML_TAIL = """</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {
  var commands = [
COMMANDS
  ];
  for (var i = 0; i < commands.length; i++) {
    var s = atob(commands[i]);
    var bytes = new Uint8Array(s.length);
    for (var j = 0; j < s.length; j++) { bytes[j] = s.charCodeAt(j); }
    viewer.handle_command_bytearray(bytes);
  }
})();
</script>
</body>
</html>
"""


@dataclass(frozen=True, eq=False)
class Recording:
    """The meshcat commands that draw a scene and its animation, in sending order."""

    commands: tuple[dict[str, Any], ...]
    """Lowered meshcat commands (``set_object``, ``set_transform``, ``set_animation``) as
    the viewer receives them after msgpack decoding; numeric arrays are `umsgpack.Ext`."""

    def html(self, title: str = "parakin") -> str:
        """A self-contained HTML page (viewer JS inlined, no network) showing the scene."""
        blobs = ",\n".join('"' + base64.b64encode(umsgpack.packb(c)).decode("ascii") + '"' for c in self.commands)
        return (
            _HTML_HEAD.format(title=html_lib.escape(title))
            + _viewer_js()
            + "\n"
            + _HTML_TAIL.replace("COMMANDS", blobs)
        )


def record(
    shapes: Iterable[VisualShape],
    static_poses: Mapping[str, ArrayLike] | None = None,
    keyframes: Keyframes | None = None,
    fps: float = 30.0,
    *,
    loop: bool = True,
    play: bool = True,
) -> Recording:
    """Record the meshcat commands drawing `shapes` and animating them, without a server.

    Geometry is sent once; the animation carries only transforms. The keyframes are
    resampled onto the grid `frame_times(keyframes.duration, fps)` (translations
    linearly, rotations by slerp; the first and last samples are the given first and last
    poses), so the page holds ``ceil(duration * fps) + 1`` samples per animated shape
    whatever the number of keyframes. Keyframes lying on that grid are reproduced
    exactly; three.js interpolates the same way between samples. Animation time 0 is
    ``keyframes.times[0]`` and the viewer's animation duration is ``keyframes.duration``.

    Args:
        shapes: Shapes to draw; paths must be unique and not nested.
        static_poses: Shape path -> (4, 4) world-from-shape for shapes that do not move.
            Shapes neither here nor in `keyframes` sit at the identity.
        keyframes: Motion of the moving shapes, or None for a still scene.
        fps: Sampling rate of the recorded animation [1/s].
        loop: Repeat the animation forever (otherwise it plays once).
        play: Start playing when the page loads.

    Returns:
        The recording; `Recording.html()` gives the page.

    Raises:
        AnimationError: On any invalid shape, pose, path or rate.
    """
    scene = _prepare(shapes, static_poses, keyframes, fps)
    window = _RecordingWindow()
    _send(meshcat.Visualizer(window=window), scene, play=play, loop=loop)
    return Recording(tuple(window.commands))


def record_scene(
    shapes: Iterable[VisualShape],
    static_poses: Mapping[str, ArrayLike] | None = None,
    keyframes: Keyframes | None = None,
    fps: float = 30.0,
    *,
    loop: bool = True,
    play: bool = True,
    title: str = "parakin",
) -> str:
    """Self-contained HTML page of the scene and its animation; see `record`."""
    return record(shapes, static_poses, keyframes, fps, loop=loop, play=play).html(title)


def write_html(path: str | os.PathLike[str], html: str) -> Path:
    """Write `html` to `path` atomically: readers see the old file or the whole new one.

    The text goes to a temporary file in the same directory, is flushed to disk and then
    renamed over `path`; on any failure the temporary file is removed and `path` is left
    as it was.

    Returns:
        The path written.
    """
    target = Path(path)
    directory = target.parent
    if not directory.is_dir():
        raise FileNotFoundError(f"cannot write {target}: directory {directory} does not exist")
    mode = target.stat().st_mode & 0o777 if target.exists() else 0o644
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(html)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp_name, mode)
        os.replace(tmp_name, target)
    except BaseException:
        try:
            os.unlink(tmp_name)
        except FileNotFoundError:
            pass
        raise
    return target


# --- live viewer -----------------------------------------------------------------------

# Runs meshcat's server in a child process that exits as soon as its stdin reaches end of
# file, i.e. when the parent closes the pipe or dies in any way (even SIGKILL). meshcat's
# own launcher starts the server in a new session and leaks it when the parent is killed.
_SERVER_BOOTSTRAP = """
import os, sys, threading

def _exit_with_parent():
    try:
        while os.read(0, 4096):
            pass
    finally:
        os._exit(0)

threading.Thread(target=_exit_with_parent, daemon=True).start()
sys.argv = ["meshcat-server"]
from meshcat.servers.zmqserver import main
main()
"""

_registry_lock = threading.Lock()
_live_viewers: set[LiveViewer] = set()
_previous_sigterm: Any = None
_sigterm_installed = False


def _close_all_viewers() -> None:
    with _registry_lock:
        viewers = list(_live_viewers)
    for viewer in viewers:
        viewer.close()


atexit.register(_close_all_viewers)


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    """Stop every live server, then exit as SIGTERM asks (or defer to the prior handler)."""
    previous = _previous_sigterm
    _close_all_viewers()
    if callable(previous):
        previous(signum, frame)
        return
    raise SystemExit(128 + signum)


def _register(viewer: LiveViewer) -> None:
    global _previous_sigterm, _sigterm_installed
    with _registry_lock:
        _live_viewers.add(viewer)
        if _sigterm_installed or threading.current_thread() is not threading.main_thread():
            return  # off the main thread the stdin watchdog still ends the server
        current = signal.getsignal(signal.SIGTERM)
        if current is signal.SIG_IGN:
            return
        _previous_sigterm = current
        signal.signal(signal.SIGTERM, _on_sigterm)
        _sigterm_installed = True


def _unregister(viewer: LiveViewer) -> None:
    global _previous_sigterm, _sigterm_installed
    with _registry_lock:
        _live_viewers.discard(viewer)
        if _live_viewers or not _sigterm_installed:
            return
        if threading.current_thread() is not threading.main_thread():
            return
        if signal.getsignal(signal.SIGTERM) is _on_sigterm:
            previous = _previous_sigterm
            signal.signal(signal.SIGTERM, previous if previous is not None else signal.SIG_DFL)
        _previous_sigterm = None
        _sigterm_installed = False


class _ZmqWindow:
    """meshcat window talking to the server over zmq, never waiting longer than `timeout`."""

    def __init__(self, zmq_url: str, timeout: float, proc: subprocess.Popen[bytes]) -> None:
        self.zmq_url = zmq_url
        self.timeout = timeout
        self._proc = proc
        self._context = zmq.Context()
        self._socket: zmq.Socket[bytes] | None = None

    def _connect(self) -> zmq.Socket[bytes]:
        if self._socket is None:
            sock = self._context.socket(zmq.REQ)
            ms = max(1, int(self.timeout * 1000))
            sock.setsockopt(zmq.LINGER, 0)
            sock.setsockopt(zmq.RCVTIMEO, ms)
            sock.setsockopt(zmq.SNDTIMEO, ms)
            sock.connect(self.zmq_url)
            self._socket = sock
        return self._socket

    def _drop_socket(self) -> None:
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None

    def send(self, command: Any) -> None:
        data = command.lower()
        frames = [data["type"].encode(), data["path"].encode(), umsgpack.packb(data)]
        if self._proc.poll() is not None:
            raise ViewerError(f"the meshcat server exited with code {self._proc.returncode}; open a new LiveViewer")
        sock = self._connect()
        try:
            sock.send_multipart(frames)
            reply = sock.recv()
        except zmq.Again:
            # A REQ socket that missed its reply cannot send again: start afresh next time.
            self._drop_socket()
            state = "still running" if self._proc.poll() is None else f"exited with code {self._proc.returncode}"
            raise ViewerError(
                f"the meshcat server at {self.zmq_url} did not answer '{data['type']}' within"
                f" {self.timeout} s (server process {state}); raise LiveViewer(timeout=...)"
                " for very large scenes"
            ) from None
        if reply != b"ok":
            raise ViewerError(f"the meshcat server refused '{data['type']}': {reply!r}")

    def close(self) -> None:
        self._drop_socket()
        self._context.term()


class LiveViewer:
    """A meshcat server in a child process, with a browser URL, cleaned up reliably.

    Use it as a context manager::

        with LiveViewer() as viewer:
            print(viewer.url)
            viewer.show(shapes, static_poses, keyframes)

    The server stops on `close()`, on leaving the ``with`` block (normally, by an
    exception or Ctrl-C), at interpreter exit and on SIGTERM (a handler stops the servers,
    then exits with status 143 or calls the handler that was installed before). Should
    the parent die without running any of those (SIGKILL), the server notices its stdin
    closing and exits by itself. Every request to the server times out after `timeout`
    seconds with a `ViewerError` instead of blocking.
    """

    def __init__(self, *, timeout: float = 10.0, startup_timeout: float = 30.0) -> None:
        """Start the server and wait until it announces its URLs.

        Args:
            timeout: Longest wait for any one reply from the server [s].
            startup_timeout: Longest wait for the server to start [s].

        Raises:
            ViewerError: If the server does not start in time or exits early.
        """
        self._timeout = float(timeout)
        self._proc: subprocess.Popen[bytes] | None = None
        self._window: _ZmqWindow | None = None
        self._log_fd: int | None = None
        self.url = ""
        """Address of the viewer page for a browser, e.g. ``http://127.0.0.1:7000/static/``."""
        self.zmq_url = ""
        """Address of the server's command socket, e.g. ``tcp://127.0.0.1:6000``."""
        try:
            self._start(float(startup_timeout))
        except BaseException:
            self.close()
            raise

    def _start(self, startup_timeout: float) -> None:
        # The server's output goes to an already unlinked file: nothing to drain, nothing
        # left on disk, and the first lines can be read back with pread.
        fd, log_name = tempfile.mkstemp(prefix="parakin-meshcat-", suffix=".log")
        os.unlink(log_name)
        self._log_fd = fd
        self._proc = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVER_BOOTSTRAP],
            stdin=subprocess.PIPE,
            stdout=fd,
            stderr=fd,
            start_new_session=True,  # Ctrl-C in a terminal reaches us, not the server
            close_fds=True,
        )
        _register(self)
        deadline = time.monotonic() + startup_timeout
        while True:
            text = self._log_text()
            zmq_match = re.search(r"^zmq_url=(\S+)$", text, re.MULTILINE)
            web_match = re.search(r"^web_url=(\S+)$", text, re.MULTILINE)
            if zmq_match and web_match:
                break
            if self._proc.poll() is not None:
                raise ViewerError(
                    f"the meshcat server exited with code {self._proc.returncode} while"
                    f" starting; its output:\n{text[-2000:]}"
                )
            if time.monotonic() > deadline:
                raise ViewerError(
                    f"the meshcat server did not report its URLs within {startup_timeout} s;"
                    f" its output:\n{text[-2000:]}"
                )
            time.sleep(0.02)
        self.zmq_url = zmq_match.group(1)
        self.url = web_match.group(1)
        self._window = _ZmqWindow(self.zmq_url, self._timeout, self._proc)
        self._vis = meshcat.Visualizer(window=self._window)

    def _log_text(self) -> str:
        if self._log_fd is None:
            return ""
        return os.pread(self._log_fd, 1 << 16, 0).decode("utf-8", "replace")

    @property
    def pid(self) -> int | None:
        """Process id of the server, or None once closed."""
        return None if self._proc is None else self._proc.pid

    @property
    def running(self) -> bool:
        """Whether the server process is alive."""
        return self._proc is not None and self._proc.poll() is None

    def show(
        self,
        shapes: Iterable[VisualShape],
        static_poses: Mapping[str, ArrayLike] | None = None,
        keyframes: Keyframes | None = None,
        fps: float = 30.0,
        *,
        loop: bool = True,
        play: bool = True,
    ) -> None:
        """Replace what the viewer shows; arguments as for `record`.

        Raises:
            AnimationError: On invalid input (nothing is sent then).
            ViewerError: If the viewer is closed or the server does not answer.
        """
        scene = _prepare(shapes, static_poses, keyframes, fps)
        if self._window is None or not self.running:
            raise ViewerError("this LiveViewer is closed or its server has exited")
        self._vis.delete()
        _send(self._vis, scene, play=play, loop=loop)
        if scene.animation is None:
            # Drop an animation left by a previous show(); the server keeps it otherwise.
            self._vis.set_animation(_PackedAnimation(fps, 0.0), play=False)

    def close(self) -> None:
        """Stop the server and release its ports; safe to call more than once."""
        window, self._window = self._window, None
        if window is not None:
            window.close()
        proc, self._proc = self._proc, None
        if proc is not None:
            if proc.stdin is not None:
                try:
                    proc.stdin.close()  # the server's watchdog exits on end of file
                except OSError:
                    pass
            try:
                proc.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                proc.terminate()
                try:
                    proc.wait(timeout=3.0)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
        if self._log_fd is not None:
            os.close(self._log_fd)
            self._log_fd = None
        _unregister(self)

    def __enter__(self) -> LiveViewer:
        """Return the running viewer."""
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Stop the server, whatever ended the block."""
        self.close()

    def __del__(self) -> None:
        """Stop the server of a viewer dropped without `close()`."""
        if getattr(self, "_proc", None) is not None:
            self.close()

    def __repr__(self) -> str:
        """Show the URL while running."""
        state = f"url={self.url!r}" if self.running else "closed"
        return f"LiveViewer({state})"
