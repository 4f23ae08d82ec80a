"""Binding a geometry to the shared kernels: its structure and numbers packed into ``gf`` and ``gi``.

Everything the compiled routines need of one geometry, computed once (a millisecond or
two, numpy): the geometry vector p, the scaling D_r, D_c, the joint limits and cones, the
IK, FK and N blocks with the N blocks' generic ranks and pivots, the orientation of O at
the reference (``FLIP``, ``O_REF``), the reference working-mode signature, the
geometry's trivial rows, its closed-form legs (:mod:`kinematics.kernels.legs`), the
layout of the workspaces of one solve, and the addresses of the topology's compiled
``fj`` and ``weld`` and of the shared compiled steps. Laid out by
:mod:`kinematics.kernels.layout`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import layout as L
from .legs import leg_tables
from .reference import numpy_eliminate, numpy_signature, orientation_flip
from .structure import KernelStructure, build_structure


@dataclass(frozen=True)
class Binding:
    """One geometry's data for the shared routines."""

    structure: KernelStructure
    gf: np.ndarray
    """float64 data (p, scaling, limits, cones, O_REF), read only."""
    gi: np.ndarray
    """int64 header, descriptors and arrays (sizes, ranks, blocks, signature, addresses), read only."""
    ref_signature: np.ndarray
    """Working-mode signature at the reference, (n_sig,)."""

    @property
    def n_info(self) -> int:
        """Length of the ``info`` array of one state."""
        return L.I_SIGNATURE + len(self.ref_signature)


def _padded(blocks, which: int) -> tuple[np.ndarray, np.ndarray]:
    """Entry ``which`` (0 rows, 1 columns) of every block, padded into one 2-D array, and the lengths."""
    width = max([1, *(len(b[which]) for b in blocks)])
    out = np.zeros((max(len(blocks), 1), width), dtype=np.int64)
    n = np.zeros(max(len(blocks), 1), dtype=np.int64)
    for i, b in enumerate(blocks):
        out[i, : len(b[which])] = b[which]
        n[i] = len(b[which])
    return out, n


def _int_arrays(st: KernelStructure, ref_sig: np.ndarray, legs: np.ndarray) -> list[np.ndarray]:
    """The arrays of :data:`layout.GI_ARRAYS`, in order."""
    arrays: list[np.ndarray] = [np.array(st.active, dtype=np.int64), np.array(st.passive, dtype=np.int64),
                                np.array(st.operational, dtype=np.int64)]
    for blocks in (st.ik_blocks, st.fk_blocks, st.n_blocks):
        rows, n_rows = _padded(blocks, 0)
        cols, n_cols = _padded(blocks, 1)
        arrays += [rows, n_rows, cols, n_cols]
    piv, _ = _padded([(p,) for p in st.n_block_pivots], 0)
    arrays += [np.array(st.n_block_ranks, dtype=np.int64), piv, ref_sig.astype(np.int64),
               np.array([c[0] for c in st.cones], dtype=np.int64), np.array([c[1] for c in st.cones], dtype=np.int64),
               np.array(st.trivial, dtype=np.int64), legs]
    return arrays


def _scratch_shapes(st: KernelStructure, n_weld: int) -> dict[str, tuple[int, int, int]]:
    """The shape (d0, d1, d2) of every scratch array of one solve (:data:`layout.WF_ARRAYS`, ``WI_ARRAYS``)."""
    blocks = [*st.ik_blocks, *st.fk_blocks]
    mb = max([1, *(max(len(r), len(c)) for r, c in blocks)])
    mm = max([1, st.n_rows, st.n_eq, len(st.active) + len(st.operational),
              *(max(len(r), len(c)) for r, c in (*blocks, *st.n_blocks))])
    mv2 = st.n_rows + st.n_x + 1
    k, n_op, n_a = st.n_out, len(st.operational), len(st.active)
    return {
        "F": (1, 2, st.n_rows), "J": (2, st.n_rows, st.n_x), "WN": (2, mb, mb), "VN": (1, 3, max(mb, st.n_x)),
        "O": (1, st.n_rows, max(k, 1)), "A": (1, k, n_op), "B": (1, k, n_a),
        "WM": (6, mm, mm), "VM": (1, 2, mv2), "WV": (1, 1, max(n_weld, 1)), "SCALARS": (1, 1, 4),
        "QP": (1, 1, L.N_PARAMS),
        "IM": (1, 3, mv2),
    }


