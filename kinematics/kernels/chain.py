"""Every link's pose from X by one compiled routine shared by all mechanisms.

The symbolic model builds ``T_base_link`` as sympy matrices; evaluating them through
lambdify costs ~30 us per state for a 3-SPS. Here the chain is walked numerically
instead: ``T_link = T_father @ placement @ joint_motion(q)`` (a mobile link:
``Trans(x, y, z) Rx Ry Rz``) with the mechanism encoded in small arrays, so a single
numba function (compiled once, cached on disk) serves every robot, and frames attached
to links (collision shapes, tools) are posed in the same call.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..description.topology import JointKind, MobileLink, SerialLink
from .cache import compiled_entry

_BASE, _R, _P, _U, _S, _MOBILE = 0, 1, 2, 3, 4, 5
_KIND = {JointKind.R: _R, JointKind.P: _P, JointKind.U: _U, JointKind.S: _S}


@numba.njit(inline="always")
def _turn(T, i, axis, angle):
    """T[i, :3, :3] <- T[i, :3, :3] @ R_axis(angle), in place; nothing at angle 0 (idle angles, unused axes).

    Arrays are indexed in full (``T[i, a, b]``, never ``T[i]``): a view costs two atomic
    reference-count updates, more than the arithmetic of a turn.
    """
    if angle == 0.0:
        return
    c, s = math.cos(angle), math.sin(angle)
    p, q = (1, 2) if axis == 0 else ((2, 0) if axis == 1 else (0, 1))
    for a in range(3):
        u, v = T[i, a, p], T[i, a, q]
        T[i, a, p], T[i, a, q] = c * u + s * v, c * v - s * u


@numba.njit(inline="always")
def _mul_into(A, a, B, b, C, c):
    """C[c, :3] = (A[a] @ B[b])[:3] for homogeneous 4x4 matrices (last rows 0 0 0 1); C[c] is neither."""
    for i in range(3):
        a0, a1, a2 = A[a, i, 0], A[a, i, 1], A[a, i, 2]
        for j in range(4):
            C[c, i, j] = a0 * B[b, 0, j] + a1 * B[b, 1, j] + a2 * B[b, 2, j]
        C[c, i, 3] += A[a, i, 3]


@numba.njit(inline="always")
def _bottom(T, i):
    T[i, 3, 0], T[i, 3, 1], T[i, 3, 2], T[i, 3, 3] = 0.0, 0.0, 0.0, 1.0


@numba.njit(cache=True)
def link_poses(x, kind, father, placement, var, T):
    """Fill T (n_links, 4, 4) with every link's pose in the base frame at X = x.

    ``kind``/``father``/``var`` (n_links, 6) encode the mechanism, fathers first; ``var``
    holds the X indices of the joint's variables (or of rx, ry, rz, x, y, z for a
    mobile link), -1 where absent. No allocation and no view: this runs once per checked state.
    """
    for i in range(kind.shape[0]):
        k = kind[i]
        if k == _BASE or k == _MOBILE:  # a mobile link: Trans(x, y, z) Rx Ry Rz from the base
            for a in range(4):
                for b in range(4):
                    T[i, a, b] = 1.0 if a == b else 0.0
            if k == _MOBILE:
                for a in range(3):
                    if var[i, 3 + a] >= 0:
                        T[i, a, 3] = x[var[i, 3 + a]]
                for axis in range(3):
                    if var[i, axis] >= 0:
                        _turn(T, i, axis, x[var[i, axis]])
            continue
        _mul_into(T, father[i], placement, i, T, i)
        _bottom(T, i)
        if k == _P:
            d = x[var[i, 0]]
            for a in range(3):
                T[i, a, 3] += T[i, a, 2] * d
        elif k == _R:
            _turn(T, i, 2, x[var[i, 0]])
        else:  # U: rx then ry; S: rx, ry, rz (variables in this order in var)
            for n in range(2 if k == _U else 3):
                _turn(T, i, n, x[var[i, n]])


@numba.njit(cache=True)
def attached_poses(T_links, T_world_base, scale, frame_link, T_link_frame, out):
    """World poses of frames attached to links: ``T_world_base @ S(scale) @ T_base_link @ T_link_frame``.

    ``S(scale)`` scales translations (robot length unit to world unit); out is (n_frames, 4, 4).
    """
    W = T_world_base
    for f in range(frame_link.shape[0]):
        _mul_into(T_links, frame_link[f], T_link_frame, f, out, f)
        for j in range(3):  # out[f] <- W @ S(scale) @ out[f], column by column in place
            c0, c1, c2 = out[f, 0, j], out[f, 1, j], out[f, 2, j]
            for i in range(3):
                out[f, i, j] = W[i, 0] * c0 + W[i, 1] * c1 + W[i, 2] * c2
        c0, c1, c2 = out[f, 0, 3] * scale, out[f, 1, 3] * scale, out[f, 2, 3] * scale
        for i in range(3):
            out[f, i, 3] = W[i, 0] * c0 + W[i, 1] * c1 + W[i, 2] * c2 + W[i, 3]
        _bottom(out, f)


_F1, _F2, _F3 = numba.float64[::1], numba.float64[:, ::1], numba.float64[:, :, ::1]
_I1, _I2 = numba.int64[::1], numba.int64[:, ::1]
LINK_POSES_SIGNATURE = (_F1, _I1, _I1, _F3, _I2, _F3)
ATTACHED_POSES_SIGNATURE = (_F3, _F2, numba.float64, _I1, _F3, _F3)


class Chain:
    """The arrays that encode a mechanism for :func:`link_poses`, and convenient calls."""

    def __init__(self, model) -> None:
        from .runtime import prefetch_steps  # a chain walk means compiled kinematics: start them early

        prefetch_steps()
        compiled_entry(link_poses, LINK_POSES_SIGNATURE)
        compiled_entry(attached_poses, ATTACHED_POSES_SIGNATURE)
        mech = model.mechanism
        order: list[str] = [mech.base]
        pending = list(mech.links)
        while pending:  # fathers before children (robot files may declare them in any order)
            for link in pending:
                if isinstance(link, MobileLink) or link.father in order:
                    order.append(link.name)
                    pending.remove(link)
                    break
        self.names = tuple(order)
        self.index = {n: i for i, n in enumerate(order)}
        n = len(order)
        self.kind = np.zeros(n, dtype=np.int64)
        self.father = np.full(n, -1, dtype=np.int64)
        self.placement = np.tile(np.eye(4), (n, 1, 1))
        self.var = np.full((n, 6), -1, dtype=np.int64)
        for i, name in enumerate(order[1:], start=1):
            link = mech.link(name)
            if isinstance(link, SerialLink):
                self.kind[i] = _KIND[link.joint.kind]
                self.father[i] = self.index[link.father]
                self.placement[i] = link.placement.matrix()
                for k, comp in enumerate(link.joint.kind.components):
                    self.var[i, k] = model.variable(f"{name}.{comp}").index
            else:
                self.kind[i] = _MOBILE
                for k, comp in enumerate(("rx", "ry", "rz", "x", "y", "z")):
                    if comp in link.variables:
                        self.var[i, k] = model.variable(f"{name}.{comp}").index
        self._T = np.empty((n, 4, 4))

    def poses(self, x: np.ndarray) -> np.ndarray:
        """Every link's ``T_base_link`` at x, (n_links, 4, 4), in :attr:`names` order (a fresh array)."""
        T = np.empty((len(self.names), 4, 4))
        link_poses(np.ascontiguousarray(x, dtype=float), self.kind, self.father, self.placement, self.var, T)
        return T

    def poses_into(self, x: np.ndarray) -> np.ndarray:
        """Like :meth:`poses` into an internal buffer (overwritten by the next call): the hot path."""
        link_poses(x, self.kind, self.father, self.placement, self.var, self._T)
        return self._T
