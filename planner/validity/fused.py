"""One compiled call per state: every moving robot's inverse kinematics, limits, link and shape poses, then collisions.

:func:`scene_state` does, for each moving robot in turn, what the Python hot path did in
four compiled calls and the glue between them: the shared solve kernel
(:data:`kinematics.solve_within_kernel`: Newton on the closure, then the scene's joint
limits and cones, then only for a state within them the working mode and the three
singularity measures) bound to the robot's geometry arrays, the chain walk
(:func:`kinematics.link_poses`) and the shape poses (:func:`kinematics.attached_poses`)
written into the compiled collision world's pose rows; then one query of that world
(:func:`planner.geometry.broadphase.world_touch`). It stops at the first robot that fails.

Every array a robot needs is held by Python (its :class:`~planner.validity.RobotChecker`,
its ``Kernels``, its ``Chain``) and reached from one row of an int table of addresses and
sizes (:class:`FusedStates`), so the call takes five arguments whatever the number of
robots and reads views that carry no reference count. The outputs land where the separate
calls put them (the robot checker's joint vector and info, the chain's link poses, the
world's pose rows), so the rejection counters and the reports read them as before.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from kinematics import attached_poses, link_poses, solve_within_kernel
from kinematics import kernels as kn

from ..geometry.broadphase import world_hit, world_poses, world_touch

COLUMNS = ("gf", "n_gf", "gi", "n_gi", "params", "guess", "x", "n_x", "info", "n_info", "lower", "upper",
           "cone_rx", "cone_ry", "cone_cos", "n_cones", "kind", "father", "placement", "var", "links", "n_links",
           "T_world_base", "scale", "shape_link", "T_link_shape", "n_shapes", "first_row", "first_op", "n_op",
           "target")
"""Columns of the robot table: the address (or size) of each array a robot's part of the state check reads."""
_C = {name: k for k, name in enumerate(COLUMNS)}
_IK = kn.IK
_N_PARAMS = kn.N_PARAMS


@intrinsic
def _pointer(typingctx, address):
    """The integer ``address`` as a void pointer."""
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)
    return types.voidptr(address), codegen


@numba.njit(cache=True, inline="always")
def _floats(address, shape):
    return numba.carray(_pointer(address), shape, np.float64)


@numba.njit(cache=True, inline="always")
def _ints(address, shape):
    return numba.carray(_pointer(address), shape, np.int64)


@numba.njit(cache=True)
def _robot_part(x, r, P):
    """One robot (its table row ``r``): solve (limits before measures), poses into P's rows. Returns 0 or the
    kernel status (S_LIMITS alone: solved but out of a limit)."""
    n_x, n_links, n_shapes, n_cones, n_op = r[7], r[21], r[26], r[15], r[29]
    target = _floats(r[30], (n_op,))
    for a in range(n_op):
        target[a] = x[r[28] + a]
    q = _floats(r[6], (n_x,))
    status = solve_within_kernel(target, _floats(r[5], (n_x,)), _floats(r[4], (_N_PARAMS,)), q,
                                 _floats(r[8], (r[9],)), _IK, _floats(r[0], (r[1],)), _ints(r[2], (r[3],)),
                                 _floats(r[10], (n_x,)), _floats(r[11], (n_x,)), _ints(r[12], (n_cones,)),
                                 _ints(r[13], (n_cones,)), _floats(r[14], (n_cones,)))
    if status != 0:
        return status
    T = _floats(r[20], (n_links, 4, 4))
    link_poses(q, _ints(r[16], (n_links,)), _ints(r[17], (n_links,)), _floats(r[18], (n_links, 4, 4)),
               _ints(r[19], (n_links, 6)), T)
    first = r[27]
    attached_poses(T, _floats(r[22], (4, 4)), _floats(r[23], (1,))[0], _ints(r[24], (n_shapes,)),
                   _floats(r[25], (n_shapes, 4, 4)), P[first:first + n_shapes])
    return 0


@numba.njit(cache=True)
def scene_state(x, table, F, I, out):
    """The state check of the flat state ``x`` in one call; True when valid.

    Args:
        x: The moving robots' operational coordinates, (n_op_total,).
        table: One row per moving robot (:data:`COLUMNS`), (n_robots, len(COLUMNS)).
        F, I: The compiled collision world (:class:`planner.geometry.broadphase.CompiledWorld`).
        out: (2,) int: (robot index, its status) when a robot fails; (-1, the world's verdict)
            otherwise (1: a primitive pair touches; -k: k mesh pairs are left for fcl).

    Returns:
        Whether every robot is valid and the world's verdict is 0.
    """
    P = world_poses(F, I)
    for k in range(table.shape[0]):
        status = _robot_part(x, table[k], P)
        if status != 0:
            out[0], out[1] = k, status
            return False
    verdict = world_touch(F, I, 0.0)
    out[0], out[1] = -1, verdict
    return verdict == 0


_SIGMAS = (kn.I_SIGMA_N, kn.I_SIGMA_A, kn.I_SIGMA_B)


