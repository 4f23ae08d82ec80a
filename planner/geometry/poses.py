"""Poses of collision shapes: segment frames for cylinders and capsules, and the one quaternion for FCL."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import CollisionGeometryError

__all__ = ["quaternion_wxyz", "segment_transform", "segment_transforms"]

_MIN_SEGMENT_LENGTH = 1e-12  # [m] shorter segments have no usable direction
_SMALL_BATCH = 16  # up to this many segments, plain Python beats numpy's per-call overhead
_ROTATION_TOLERANCE = 1e-5  # accepted | |q| - 1 | before normalising a pose's rotation block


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


def quaternion_wxyz(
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
