"""Collision shapes and a collision world of moving robot groups among static obstacles (fcl)."""

from __future__ import annotations

import enum
import math
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any, NoReturn

import fcl
import numpy as np
import trimesh
from numpy.typing import ArrayLike

from .exceptions import CollisionGeometryError, CollisionWorldError

__all__ = [
    "MESH_EXTENSIONS",
    "Clearance",
    "CollisionShape",
    "CollisionWorld",
    "ShapeKind",
    "box",
    "capsule",
    "cylinder",
    "load_mesh",
    "mesh_shape",
    "segment_transform",
    "segment_transforms",
    "sphere",
]

MESH_EXTENSIONS: tuple[str, ...] = (".stl", ".obj", ".ply")
"""File extensions accepted by :func:`load_mesh` (case-insensitive)."""

_MIN_SEGMENT_LENGTH = 1e-12  # [m] shorter segments have no usable direction
_SMALL_BATCH = 16  # up to this many segments, plain Python beats numpy's per-call overhead
_ROTATION_TOLERANCE = 1e-5  # accepted | |q| - 1 | before normalising a pose's rotation block

_collide = fcl.collide
_distance = fcl.distance
_CollisionResult = fcl.CollisionResult
_DistanceResult = fcl.DistanceResult
_Sphere = fcl.Sphere

# One contact, no contact details: the cheapest yes/no narrow phase.
_FIRST_HIT = fcl.CollisionRequest(num_max_contacts=1, enable_contact=False)
# fcl computes separated primitive pairs in closed form only without signed distance;
# the signed request (GJK/EPA) is used for penetrating pairs only.
_UNSIGNED = fcl.DistanceRequest(enable_nearest_points=True, enable_signed_distance=False)
_SIGNED = fcl.DistanceRequest(enable_nearest_points=True, enable_signed_distance=True)
# The broad phase prunes box pairs whose distance is not below the bound returned by the
# callback; overlapping boxes are at distance 0, so once a penetration is found the bound
# is kept slightly positive to keep visiting overlapping pairs in search of a deeper one.
_PENETRATION_BOUND = 1e-12  # [m]


class ShapeKind(enum.Enum):
    """Kind of collision shape."""

    BOX = "box"
    CYLINDER = "cylinder"
    SPHERE = "sphere"
    CAPSULE = "capsule"
    MESH = "mesh"


_SIZE_LAYOUT: dict[ShapeKind, tuple[str, ...]] = {
    ShapeKind.BOX: ("x", "y", "z"),
    ShapeKind.CYLINDER: ("radius", "length"),
    ShapeKind.CAPSULE: ("radius", "length"),
    ShapeKind.SPHERE: ("radius",),
    ShapeKind.MESH: (),
}


@dataclass(frozen=True)
class CollisionShape:
    """One rigid collision shape, expressed in its own local frame.

    Construct with :func:`box`, :func:`cylinder`, :func:`capsule`, :func:`sphere` or
    :func:`mesh_shape`; direct construction validates the same way.
    """

    name: str
    """Unique name in a world, e.g. ``"tripod1/leg1_inner"``."""

    kind: ShapeKind
    """Primitive kind, or ``MESH``."""

    size: tuple[float, ...]
    """Dimensions [m]. BOX: full edge lengths ``(x, y, z)`` centred at the origin;
    CYLINDER and CAPSULE: ``(radius, length)`` along local +Z centred at the origin (a
    capsule's length excludes its hemispherical caps); SPHERE: ``(radius,)``; MESH: ``()``."""

    group: str
    """Owner: a robot name for moving shapes, e.g. ``"obstacles"`` for static ones."""

    mesh: trimesh.Trimesh | None = field(default=None, repr=False)
    """Closed triangle mesh in the local frame [m] (MESH only, else ``None``)."""

    def __post_init__(self) -> None:
        """Validate the fields and store ``size`` as a tuple of floats."""
        if not isinstance(self.name, str) or not self.name:
            raise CollisionGeometryError(f"shape name must be a non-empty string, got {self.name!r}")
        if not isinstance(self.kind, ShapeKind):
            accepted = ", ".join(k.name for k in ShapeKind)
            raise CollisionGeometryError(
                f"shape {self.name!r}: kind must be a ShapeKind ({accepted}), got {self.kind!r}"
            )
        if not isinstance(self.group, str) or not self.group:
            raise CollisionGeometryError(f"shape {self.name!r}: group must be a non-empty string, got {self.group!r}")
        layout = _SIZE_LAYOUT[self.kind]
        object.__setattr__(self, "size", _lengths(self.size, layout, self.kind, self.name))
        if self.kind is ShapeKind.MESH:
            _check_mesh(self.mesh, self.name)
        elif self.mesh is not None:
            raise CollisionGeometryError(
                f"{self.kind.value} {self.name!r}: mesh must be None for a primitive shape, "
                f"got a {type(self.mesh).__name__}; use mesh_shape() for meshes"
            )


def _lengths(values: Any, layout: tuple[str, ...], kind: ShapeKind, name: str) -> tuple[float, ...]:
    """Check ``values`` holds ``len(layout)`` positive finite lengths and return them."""
    try:
        array = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        array = None
    if layout:
        accepted = f"{len(layout)} positive finite lengths [m] ({', '.join(layout)})"
    else:
        accepted = "() (a mesh carries its own geometry)"
    if array is None or array.size != len(layout):
        raise CollisionGeometryError(f"{kind.value} {name!r}: size must be {accepted}, got {values!r}")
    bad = [
        f"{label}={value!r}"
        for label, value in zip(layout, array.tolist(), strict=True)
        if not (value > 0.0 and math.isfinite(value))
    ]
    if bad:
        raise CollisionGeometryError(f"{kind.value} {name!r}: size must be {accepted}, got {', '.join(bad)}")
    return tuple(array.tolist())


