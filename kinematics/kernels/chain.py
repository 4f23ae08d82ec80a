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


@numba.njit
def _rot(axis, a, M):
    c, s = math.cos(a), math.sin(a)
    for i in range(3):
        for j in range(3):
            M[i, j] = 1.0 if i == j else 0.0
    if axis == 0:
        M[1, 1], M[1, 2], M[2, 1], M[2, 2] = c, -s, s, c
    elif axis == 1:
        M[0, 0], M[0, 2], M[2, 0], M[2, 2] = c, s, -s, c
    else:
        M[0, 0], M[0, 1], M[1, 0], M[1, 1] = c, -s, s, c


@numba.njit
def _turn(J, axis, angle, R, W):
    """J[:3, :3] <- J[:3, :3] @ R_axis(angle) (R and W are scratch)."""
    _rot(axis, angle, R)
    for a in range(3):
        for b in range(3):
            W[a, b] = J[a, 0] * R[0, b] + J[a, 1] * R[1, b] + J[a, 2] * R[2, b]
    for a in range(3):
        for b in range(3):
            J[a, b] = W[a, b]


@numba.njit
def _mul(A, B, C):
    """C = A @ B for 4x4 homogeneous matrices (last row 0 0 0 1)."""
    for i in range(3):
        for j in range(4):
            v = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
            if j == 3:
                v += A[i, 3]
            C[i, j] = v
    C[3, 0], C[3, 1], C[3, 2], C[3, 3] = 0.0, 0.0, 0.0, 1.0


@numba.njit(cache=True)
def link_poses(x, kind, father, placement, var, T):
    """Fill T (n_links, 4, 4) with every link's pose in the base frame at X = x.

    ``kind``/``father``/``var`` (n_links, 6) encode the mechanism, fathers first; ``var``
    holds the X indices of the joint's variables (or of rx, ry, rz, x, y, z for a
    mobile link), -1 where absent.
    """
    R = np.empty((3, 3))
    J = np.eye(4)
    W = np.empty((4, 4))
    for i in range(kind.shape[0]):
        k = kind[i]
        if k == _BASE:
            for a in range(4):
                for b in range(4):
                    T[i, a, b] = 1.0 if a == b else 0.0
            continue
        for a in range(4):
            for b in range(4):
                J[a, b] = 1.0 if a == b else 0.0
        if k == _MOBILE:
            for axis in range(3):
                if var[i, axis] >= 0:
                    _turn(J, axis, x[var[i, axis]], R, W)
            for a in range(3):
                if var[i, 3 + a] >= 0:
                    J[a, 3] = x[var[i, 3 + a]]
            for a in range(4):
                for b in range(4):
                    T[i, a, b] = J[a, b]
            continue
        if k == _P:
            J[2, 3] = x[var[i, 0]]
        else:
            # R: rz; U: rx then ry; S: rx, ry, rz (variables in this order in var)
            first = 2 if k == _R else 0
            count = 1 if k == _R else (2 if k == _U else 3)
            for n in range(count):
                _turn(J, first + n, x[var[i, n]], R, W)
        _mul(T[father[i]], placement[i], W)
        _mul(W, J, T[i])


@numba.njit(cache=True)
def attached_poses(T_links, T_world_base, scale, frame_link, T_link_frame, out):
    """World poses of frames attached to links: ``T_world_base @ S(scale) @ T_base_link @ T_link_frame``.

    ``S(scale)`` scales translations (robot length unit to world unit); out is (n_frames, 4, 4).
    """
    W = np.empty((4, 4))
    for f in range(frame_link.shape[0]):
        _mul(T_links[frame_link[f]], T_link_frame[f], W)
        for a in range(3):
            W[a, 3] *= scale
        _mul(T_world_base, W, out[f])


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
