"""Binding a geometry to the shared kernels: its structure and numbers packed into ``gf`` and ``gi``.

Everything the compiled routines need of one geometry, computed once (a millisecond or
two, numpy): the geometry vector p, the scaling D_r, D_c, the joint limits and cones, the
IK, FK and N blocks with the N blocks' generic ranks and pivots, the orientation of O at
the reference (``FLIP``, ``O_REF``), the reference working-mode signature, the
geometry's trivial rows, and the addresses of the topology's compiled ``fj`` and
``weld``. Laid out by :mod:`kinematics.kernels.layout`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import layout as L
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


def _int_arrays(st: KernelStructure, ref_sig: np.ndarray) -> list[np.ndarray]:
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
               np.array(st.trivial, dtype=np.int64)]
    return arrays


def _scratch_sizes(st: KernelStructure) -> tuple[int, int]:
    """(MB, MM): the largest IK/FK block dimension, and the size of the elimination's scratch matrices."""
    blocks = [*st.ik_blocks, *st.fk_blocks]
    mb = max([1, *(max(len(r), len(c)) for r, c in blocks)])
    mm = max([1, st.n_rows, st.n_eq, len(st.active) + len(st.operational),
              *(max(len(r), len(c)) for r, c in (*blocks, *st.n_blocks))])
    return mb, mm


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
    gi_arr = np.array(gi + data, dtype=np.int64)
    gf_arr = np.array(gf or [0.0], dtype=np.float64)
    return gf_arr, gi_arr


def bind(model, analysis, fj_address: int, weld_address: int) -> Binding:
    """The :class:`Binding` of ``model`` (a BoundModel) at its assembled reference ``analysis.x``."""
    st = build_structure(model, analysis)
    x_ref = np.array(st.x_ref)
    J_ref = st.full_rows(model.jacobian_numeric(x_ref))
    flip = orientation_flip(st, J_ref)
    _, O_ref, A_ref, B_ref, _ = numpy_eliminate(st, J_ref, None, flip)
    ref_sig = numpy_signature(st, J_ref, A_ref, B_ref)
    O_ref_out = O_ref if st.n_redundant and O_ref.size else np.zeros((1, 1))
    mb, mm = _scratch_sizes(st)
    cones = st.cones
    floats = [model.p, np.array(st.row_scale), np.array(st.col_scale), np.array(st.lower), np.array(st.upper),
              np.array([c[2] for c in cones], dtype=float), np.ascontiguousarray(O_ref_out, dtype=float)]
    scalars = {
        L.G_NX: st.n_x, L.G_NROWS: st.n_rows, L.G_NEQ: st.n_eq, L.G_NP: len(model.p), L.G_NOUT: st.n_out,
        L.G_NSIG: len(ref_sig), L.G_RANK_N: st.rank_N, L.G_RANK_A: st.rank_A, L.G_RANK_B: st.rank_B,
        L.G_NRED: st.n_redundant, L.G_FLIP: flip, L.G_NWELD: len(model.table.welds), L.G_FJ: fj_address,
        L.G_WELD: weld_address, L.G_MB: mb, L.G_MM: mm,
    }
    gf, gi = _pack(st, _int_arrays(st, ref_sig), floats, scalars)
    return Binding(st, gf, gi, ref_sig)