def _check_mesh(mesh: Any, name: str) -> None:
    """Raise unless ``mesh`` is a non-empty, finite, closed and consistently wound Trimesh."""
    if not isinstance(mesh, trimesh.Trimesh):
        raise CollisionGeometryError(f"mesh {name!r}: mesh must be a trimesh.Trimesh, got {type(mesh).__name__}")
    source = mesh.metadata.get("file_path") if isinstance(mesh.metadata, dict) else None
    where = f" (from {source})" if source else ""
    if len(mesh.faces) == 0 or len(mesh.vertices) == 0:
        raise CollisionGeometryError(f"mesh {name!r}{where} is empty: it has no triangles")
    if not np.isfinite(mesh.vertices).all():
        raise CollisionGeometryError(f"mesh {name!r}{where} has non-finite (NaN or inf) vertex coordinates")
    if not np.all(mesh.extents > 0.0):
        raise CollisionGeometryError(f"mesh {name!r}{where} is flat: extents {tuple(mesh.extents.tolist())} [m]")
    if not mesh.is_watertight:
        _, counts = np.unique(mesh.edges_sorted, axis=0, return_counts=True)
        raise CollisionGeometryError(
            f"mesh {name!r}{where} is not closed (mesh.is_watertight is False: "
            f"{int(np.sum(counts == 1))} boundary edges, {int(np.sum(counts > 2))} edges "
            "shared by more than two faces); collision needs a closed surface, e.g. "
            "trimesh.repair.fill_holes(mesh) or a convex hull"
        )
    if not mesh.is_winding_consistent:
        raise CollisionGeometryError(
            f"mesh {name!r}{where} has inconsistent face winding "
            "(mesh.is_winding_consistent is False); fix it with "
            "trimesh.repair.fix_winding(mesh)"
        )


def box(name: str, size: ArrayLike, group: str) -> CollisionShape:
    """Box centred at the origin of its frame.

    Args:
        name: Unique shape name.
        size: Full edge lengths ``(x, y, z)`` [m], shape (3,).
        group: Owning robot, or the obstacle group.

    Returns:
        The validated shape.

    Raises:
        CollisionGeometryError: If a size is not a positive finite number.
    """
    return CollisionShape(name, ShapeKind.BOX, size, group)  # type: ignore[arg-type]


def cylinder(name: str, radius: float, length: float, group: str) -> CollisionShape:
    """Cylinder along local +Z, centred at the origin (use :func:`segment_transform`).

    Args:
        name: Unique shape name.
        radius: Radius [m].
        length: Full length along +Z [m].
        group: Owning robot, or the obstacle group.

    Returns:
        The validated shape.

    Raises:
        CollisionGeometryError: If radius or length is not a positive finite number.
    """
    return CollisionShape(name, ShapeKind.CYLINDER, (radius, length), group)


def capsule(name: str, radius: float, length: float, group: str) -> CollisionShape:
    """Capsule along local +Z, centred at the origin: a cylinder with hemispherical caps.

    Args:
        name: Unique shape name.
        radius: Radius of the cylinder and of the caps [m].
        length: Distance between the two cap centres [m]; the capsule's total extent
            along +Z is ``length + 2 * radius``.
        group: Owning robot, or the obstacle group.

    Returns:
        The validated shape.

    Raises:
        CollisionGeometryError: If radius or length is not a positive finite number.
    """
    return CollisionShape(name, ShapeKind.CAPSULE, (radius, length), group)


def sphere(name: str, radius: float, group: str) -> CollisionShape:
    """Sphere centred at the origin.

    Args:
        name: Unique shape name.
        radius: Radius [m].
        group: Owning robot, or the obstacle group.

    Returns:
        The validated shape.

    Raises:
        CollisionGeometryError: If the radius is not a positive finite number.
    """
    return CollisionShape(name, ShapeKind.SPHERE, (radius,), group)


def mesh_shape(name: str, mesh: trimesh.Trimesh, group: str, scale: float = 1.0) -> CollisionShape:
    """Closed triangle mesh, in the mesh's own frame.

    The shape owns a copy of ``mesh`` (duplicate vertices merged, then scaled), so later
    edits of ``mesh`` do not change it.

    Args:
        name: Unique shape name.
        mesh: Closed, consistently wound triangle mesh [mesh units].
        group: Owning robot, or the obstacle group.
        scale: Factor from mesh units to metres, e.g. ``0.001`` for millimetres.

    Returns:
        The validated shape.

    Raises:
        CollisionGeometryError: If the mesh is empty, flat, has non-finite vertices, is
            not watertight or not consistently wound, or the scale is not positive.
    """
    factor = _scale(scale, f"mesh {name!r}")
    if not isinstance(mesh, trimesh.Trimesh):
        raise CollisionGeometryError(f"mesh {name!r}: mesh must be a trimesh.Trimesh, got {type(mesh).__name__}")
    owned = mesh.copy()
    if len(owned.vertices):
        owned.merge_vertices()
    if factor != 1.0:
        owned.apply_scale(factor)
    return CollisionShape(name, ShapeKind.MESH, (), group, mesh=owned)


