"""Elimination of passive variables (paper §4.2): O^T N = 0, A = O^T K, B = O^T M."""

from __future__ import annotations

import numpy as np


def numeric_rank(s: np.ndarray, rtol: float) -> int:
    """Number of singular values above ``rtol * max(1, s_max)``."""
    if s.size == 0:
        return 0
    return int(np.sum(s > rtol * max(1.0, float(s[0]))))


def left_null_space(
    N: np.ndarray, *, rank: int | None = None, method: str = "svd", rtol: float = 1e-9
) -> np.ndarray:
    """Orthonormal basis O of the left null space of N (``O.T @ N = 0``), shape (n_eq, n_eq - rank).

    Args:
        N: (n_eq, n_p) matrix.
        rank: the rank of N to assume (its generic rank, so that O keeps its size
            along a motion); measured with ``rtol`` when None.
        method: "svd" (rank-revealing, default) or "gram-schmidt" (the paper's:
            modified Gram-Schmidt on the columns of N then the unit vectors; kept for
            fidelity, less robust near rank loss).
        rtol: relative tolerance of the measured rank.
    """
    n_eq, n_p = N.shape
    if n_p == 0 or n_eq == 0:
        return np.eye(n_eq)
    U, s, _ = np.linalg.svd(N, full_matrices=True)
    r = numeric_rank(s, rtol) if rank is None else rank
    if method == "svd":
        return U[:, r:]
    if method != "gram-schmidt":
        raise ValueError(f"method must be 'svd' or 'gram-schmidt', got {method!r}")
    basis: list[np.ndarray] = []
    for v in [*N.T, *np.eye(n_eq)]:
        w = v.astype(float).copy()
        for _ in range(2):  # re-orthogonalise once: classical fix of Gram-Schmidt's drift
            for b in basis:
                w -= (b @ w) * b
        norm = np.linalg.norm(w)
        if norm > rtol * max(1.0, float(np.linalg.norm(v))):
            basis.append(w / norm)
        if len(basis) == n_eq:
            break
    return np.array(basis[r:]).T.reshape(n_eq, n_eq - r)


def eliminate(
    M: np.ndarray,
    N: np.ndarray,
    K: np.ndarray,
    *,
    rank_N: int | None = None,
    n_redundant: int = 0,
    method: str = "svd",
    rtol: float = 1e-9,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (O, A, B) with ``B q_a' + A X_op' = 0`` (eq. 13).

    An overconstrained model has ``n_redundant`` equations that are combinations of
    the others; their combinations lie in the left null space of N and annihilate M
    and K too, so they carry no information. They are the ``n_redundant`` directions
    of O along which ``O^T [M K]`` is smallest, and are removed: what remains of A and
    B loses rank only through the mechanism.

    Shapes: O (n_eq, r), A (r, n_op), B (r, n_a).
    """
    O = left_null_space(N, rank=rank_N, method=method, rtol=rtol)
    if n_redundant and O.shape[1]:
        U, _, _ = np.linalg.svd(O.T @ np.hstack([M, K]), full_matrices=True)
        O = O @ U[:, : max(O.shape[1] - n_redundant, 0)]
    return O, O.T @ K, O.T @ M