def _scratch_layout(shapes: dict[str, tuple[int, int, int]]) -> tuple[dict[int, int], int, int]:
    """The descriptor slots of the scratch arrays (as gi entries) and the two workspace lengths."""
    entries: dict[int, int] = {}
    lengths = []
    for names, first in ((L.WF_ARRAYS, L.W_F), (L.WI_ARRAYS, L.W_IM)):
        offset = 0
        for k, name in enumerate(names):
            slot = first + 4 * k
            d0, d1, d2 = shapes[name]
            entries |= {slot: offset, slot + 1: d0, slot + 2: d1, slot + 3: d2}
            offset += d0 * d1 * d2
        lengths.append(offset)
    return entries, lengths[0], lengths[1]


def _pack(st: KernelStructure, ints: list[np.ndarray], floats: list[np.ndarray], scalars: dict[int, int]):
    """gf and gi from the arrays and the header scalars."""
    gi = [0] * L.GI_HEADER
    for slot, value in scalars.items():
        gi[slot] = int(value)
    data: list[int] = []
    for k, a in enumerate(ints):
        slot = L.N_SCALARS + 3 * k
        gi[slot:slot + 3] = [L.GI_HEADER + len(data), *(a.shape if a.ndim == 2 else (a.shape[0], 1))]
        data += a.ravel().tolist()
    gf: list[float] = []
    for k, a in enumerate(floats):
        slot = L.N_SCALARS + 3 * (len(L.GI_ARRAYS) + k)
        gi[slot:slot + 3] = [len(gf), *(a.shape if a.ndim == 2 else (a.shape[0], 1))]
        gf += a.ravel().tolist()
    gf = gf or [0.0]
    gi[L.G_LEN_GI], gi[L.G_LEN_GF] = len(gi) + len(data), len(gf)
    gi_arr = np.array(gi + data, dtype=np.int64)
    gf_arr = np.array(gf, dtype=np.float64)
    return gf_arr, gi_arr


def bind(model, analysis, addresses: dict[str, int]) -> Binding:
    """The :class:`Binding` of ``model`` (a BoundModel) at its assembled reference ``analysis.x``.

    ``addresses``: of the topology's compiled ``fj`` and ``weld`` (0 when it has none) and of
    the shared steps ``newton_step``, ``checks_step``, ``elimination_step`` and
    ``redundant_step`` (0 when the geometry has no redundant equation).
    """
    st = build_structure(model, analysis)
    x_ref = np.array(st.x_ref)
    J_ref = st.full_rows(model.jacobian_numeric(x_ref))
    flip = orientation_flip(st, J_ref)
    _, O_ref, A_ref, B_ref, _ = numpy_eliminate(st, J_ref, None, flip)
    ref_sig = numpy_signature(st, J_ref, A_ref, B_ref)
    O_ref_out = O_ref if st.n_redundant and O_ref.size else np.zeros((1, 1))
    cones = st.cones
    leg_ints, leg_floats = leg_tables(model, tuple(st.operational), tuple(model.idle))
    floats = [model.p, np.array(st.row_scale), np.array(st.col_scale), np.array(st.lower), np.array(st.upper),
              np.array([c[2] for c in cones], dtype=float), np.ascontiguousarray(O_ref_out, dtype=float), leg_floats]
    n_weld = len(model.table.welds)
    scratch, len_wf, len_wi = _scratch_layout(_scratch_shapes(st, n_weld))
    scalars = {
        L.G_LEN_WF: len_wf, L.G_LEN_WI: len_wi, L.G_NX: st.n_x, L.G_NROWS: st.n_rows, L.G_NEQ: st.n_eq,
        L.G_NOUT: st.n_out, L.G_RANK_N: st.rank_N, L.G_RANK_A: st.rank_A, L.G_RANK_B: st.rank_B,
        L.G_NRED: st.n_redundant, L.G_FLIP: flip, L.G_NWELD: n_weld, L.G_FJ: addresses["fj"],
        L.G_WELD: addresses["weld"], L.G_NEWTON: addresses["newton_step"], L.G_CHECKS: addresses["checks_step"],
        L.G_ELIMINATE: addresses["elimination_step"], L.G_REDUNDANT: addresses["redundant_step"], **scratch,
    }
    gf, gi = _pack(st, _int_arrays(st, ref_sig, leg_ints), floats, scalars)
    return Binding(st, gf, gi, ref_sig)