def load_mesh(path: str | PathLike[str], scale: float = 1.0) -> trimesh.Trimesh:
    """Read a triangle mesh from an STL, OBJ or PLY file.

    Args:
        path: Mesh file; the extension selects the reader (see :data:`MESH_EXTENSIONS`).
        scale: Factor from file units to metres, e.g. ``0.001`` for millimetres.

    Returns:
        One mesh (several bodies in a file are concatenated), duplicate vertices merged,
        scaled; ``mesh.metadata["file_path"]`` holds ``path``. Closedness is checked by
        :func:`mesh_shape`, not here.

    Raises:
        CollisionGeometryError: Naming the file, if it does not exist, has an unknown
            extension, cannot be parsed or contains no triangles, or if scale is not
            positive.
    """
    file = str(path)
    factor = _scale(scale, f"mesh file {file!r}")
    p = Path(path)
    if not p.exists():
        raise CollisionGeometryError(f"mesh file not found (working directory: {Path.cwd()})", file=file)
    if not p.is_file():
        raise CollisionGeometryError("mesh path is not a regular file", file=file)
    if p.suffix.lower() not in MESH_EXTENSIONS:
        raise CollisionGeometryError(
            f"unknown mesh file extension {p.suffix!r}; accepted: {', '.join(MESH_EXTENSIONS)}",
            file=file,
        )
    try:
        mesh = trimesh.load_mesh(p, process=True)
    except Exception as e:  # trimesh raises many types for malformed files
        raise CollisionGeometryError(f"cannot read mesh ({type(e).__name__}: {e})", file=file) from e
    if not isinstance(mesh, trimesh.Trimesh):
        raise CollisionGeometryError(f"file holds a {type(mesh).__name__}, not a triangle mesh", file=file)
    if len(mesh.faces) == 0:
        raise CollisionGeometryError(
            f"mesh is empty: no triangles read (is it a valid {p.suffix.lower()[1:].upper()} file?)",
            file=file,
        )
    if factor != 1.0:
        mesh.apply_scale(factor)
    mesh.metadata["file_path"] = file
    return mesh


def _scale(scale: Any, what: str) -> float:
    """Return ``scale`` as a positive finite float or raise naming ``what``."""
    try:
        value = float(scale)
    except (TypeError, ValueError):
        value = math.nan
    if not (value > 0.0 and math.isfinite(value)):
        raise CollisionGeometryError(f"{what}: scale must be a positive finite number, got {scale!r}")
    return value


# --------------------------------------------------------------------------------------
# Segment poses
# --------------------------------------------------------------------------------------


def segment_transform(p0: ArrayLike, p1: ArrayLike) -> np.ndarray:
    """Pose of a cylinder or capsule whose local +Z axis runs from ``p0`` to ``p1``.

    The origin is the midpoint, so a cylinder of length ``|p1 - p0|`` spans exactly the
    segment and a capsule of that length has its cap centres at ``p0`` and ``p1``. The
    roll about the axis is arbitrary but deterministic (see :func:`segment_transforms`),
    which is all axisymmetric shapes need.

    Args:
        p0: Start point [m], shape (3,).
        p1: End point [m], shape (3,).

    Returns:
        Homogeneous transform ``T_world_shape``, shape (4, 4).

    Raises:
        CollisionGeometryError: If a point is not 3 finite numbers or the segment is
            shorter than 1e-12 m (it has no direction).
    """
    a = np.asarray(p0, dtype=float)
    b = np.asarray(p1, dtype=float)
    for label, point in (("p0", a), ("p1", b)):
        if point.shape != (3,) or not np.isfinite(point).all():
            raise CollisionGeometryError(
                f"segment end point {label} must be 3 finite numbers [m], got {point.tolist()}"
            )
    try:
        return _segment_frames_small(a[None], b[None])[0]
    except ValueError:
        raise CollisionGeometryError(
            f"segment from p0={a.tolist()} to p1={b.tolist()} has zero length (below "
            f"{_MIN_SEGMENT_LENGTH} m); a cylinder or capsule needs distinct end points"
        ) from None


def segment_transforms(p0s: ArrayLike, p1s: ArrayLike) -> np.ndarray:
    """Batched :func:`segment_transform`.

    The rotation is the minimal one taking +Z to the segment direction ``u`` when
    ``u_z >= 0``, and otherwise ``diag(1, -1, -1)`` times the minimal one taking +Z to
    ``diag(1, -1, -1) u``; both stay well conditioned for segments along +Z or -Z.

    Args:
        p0s: Start points [m], shape (n, 3).
        p1s: End points [m], shape (n, 3).

    Returns:
        Transforms ``Ts_world_shape``, shape (n, 4, 4).

    Raises:
        CollisionGeometryError: If the inputs are not finite (n, 3) arrays or a segment is
            shorter than 1e-12 m; the message lists the offending indices.
    """
    a = np.asarray(p0s, dtype=float)
    b = np.asarray(p1s, dtype=float)
    if a.ndim != 2 or a.shape[1:] != (3,) or a.shape != b.shape:
        raise CollisionGeometryError(
            f"segment end points must be two arrays of shape (n, 3), got {a.shape} and {b.shape}"
        )
    if len(a) <= _SMALL_BATCH:
        try:
            return _segment_frames_small(a, b)
        except ValueError:
            pass  # the checks below name the offending segments
    finite = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    if not finite.all():
        raise CollisionGeometryError(
            f"segment end points must be finite; segments {np.flatnonzero(~finite).tolist()} contain NaN or inf"
        )
    d = b - a
    squared = np.einsum("ij,ij->i", d, d)
    if not np.isfinite(squared).all():
        raise CollisionGeometryError(
            f"segments {np.flatnonzero(~np.isfinite(squared)).tolist()} are too long: their length overflows a float"
        )
    short = squared < _MIN_SEGMENT_LENGTH**2
    if short.any():
        idx = np.flatnonzero(short)
        raise CollisionGeometryError(
            f"segments {idx.tolist()} have zero length (segment {int(idx[0])}: "
            f"p0 = p1 = {a[idx[0]].tolist()}); a cylinder or capsule needs distinct end points"
        )
    return _segment_frames(a, b)


