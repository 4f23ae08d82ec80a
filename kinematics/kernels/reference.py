"""The kernels' elimination and working-mode signature in numpy: reference for the generator, tests, benchmark.

Same algorithm as :func:`kinematics.kernels.routines.elimination_step`, with
numpy's SVD: O is oriented block by block (``det([N_piv | O_b]) > 0``), then by the
global sign ``flip``, and, for an overconstrained model, against a reference basis.
Binding a geometry (:mod:`kinematics.kernels.binding`) evaluates it at the reference
configuration for ``FLIP``, ``O_REF`` and the reference signature. ``J`` is E_k in the
topology's rows (``st.n_rows``, zeros on the geometry's trivial rows).
"""

from __future__ import annotations

import math

import numpy as np

from .structure import KernelStructure


def _orient(N_piv: np.ndarray, O_b: np.ndarray) -> np.ndarray:
    if O_b.shape[1] and np.linalg.det(np.hstack([N_piv, O_b])) < 0:
        O_b = O_b.copy()
        O_b[:, -1] *= -1
    return O_b


def numpy_eliminate(st: KernelStructure, J: np.ndarray, O_ref: np.ndarray | None, flip: int = 1):
    """(Es, O, A, B, sigma_N) by numpy's SVD, with the kernels' orientation of O."""
    rs, cs = np.array(st.row_scale), np.array(st.col_scale)
    Es = J * rs[:, None] * cs[None, :]
    pas = np.array(st.passive, dtype=int)
    blocks = []
    svals = []
    for (rows, cols), r, piv in zip(st.n_blocks, st.n_block_ranks, st.n_block_pivots, strict=True):
        rows = list(rows)
        if not cols:
            blocks.append((rows, np.eye(len(rows))))
            continue
        Nb = Es[np.ix_(rows, pas[list(cols)])]
        U, s, _ = np.linalg.svd(Nb, full_matrices=True)
        svals.extend(s)
        blocks.append((rows, _orient(Nb[:, list(piv)], U[:, r:])))
    k0 = st.n_eq - st.rank_N
    O0 = np.zeros((st.n_rows, k0))
    col = 0
    for rows, Ob in blocks:
        O0[np.ix_(rows, range(col, col + Ob.shape[1]))] = Ob
        col += Ob.shape[1]
    if flip < 0 and k0:
        O0[:, -1] *= -1
    svals = sorted(svals, reverse=True)
    sigma_n = math.inf if st.rank_N == 0 else (svals[st.rank_N - 1] if len(svals) >= st.rank_N else 0.0)
    M, K = Es[:, list(st.active)], Es[:, list(st.operational)]
    O = O0
    if st.n_redundant and k0:
        U, _, _ = np.linalg.svd(O0.T @ np.hstack([M, K]), full_matrices=True)
        O = O0 @ U[:, : k0 - st.n_redundant]
        if O_ref is not None and O.shape[1] and np.linalg.det(O.T @ O_ref) < 0:
            O[:, -1] *= -1
    return Es, O, O.T @ K, O.T @ M, sigma_n


def orientation_flip(st: KernelStructure, J: np.ndarray) -> int:
    """-1 when the block-wise oriented O gives det([N_piv | O]) < 0 in X's order, else 1.

    With this sign, det A and det B have the signs of det [N K] and det [N M] wherever
    those are square (:mod:`kinematics.analysis.singularity`): det [N K] = det [N | O] det(O^T K).
    """
    Es, O, _, _, _ = numpy_eliminate(st, J, None)
    pas = np.array(st.passive, dtype=int)
    piv = sorted(int(pas[cols[p]]) for (_, cols), pv in zip(st.n_blocks, st.n_block_pivots, strict=True)
                 for p in pv)
    if not O.shape[1] or st.n_redundant:
        return 1
    kept = list(st.kept)
    Mo = np.hstack([Es[kept][:, piv], O[kept]])
    if Mo.shape[0] != Mo.shape[1]:
        return 1
    return -1 if np.linalg.det(Mo) < 0 else 1


def numpy_sigma(X: np.ndarray, rank: int) -> float:
    """r-th singular value by numpy's SVD (inf for rank 0)."""
    if rank <= 0:
        return math.inf
    s = np.linalg.svd(X, compute_uv=False) if X.size else np.zeros(0)
    return float(s[rank - 1]) if s.size >= rank else 0.0


def numpy_signature(st: KernelStructure, J: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Working-mode signature: sign det A, sign det B, sign det of each square leg block."""
    def sdet(X):
        return int(np.sign(np.linalg.det(X))) if X.shape[0] == X.shape[1] and X.size else 0

    legs = [sdet(J[np.ix_(r, c)]) if len(r) == len(c) and r else 0 for r, c in st.ik_blocks]
    return np.array([sdet(A), sdet(B), *legs], dtype=np.int64)