@numba.njit(cache=True)
def scene_states(X, table, F, I, verdicts, outs, sigmas, hits):
    """:func:`scene_state` over the rows of X (n, n_op_total) in one call, with what each refusal needs to be counted.

    Args:
        X: One flat state per row.
        table, F, I: As :func:`scene_state`.
        verdicts: (n,) bool, the verdicts.
        outs: (n, 2) int, each state's ``out`` of :func:`scene_state`.
        sigmas: (n, 3): sigma of N, A, B of the robot that failed (nan when not measured).
        hits: (n, 2) int: the pair (rows) of a state refused by a primitive contact, else -1.
    """
    out = np.empty(2, dtype=np.int64)
    for s in range(X.shape[0]):
        verdicts[s] = scene_state(X[s], table, F, I, out)
        outs[s, 0], outs[s, 1] = out[0], out[1]
        hits[s, 0], hits[s, 1] = -1, -1
        if out[0] >= 0:
            info = _floats(table[out[0], 8], (table[out[0], 9],))
            for a in range(3):
                sigmas[s, a] = info[_SIGMAS[a]]
        elif out[1] == 1:
            hits[s, 0], hits[s, 1] = world_hit(I)


class FusedStates:
    """The robot table of :func:`scene_state` for a scene checker (compiled kinematics, compiled collisions).

    Args:
        parts: (name, robot checker, slice of the flat state) of each moving robot, in order.
        pose_args: Robot name -> (T_world_base (4, 4), scale, shape links (n,), T_link_shape (n, 4, 4)).
        first_rows: Robot name -> its first row in the world's pose rows.
        F, I: The compiled collision world's arrays.
    """

    def __init__(self, parts, pose_args, first_rows: dict[str, int], F: np.ndarray, I: np.ndarray) -> None:
        self.F, self.I = F, I
        self._held = []  # every array whose address is in the table, kept alive here
        rows = [self._row(name, rc, part, pose_args[name], first_rows[name]) for name, rc, part in parts]
        self.table = np.array(rows, dtype=np.int64).reshape(len(rows), len(COLUMNS))
        self.out = np.zeros(2, dtype=np.int64)
        """After :meth:`check`: (robot index, status) of the robot that failed, or (-1, the world's verdict)."""

    def _row(self, name, rc, part: slice, pose, first_row: int) -> np.ndarray:
        T_world_base, scale, shape_link, T_link_shape = pose
        chain = rc.chain
        arrays = {"gf": rc.kernels.gf, "gi": rc.kernels.gi, "params": rc.params, "guess": rc.x_ref, "x": rc._x,
                  "info": rc._info, "lower": rc.lower_slack, "upper": rc.upper_slack, "cone_rx": rc.cone_rx,
                  "cone_ry": rc.cone_ry, "cone_cos": rc.cone_cos, "kind": chain.kind, "father": chain.father,
                  "placement": chain.placement, "var": chain.var, "links": chain.poses_into(rc.x_ref),
                  "T_world_base": T_world_base, "scale": np.array([scale]), "shape_link": shape_link,
                  "T_link_shape": T_link_shape, "target": np.zeros(part.stop - part.start)}
        row = np.zeros(len(COLUMNS), dtype=np.int64)
        for key, a in arrays.items():
            expected = np.float64 if key not in ("gi", "cone_rx", "cone_ry", "kind", "father", "var",
                                                 "shape_link") else np.int64
            if a.dtype != expected or not a.flags.c_contiguous:
                raise TypeError(f"robot {name!r}: {key} must be a contiguous {expected.__name__} array, "
                                f"got {a.dtype} (contiguous: {a.flags.c_contiguous})")
            row[_C[key]] = a.ctypes.data
            self._held.append(a)
        sizes = {"n_gf": len(rc.kernels.gf), "n_gi": len(rc.kernels.gi), "n_x": len(rc._x), "n_info": len(rc._info),
                 "n_cones": len(rc.cone_rx), "n_links": len(chain.kind), "n_shapes": len(shape_link),
                 "first_row": first_row, "first_op": part.start, "n_op": part.stop - part.start}
        for key, value in sizes.items():
            row[_C[key]] = value
        return row

    def check_batch(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:func:`scene_states` on the rows of ``X`` (contiguous float64): (verdicts, outs, sigmas, hits)."""
        n = X.shape[0]
        verdicts, outs = np.zeros(n, dtype=np.bool_), np.zeros((n, 2), dtype=np.int64)
        sigmas, hits = np.full((n, 3), np.nan), np.zeros((n, 2), dtype=np.int64)
        scene_states(X, self.table, self.F, self.I, verdicts, outs, sigmas, hits)
        return verdicts, outs, sigmas, hits

    def check(self, x: np.ndarray) -> bool:
        """:func:`scene_state` at ``x`` (contiguous float64); see :attr:`out` for why it failed."""
        return scene_state(x, self.table, self.F, self.I, self.out)