def _segment_frames_small(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`_segment_frames` in plain Python floats, faster for a few segments.

    Raises:
        ValueError: If a segment is shorter than the minimum length or not finite.
    """
    rows = []
    for (ax, ay, az), (bx, by, bz) in zip(a.tolist(), b.tolist(), strict=True):
        dx, dy, dz = bx - ax, by - ay, bz - az
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        if not _MIN_SEGMENT_LENGTH <= length < math.inf:  # also rejects NaN
            raise ValueError("degenerate or non-finite segment")
        f = -1.0 if dz < 0.0 else 1.0
        x, y, z = dx / length, f * dy / length, f * dz / length
        k = 1.0 / (1.0 + z)
        xy = -x * y * k
        rows.append(
            (
                (1.0 - x * x * k, xy, x, 0.5 * (ax + bx)),
                (f * xy, f * (1.0 - y * y * k), f * y, 0.5 * (ay + by)),
                (-f * x, -f * y, f * z, 0.5 * (az + bz)),
                (0.0, 0.0, 0.0, 1.0),
            )
        )
    return np.array(rows).reshape(len(rows), 4, 4)


def _segment_frames(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Segment poses for validated end points ``a``, ``b`` of shape (n, 3); (n, 4, 4)."""
    d = b - a
    u = d / np.sqrt(np.einsum("ij,ij->i", d, d))[:, None]
    # F = diag(1, -1, -1) is a rotation by pi about X; with w = F u for downward segments
    # (w_z > 0), R = F R_w, where R_w = I + [k]x + [k]x^2 / (1 + w_z) rotates +Z onto w.
    flip = np.where(u[:, 2] < 0.0, -1.0, 1.0)
    x, y, z = u[:, 0], u[:, 1] * flip, u[:, 2] * flip
    k = 1.0 / (1.0 + z)
    T = np.zeros((len(u), 4, 4))
    T[:, 0, 0] = 1.0 - x * x * k
    T[:, 0, 1] = -x * y * k
    T[:, 0, 2] = x
    T[:, 1, 0] = flip * T[:, 0, 1]
    T[:, 1, 1] = flip * (1.0 - y * y * k)
    T[:, 1, 2] = flip * y
    T[:, 2, 0] = -flip * x
    T[:, 2, 1] = -flip * y
    T[:, 2, 2] = flip * z
    T[:, :3, 3] = 0.5 * (a + b)
    T[:, 3, 3] = 1.0
    return T


def _quaternion_wxyz(
    r0: Sequence[float], r1: Sequence[float], r2: Sequence[float]
) -> tuple[float, float, float, float]:
    """Unit quaternion in fcl's order (w, x, y, z) of a rotation matrix given by its rows.

    The only place the project converts a rotation matrix for fcl (Shepperd's method,
    then normalised, so numerical drift of the matrix is absorbed).

    Raises:
        ValueError: If the rows are not finite or are far from a rotation (scaled,
            reflected), judged by the norm of the unnormalised quaternion.
    """
    r00, r01, r02 = r0[0], r0[1], r0[2]
    r10, r11, r12 = r1[0], r1[1], r1[2]
    r20, r21, r22 = r2[0], r2[1], r2[2]
    trace = r00 + r11 + r22
    try:
        if trace > 0.0:
            s = 2.0 * math.sqrt(trace + 1.0)
            w, x, y, z = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
        elif r00 > r11 and r00 > r22:
            s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
            w, x, y, z = (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
        elif r11 > r22:
            s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
            w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
        else:
            s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
            w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    except (ValueError, ZeroDivisionError):
        raise ValueError("the rotation block is not a rotation matrix") from None
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if not abs(norm - 1.0) <= _ROTATION_TOLERANCE:  # also rejects NaN
        raise ValueError("the rotation block is not a rotation matrix (or not finite)")
    return (w / norm, x / norm, y / norm, z / norm)


# --------------------------------------------------------------------------------------
# Collision world
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Clearance:
    """Smallest distance between checked shape pairs.

    Distances come from fcl. Separated pairs of primitives fcl solves in closed form
    (sphere, box, cylinder pairs, triangles of meshes) are exact to rounding; other
    separated pairs (e.g. cylinder or capsule against a box) come from GJK, whose error
    was seen up to about 1e-6 m for cylinders and up to a few 1e-4 m for capsule caps.
    Penetrating pairs get fcl's signed distance (EPA): minus the penetration depth for
    primitive pairs, to about 1e-6 m; for pairs involving a mesh the value is 0 or an
    unreliable negative number, as fcl treats meshes as surfaces. Penetrating sphere pairs
    are computed here in closed form, because fcl's signed query does not return for
    nearly concentric spheres.
    """

    distance: float
    """Minimum over the checked pairs [m]; 0 or negative if some pair touches or
    penetrates (then the most negative found); ``inf`` if no pair is checked."""

    pair: tuple[str, str] | None
    """Names of the two shapes attaining ``distance`` (world order); ``None`` if none."""

    points: tuple[tuple[float, float, float], tuple[float, float, float]] | None
    """World-frame witness points [m] on ``pair[0]`` and ``pair[1]``: nearest points when
    separated, fcl's penetration witnesses otherwise; ``None`` if no pair is checked."""


@dataclass
class _Group:
    """Mutable run-time state of one robot group."""

    names: tuple[str, ...]
    objects: list[Any]
    manager: Any
    self_pairs: list[tuple[Any, Any]]
    self_pair_names: list[tuple[str, str]]


@dataclass
class _Plan:
    """Which narrow-phase pairs and broad-phase manager pairs one query visits."""

    self_pairs: list[tuple[Any, Any]]
    self_pair_names: list[tuple[str, str]]
    manager_pairs: list[tuple[Any, Any]]


class _ContactState:
    """Accumulator for :meth:`CollisionWorld.contacts` callbacks."""

    __slots__ = ("found", "limit")

    def __init__(self, limit: int):
        self.found: list[tuple[Any, Any]] = []
        self.limit = limit


class _DistanceState:
    """Accumulator for :meth:`CollisionWorld.clearance` callbacks."""

    __slots__ = ("distance", "result")

    def __init__(self) -> None:
        self.distance = math.inf
        self.result: Any = None


def _first_hit(o1: Any, o2: Any, result: Any) -> bool:
    """Broad-phase callback: narrow phase into a shared result, stop at the first hit."""
    _collide(o1, o2, _FIRST_HIT, result)
    return result.is_collision


def _collect_hit(o1: Any, o2: Any, state: _ContactState) -> bool:
    """Broad-phase callback: record colliding geometry pairs until the limit is reached."""
    result = _CollisionResult()
    _collide(o1, o2, _FIRST_HIT, result)
    if result.is_collision:
        contact = result.contacts[0]
        state.found.append((contact.o1, contact.o2))
        return len(state.found) >= state.limit
    return False


def _pair_distance(o1: Any, o2: Any, state: _DistanceState) -> tuple[bool, float]:
    """Broad-phase callback: keep the smallest (signed when penetrating) pair distance."""
    result = _DistanceResult()  # a reused result would keep an older, smaller minimum
    _distance(o1, o2, _UNSIGNED, result)
    d = result.min_distance
    if d <= 0.0:  # fcl's unsigned query reports -1 for most intersecting pairs
        if type(result.o1) is _Sphere and type(result.o2) is _Sphere:
            # fcl's signed sphere-sphere query (libccd EPA) never returns for nearly
            # concentric spheres; the closed form is exact anyway.
            result = _sphere_penetration(o1, o2, result.o1, result.o2)
        else:
            result = _DistanceResult()
            _distance(o1, o2, _SIGNED, result)
        d = min(result.min_distance, 0.0)
    if d < state.distance:
        state.distance = d
        state.result = result
    best = state.distance
    return False, best if best > 0.0 else _PENETRATION_BOUND


class _Witness:
    """Distance result in the shape of ``fcl.DistanceResult``, for closed-form cases."""

    __slots__ = ("min_distance", "nearest_points", "o1", "o2")

    def __init__(self, min_distance: float, points: list[np.ndarray], g1: Any, g2: Any):
        self.min_distance = min_distance
        self.nearest_points = points
        self.o1 = g1
        self.o2 = g2


def _sphere_penetration(o1: Any, o2: Any, g1: Any, g2: Any) -> _Witness:
    """Signed distance |c2 - c1| - r1 - r2 of two spheres, with penetration witnesses."""
    c1 = o1.getTranslation()
    c2 = o2.getTranslation()
    gap = c2 - c1
    norm = float(np.linalg.norm(gap))
    n = gap / norm if norm > 0.0 else np.array([1.0, 0.0, 0.0])  # concentric: any direction
    return _Witness(norm - g1.radius - g2.radius, [c1 + g1.radius * n, c2 - g2.radius * n], g1, g2)


class CollisionWorld:
    """Moving robot groups among static obstacles, with named collision queries.

    Checked pairs: every pair of shapes of different groups, every robot shape against
    every obstacle, and every pair within one robot group except the ``allowed_pairs``
    (typically the links joined by a joint, which always touch). Pairs of obstacles are
    never checked.

    Cost model (the hot path of sampling-based planning): poses are written into
    prebuilt fcl objects and each group's broad-phase tree (a
    ``DynamicAABBTreeCollisionManager``) is refitted by :meth:`set_group_poses`; a query
    then runs one manager-against-manager broad phase per pair of groups and per group
    against the obstacles (Python is entered only for overlapping bounding boxes), and a
    direct narrow phase for each checked pair within a group (about 0.5 us each). Query
    plans are cached per ``groups`` argument.

    Meshes are surfaces for fcl: a shape entirely inside a mesh, touching no triangle, is
    neither in collision nor at negative distance. Use primitives (or convex pieces) for
    volumes that shapes could enter whole.

    Not thread-safe: one world per planning thread.

    Args:
        shapes: Moving shapes; grouped by ``shape.group``, groups ordered by first
            appearance, shapes within a group in the given order (the order of pose
            arrays in :meth:`set_group_poses`). Poses start at identity.
        obstacles: Static shapes with their world poses ``T_world_shape``, shape (4, 4).
            Their group names must differ from the robot groups.
        allowed_pairs: Pairs of shape names of one robot group that are never checked,
            e.g. ``frozenset({"tripod1/base", "tripod1/leg1_outer"})``.

    Raises:
        CollisionWorldError: For duplicate names, an obstacle group that is also a robot
            group, a malformed obstacle pose, or an allowed pair that is not two distinct
            shapes of one robot group.
    """

    def __init__(
        self,
        shapes: Iterable[CollisionShape],
        obstacles: Iterable[tuple[CollisionShape, ArrayLike]] = (),
        allowed_pairs: Iterable[Collection[str]] = (),
    ):
        self._shapes: dict[str, CollisionShape] = {}
        self._objects: dict[str, Any] = {}
        self._index: dict[str, int] = {}
        self._name_of_geometry: dict[int, str] = {}

        members: dict[str, list[str]] = {}
        for shape in shapes:
            self._add(shape, "shape")
            members.setdefault(shape.group, []).append(shape.name)

        obstacle_names: list[str] = []
        for item in obstacles:
            try:
                shape, pose = item
            except (TypeError, ValueError):
                raise CollisionWorldError(f"obstacles must be (CollisionShape, pose) pairs, got {item!r}") from None
            self._add(shape, "obstacle")
            if shape.group in members:
                raise CollisionWorldError(
                    f"obstacle {shape.name!r} is in group {shape.group!r}, which is also a "
                    "robot group; give obstacles their own group, e.g. 'obstacles'"
                )
            self._pose_object(shape.name, pose)
            obstacle_names.append(shape.name)
        self._obstacle_names = tuple(obstacle_names)
        self._obstacle_set = frozenset(obstacle_names)

        self._allowed = self._check_allowed(allowed_pairs)

        self._groups: dict[str, _Group] = {}
        for group, names in members.items():
            objects = [self._objects[n] for n in names]
            manager = fcl.DynamicAABBTreeCollisionManager()
            manager.registerObjects(objects)
            manager.setup()
            checked = [
                (a, b) for i, a in enumerate(names) for b in names[i + 1 :] if frozenset((a, b)) not in self._allowed
            ]
            self._groups[group] = _Group(
                names=tuple(names),
                objects=objects,
                manager=manager,
                self_pairs=[(self._objects[a], self._objects[b]) for a, b in checked],
                self_pair_names=checked,
            )
        self._obstacle_manager: Any = None
        if obstacle_names:
            self._obstacle_manager = fcl.DynamicAABBTreeCollisionManager()
            self._obstacle_manager.registerObjects([self._objects[n] for n in obstacle_names])
            self._obstacle_manager.setup()

        self._plans: dict[tuple[str, ...] | None, _Plan] = {}
        self._result = _CollisionResult()  # reused while no query has hit

    # ---- construction helpers ---------------------------------------------------------

    def _add(self, shape: Any, what: str) -> None:
        """Create the fcl object of one shape and index it by name and geometry."""
        if not isinstance(shape, CollisionShape):
            raise CollisionWorldError(f"each {what} must be a CollisionShape, got {type(shape).__name__}")
        if shape.name in self._shapes:
            raise CollisionWorldError(f"shape name {shape.name!r} is used twice; names must be unique in a world")
        geometry = _fcl_geometry(shape)
        self._shapes[shape.name] = shape
        self._index[shape.name] = len(self._index)
        self._objects[shape.name] = fcl.CollisionObject(geometry, fcl.Transform())
        # fcl hands back geometries in contacts and distance results; one geometry per
        # shape makes its identity a key to the name.
        self._name_of_geometry[id(geometry)] = shape.name

    def _check_allowed(self, allowed_pairs: Iterable[Collection[str]]) -> frozenset[frozenset[str]]:
        """Validate allowed pairs: two distinct known shapes of one robot group."""
        allowed: set[frozenset[str]] = set()
        obstacles = set(self._obstacle_names)
        for pair in allowed_pairs:
            if isinstance(pair, str):
                raise CollisionWorldError(f"an allowed pair must be a collection of two shape names, got {pair!r}")
            names = frozenset(pair)
            if len(names) != 2:
                raise CollisionWorldError(f"an allowed pair must name two distinct shapes, got {sorted(pair)!r}")
            for n in sorted(names):
                if n not in self._shapes:
                    raise CollisionWorldError(
                        f"allowed pair {sorted(names)!r}: shape {n!r} does not exist. "
                        f"Available: {_preview(self._shapes)}"
                    )
                if n in obstacles:
                    raise CollisionWorldError(
                        f"allowed pair {sorted(names)!r}: {n!r} is an obstacle; obstacles are always checked"
                    )
            a, b = sorted(names)
            if self._shapes[a].group != self._shapes[b].group:
                raise CollisionWorldError(
                    f"allowed pair {[a, b]!r} spans groups {self._shapes[a].group!r} and "
                    f"{self._shapes[b].group!r}; only pairs within one robot can be allowed"
                )
            allowed.add(names)
        return frozenset(allowed)

    def _pose_object(self, name: str, pose: ArrayLike) -> None:
        """Write one (4, 4) pose into the fcl object of ``name`` (validating it)."""
        T = np.asarray(pose, dtype=float)
        if T.shape != (4, 4):
            raise CollisionWorldError(f"pose of {name!r} must have shape (4, 4), got {T.shape}")
        r0, r1, r2, _ = T.tolist()
        obj = self._objects[name]
        try:
            obj.setQuatRotation(_quaternion_wxyz(r0, r1, r2))
        except ValueError as e:
            raise CollisionWorldError(f"pose of {name!r}: {e}, got\n{T[:3, :3]}") from None
        if not math.isfinite(r0[3] + r1[3] + r2[3]):
            raise CollisionWorldError(f"pose of {name!r}: translation must be finite, got {T[:3, 3].tolist()}")
        obj.setTranslation(T[:3, 3])

    def pairs_in_collision(self, pairs: Iterable[tuple[int, int]], names: Sequence[str], poses: np.ndarray) -> bool:
        """Narrow phase on chosen pairs only: True when any pair touches.

        For a broad phase run elsewhere (:mod:`planner.broadphase`): ``names[i]`` is a
        shape or obstacle, ``poses[i]`` its world pose (ignored for obstacles, which keep
        theirs); every shape named in ``pairs`` is moved to its pose first. The world's
        managers are not refitted: call :meth:`set_group_poses` before the next
        manager-based query.
        """
        moved: set[int] = set()
        obstacles = self._obstacle_set
        for i, j in pairs:
            for k in (i, j):
                if k not in moved and names[k] not in obstacles:
                    self._pose_object(names[k], poses[k])
                    moved.add(k)
            result = _CollisionResult()
            _collide(self._objects[names[i]], self._objects[names[j]], _FIRST_HIT, result)
            if result.is_collision:
                return True
        return False

    def pairs_min_distance(self, pairs: Iterable[tuple[int, int]], names: Sequence[str], poses: np.ndarray) -> float:
        """Smallest distance over chosen pairs (<= 0 when one touches), posed as in :meth:`pairs_in_collision`."""
        moved: set[int] = set()
        obstacles = self._obstacle_set
        best = math.inf
        for i, j in pairs:
            for k in (i, j):
                if k not in moved and names[k] not in obstacles:
                    self._pose_object(names[k], poses[k])
                    moved.add(k)
            result = _DistanceResult()
            _distance(self._objects[names[i]], self._objects[names[j]], _UNSIGNED, result)
            if result.min_distance <= 0.0:
                return 0.0
            best = min(best, result.min_distance)
        return best

    # ---- introspection ----------------------------------------------------------------

    @property
    def groups(self) -> tuple[str, ...]:
        """Robot group names, in world order."""
        return tuple(self._groups)

    @property
    def obstacle_names(self) -> tuple[str, ...]:
        """Static shape names, in the given order."""
        return self._obstacle_names

    @property
    def allowed_pairs(self) -> frozenset[frozenset[str]]:
        """Pairs of shape names that are never checked."""
        return self._allowed

    def shape(self, name: str) -> CollisionShape:
        """The shape called ``name``."""
        try:
            return self._shapes[name]
        except KeyError:
            raise CollisionWorldError(f"shape {name!r} does not exist. Available: {_preview(self._shapes)}") from None

    def shape_names(self, group: str) -> tuple[str, ...]:
        """Shape names of a robot group, in pose-array order."""
        return self._group(group).names

    def checked_self_pairs(self, group: str) -> tuple[tuple[str, str], ...]:
        """Pairs within a robot group that are checked (all pairs minus allowed ones)."""
        return tuple(self._group(group).self_pair_names)

    def shape_pose(self, name: str) -> np.ndarray:
        """Current pose ``T_world_shape`` of a shape as fcl holds it, shape (4, 4)."""
        self.shape(name)
        obj = self._objects[name]
        T = np.eye(4)
        T[:3, :3] = obj.getRotation()
        T[:3, 3] = obj.getTranslation()
        return T

    def _group(self, group: str) -> _Group:
        """The run-time state of ``group`` or an error listing the groups."""
        try:
            return self._groups[group]
        except KeyError:
            raise CollisionWorldError(
                f"robot group {group!r} does not exist. Available: {list(self._groups)}"
            ) from None

    # ---- posing -----------------------------------------------------------------------

    def set_group_poses(self, group: str, poses: ArrayLike | Mapping[str, ArrayLike]) -> None:
        """Move the shapes of one robot group.

        Only the rotation block and translation of each transform are read (the bottom
        row is ignored); the rotation is normalised, so numerical drift is harmless.

        Args:
            group: Robot group name.
            poses: Either ``Ts_world_shape`` of shape (n_shapes, 4, 4) in
                :meth:`shape_names` order (the fast path), or a mapping from some of the
                group's shape names to (4, 4) poses (the others stay where they are).

        Raises:
            CollisionWorldError: For an unknown group or shape, a wrong array shape, a
                non-finite pose or a rotation block that is not a rotation. Shapes before
                the offending one have then been moved already.
        """
        g = self._group(group)
        if isinstance(poses, Mapping):
            try:
                for name, pose in poses.items():
                    if name not in g.names:
                        raise CollisionWorldError(
                            f"shape {name!r} is not in robot group {group!r}. Available: {list(g.names)}"
                        )
                    self._pose_object(name, pose)
            finally:  # keep the broad phase consistent with whatever was moved
                g.manager.update()
            return
        Ts = np.asarray(poses, dtype=float)
        if Ts.shape != (len(g.objects), 4, 4):
            raise CollisionWorldError(
                f"poses of group {group!r} must have shape ({len(g.objects)}, 4, 4) (one per "
                f"shape, in shape_names() order), got {Ts.shape}"
            )
        try:
            for obj, translation, (r0, r1, r2, _) in zip(g.objects, Ts[:, :3, 3], Ts.tolist(), strict=True):
                try:
                    obj.setQuatRotation(_quaternion_wxyz(r0, r1, r2))
                except ValueError as e:
                    self._raise_bad_pose(g, Ts, e)
                if not math.isfinite(r0[3] + r1[3] + r2[3]):
                    self._raise_bad_pose(g, Ts, None)
                obj.setTranslation(translation)
        finally:  # keep the broad phase consistent with whatever was moved
            g.manager.update()

    def _raise_bad_pose(self, g: _Group, Ts: np.ndarray, error: ValueError | None) -> NoReturn:
        """Raise for the first invalid pose of ``Ts`` (off the hot path)."""
        for name, T in zip(g.names, Ts, strict=True):
            try:
                _quaternion_wxyz(*T[:3].tolist())
            except ValueError as e:
                raise CollisionWorldError(f"pose of {name!r}: {e}, got\n{T[:3, :3]}") from None
            if not np.isfinite(T[:3, 3]).all():
                raise CollisionWorldError(f"pose of {name!r}: translation must be finite, got {T[:3, 3].tolist()}")
        raise CollisionWorldError(f"invalid pose: {error}")  # unreachable in practice

    # ---- queries ----------------------------------------------------------------------

    def _plan(self, groups: Collection[str] | None) -> _Plan:
        """The cached query plan for pairs involving ``groups`` (all groups if ``None``)."""
        if isinstance(groups, str):
            raise CollisionWorldError(
                f"groups must be a collection of group names, got the string {groups!r}; write groups=[{groups!r}]"
            )
        key = None if groups is None else tuple(groups)
        plan = self._plans.get(key)
        if plan is not None:
            return plan
        if key is None:
            selected = list(self._groups)
        else:
            if not key:
                raise CollisionWorldError("groups is empty; pass None to check every group")
            for g in key:
                self._group(g)
            selected = [g for g in self._groups if g in key]
        self_pairs: list[tuple[Any, Any]] = []
        self_names: list[tuple[str, str]] = []
        manager_pairs: list[tuple[Any, Any]] = []
        order = list(self._groups)
        for g in selected:
            state = self._groups[g]
            self_pairs += state.self_pairs
            self_names += state.self_pair_names
            if self._obstacle_manager is not None:
                manager_pairs.append((state.manager, self._obstacle_manager))
            for h in order:
                if h == g or (h in selected and order.index(h) < order.index(g)):
                    continue
                manager_pairs.append((state.manager, self._groups[h].manager))
        plan = _Plan(self_pairs, self_names, manager_pairs)
        self._plans[key] = plan
        return plan

    def in_collision(self, groups: Collection[str] | None = None) -> bool:
        """Whether any checked pair collides (stops at the first hit).

        Touching counts as colliding.

        Args:
            groups: Robot groups whose pairs are checked: their internal pairs and their
                pairs with every other group and with the obstacles. ``None``: all.

        Returns:
            A plain ``bool`` (safe to return from OMPL validity checkers).

        Raises:
            CollisionWorldError: For an unknown or empty ``groups``.
        """
        plan = self._plan(groups)
        result = self._result
        for m1, m2 in plan.manager_pairs:
            m1.collide(m2, result, _first_hit)
            if result.is_collision:
                self._result = _CollisionResult()
                return True
        for o1, o2 in plan.self_pairs:
            _collide(o1, o2, _FIRST_HIT, result)
            if result.is_collision:
                self._result = _CollisionResult()
                return True
        return False

    def contacts(self, groups: Collection[str] | None = None, max_pairs: int = 1000) -> list[tuple[str, str]]:
        """Colliding pairs by name (allowed pairs excluded), each pair in world order.

        Args:
            groups: As in :meth:`in_collision`.
            max_pairs: Stop after this many pairs (which ones are found first depends on
                the broad-phase traversal).

        Returns:
            Sorted list of ``(name_a, name_b)``; empty if nothing collides.

        Raises:
            CollisionWorldError: For an unknown or empty ``groups`` or ``max_pairs < 1``.
        """
        if not (isinstance(max_pairs, int) and max_pairs >= 1):
            raise CollisionWorldError(f"max_pairs must be an integer >= 1, got {max_pairs!r}")
        plan = self._plan(groups)
        state = _ContactState(max_pairs)
        for m1, m2 in plan.manager_pairs:
            if len(state.found) >= max_pairs:
                break
            m1.collide(m2, state, _collect_hit)
        names = [self._ordered(self._name_of_geometry[id(a)], self._name_of_geometry[id(b)]) for a, b in state.found]
        for (o1, o2), pair in zip(plan.self_pairs, plan.self_pair_names, strict=True):
            if len(names) >= max_pairs:
                break
            result = _CollisionResult()
            _collide(o1, o2, _FIRST_HIT, result)
            if result.is_collision:
                names.append(pair)
        return sorted(names, key=lambda p: (self._index[p[0]], self._index[p[1]]))

    def clearance(self, groups: Collection[str] | None = None) -> Clearance:
        """Smallest distance over the checked pairs, with the pair and witness points.

        See :class:`Clearance` for what fcl returns for touching and penetrating pairs
        and how exact the distances are.

        Args:
            groups: As in :meth:`in_collision`.

        Returns:
            The minimum; ``Clearance(inf, None, None)`` if no pair is checked.

        Raises:
            CollisionWorldError: For an unknown or empty ``groups``.
        """
        plan = self._plan(groups)
        state = _DistanceState()
        for m1, m2 in plan.manager_pairs:
            m1.distance(m2, state, _pair_distance)
        for o1, o2 in plan.self_pairs:
            _pair_distance(o1, o2, state)
        result = state.result
        if result is None:
            return Clearance(math.inf, None, None)
        a = self._name_of_geometry[id(result.o1)]
        b = self._name_of_geometry[id(result.o2)]
        pa, pb = (tuple(float(v) for v in p) for p in result.nearest_points)
        if self._index[a] > self._index[b]:
            a, b, pa, pb = b, a, pb, pa
        return Clearance(float(state.distance), (a, b), (pa, pb))

    def _ordered(self, a: str, b: str) -> tuple[str, str]:
        """``(a, b)`` in world order."""
        return (a, b) if self._index[a] < self._index[b] else (b, a)


def _fcl_geometry(shape: CollisionShape) -> Any:
    """A fresh fcl geometry for ``shape`` (never shared: its identity names the shape)."""
    s = shape.size
    if shape.kind is ShapeKind.BOX:
        return fcl.Box(s[0], s[1], s[2])
    if shape.kind is ShapeKind.CYLINDER:
        return fcl.Cylinder(s[0], s[1])
    if shape.kind is ShapeKind.CAPSULE:
        return fcl.Capsule(s[0], s[1])
    if shape.kind is ShapeKind.SPHERE:
        return fcl.Sphere(s[0])
    mesh = shape.mesh
    assert mesh is not None  # guaranteed by CollisionShape validation
    model = fcl.BVHModel()
    model.beginModel(len(mesh.vertices), len(mesh.faces))
    model.addSubModel(
        np.ascontiguousarray(mesh.vertices, dtype=np.float64),
        np.ascontiguousarray(mesh.faces, dtype=np.int32),
    )
    model.endModel()
    return model


def _preview(names: Iterable[str], limit: int = 12) -> str:
    """Up to ``limit`` names for an error message."""
    listed = list(names)
    shown = ", ".join(repr(n) for n in listed[:limit])
    more = f", ... ({len(listed) - limit} more)" if len(listed) > limit else ""
    return f"[{shown}{more}]"
