"""Structure of a model baked into its kernel module: sparsity, blocks, generic ranks, limits.

Computed once at generation time (plain Python and numpy): the bipartite components of
E_k that make the inverse kinematics block diagonal (one block per leg), the blocks of N
with their generic ranks and pivot columns at the reference, the scaling D_r, D_c, and
the joint limits as bounds and cones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.mobility import RANK_RTOL
from ..description.topology import JointKind, SerialLink


def _components(pattern: list[set[int]], rows: range, unknowns: list[int]) -> list[tuple[list[int], list[int]]]:
    """Connected components of the bipartite graph equations <-> unknown columns.

    ``pattern[i]`` holds the columns where row i of E_k is not identically zero. Rows
    that touch no unknown are gathered in one last block with no columns.
    """
    unknown = set(unknowns)
    parent = {c: c for c in unknowns}

    def find(c: int) -> int:
        while parent[c] != c:
            parent[c] = parent[parent[c]]
            c = parent[c]
        return c

    for i in rows:
        cs = sorted(pattern[i] & unknown)
        for c in cs[1:]:
            a, b = find(cs[0]), find(c)
            if a != b:
                parent[max(a, b)] = min(a, b)
    groups: dict[int, tuple[list[int], list[int]]] = {}
    free_rows = []
    for i in rows:
        cs = sorted(pattern[i] & unknown)
        if not cs:
            free_rows.append(i)
            continue
        groups.setdefault(find(cs[0]), ([], []))[0].append(i)
    for c in unknowns:
        root = find(c)
        if root in groups:
            groups[root][1].append(c)
    blocks = sorted(groups.values(), key=lambda rc: rc[0][0])
    if free_rows:
        blocks.append((free_rows, []))
    return blocks


def _rank(X: np.ndarray, rtol: float) -> int:
    if X.size == 0:
        return 0
    s = np.linalg.svd(X, compute_uv=False)
    return int(np.sum(s > rtol * max(1.0, float(s[0]))))


def _pivots(X: np.ndarray, rank: int) -> list[int]:
    """The first ``rank`` columns of X that are independent, taken in order (greedy)."""
    chosen: list[int] = []
    for j in range(X.shape[1]):
        if len(chosen) == rank:
            break
        if _rank(X[:, [*chosen, j]], 1e-9) == len(chosen) + 1:
            chosen.append(j)
    return chosen


@dataclass(frozen=True)
class KernelStructure:
    """Sparsity, blocks, scaling, limits and generic ranks baked into a kernel module."""

    n_x: int
    n_eq: int
    active: tuple[int, ...]
    passive: tuple[int, ...]
    operational: tuple[int, ...]
    row_scale: tuple[float, ...]
    col_scale: tuple[float, ...]
    length: float
    """Characteristic length L [length unit]."""
    pattern: tuple[tuple[int, ...], ...]
    """Columns of each row of E_k that are not identically zero."""
    ik_blocks: tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]
    """(rows, X columns) of each leg block with the platform given (unknowns q_a, q_p)."""
    fk_blocks: tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]
    """(rows, X columns) of each block with the actuators given (unknowns q_p, X_op)."""
    n_blocks: tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]
    """(rows, passive-local columns) of each block of N."""
    n_block_ranks: tuple[int, ...]
    n_block_pivots: tuple[tuple[int, ...], ...]
    """Per N block: local indices of ``rank`` columns independent at the reference."""
    rank_N: int
    rank_A: int
    rank_B: int
    n_redundant: int
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    cones: tuple[tuple[int, int, float], ...]
    """(index of rx, index of ry, cos of the cone angle) per limited U/S joint."""
    x_ref: tuple[float, ...]
    """Assembled reference configuration (the working mode)."""

    @property
    def n_out(self) -> int:
        """Rows of A and B."""
        return self.n_eq - self.rank_N - self.n_redundant


def build_structure(model, analysis) -> KernelStructure:
    """Blocks, generic ranks and limits of ``model`` at the reference of ``analysis``."""
    n_x, n_eq = model.n_variables, model.n_equations
    L = model.mechanism.length_scale()
    rs, cs = model.row_scale(L), model.column_scale(L)
    Ek = model.Ek
    pattern = [{j for j in range(n_x) if Ek[i, j] != 0} for i in range(n_eq)]
    act, pas, ops = list(model.active), list(model.passive), list(model.operational)
    rows = range(n_eq)
    ik_blocks = _components(pattern, rows, sorted(act + pas))
    fk_blocks = _components(pattern, rows, sorted(pas + ops))
    x_ref = np.asarray(analysis.x, dtype=float)
    Es = model.jacobian_numeric(x_ref) * rs[:, None] * cs[None, :]
    rank_N = analysis.expected_ranks["N"]
    n_blocks, ranks, pivots = _passive_blocks(pattern, Es, pas, rank_N)
    lower, upper, cones = _joint_limits(model)
    return KernelStructure(
        n_x=n_x, n_eq=n_eq, active=tuple(act), passive=tuple(pas), operational=tuple(ops),
        row_scale=tuple(float(v) for v in rs), col_scale=tuple(float(v) for v in cs), length=float(L),
        pattern=tuple(tuple(sorted(p)) for p in pattern),
        ik_blocks=tuple((tuple(r), tuple(c)) for r, c in ik_blocks),
        fk_blocks=tuple((tuple(r), tuple(c)) for r, c in fk_blocks),
        n_blocks=tuple(n_blocks), n_block_ranks=tuple(ranks), n_block_pivots=tuple(pivots),
        rank_N=rank_N, rank_A=analysis.expected_ranks["A"], rank_B=analysis.expected_ranks["B"],
        n_redundant=analysis.n_equations - analysis.rank_Ek,
        lower=tuple(float(v) for v in lower), upper=tuple(float(v) for v in upper),
        cones=tuple(cones),
        x_ref=tuple(float(v) for v in x_ref),
    )


def _passive_blocks(pattern: list[set[int]], Es: np.ndarray, pas: list[int], rank_N: int):
    """Blocks of N (rows, passive-local columns), their ranks and pivots at the scaled reference Es."""
    n_eq = Es.shape[0]
    local = {c: k for k, c in enumerate(pas)}
    n_blocks, ranks, pivots = [], [], []
    for r, c in _components(pattern, range(n_eq), pas):
        sub = Es[np.ix_(r, c)] if c else np.zeros((len(r), 0))
        rk = _rank(sub, RANK_RTOL)
        n_blocks.append((tuple(r), tuple(local[j] for j in c)))
        ranks.append(rk)
        pivots.append(tuple(_pivots(sub, rk)))
    if sum(ranks) != rank_N:
        # Blocks do not reveal the generic rank at the reference: one dense block.
        sub = Es[:, pas]
        n_blocks = [(tuple(range(n_eq)), tuple(range(len(pas))))]
        ranks = [rank_N]
        pivots = [tuple(_pivots(sub, rank_N))]
    return n_blocks, ranks, pivots


def _joint_limits(model) -> tuple[np.ndarray, np.ndarray, list[tuple[int, int, float]]]:
    """Lower and upper bounds of every variable (n_x,) and the (rx, ry, cos angle) of each limited cone."""
    lower = np.full(model.n_variables, -math.inf)
    upper = np.full(model.n_variables, math.inf)
    cones = []
    for link in model.mechanism.links:
        if not isinstance(link, SerialLink):
            continue
        lim = link.joint.limits
        comps = link.joint.kind.components
        for k, comp in enumerate(comps):
            idx = model.variable(f"{link.name}.{comp}").index
            lo = lim.lower[k] if k < len(lim.lower) else None
            hi = lim.upper[k] if k < len(lim.upper) else None
            if lo is not None:
                lower[idx] = lo
            if hi is not None:
                upper[idx] = hi
        if lim.cone is not None and link.joint.kind in (JointKind.U, JointKind.S):
            irx = model.variable(f"{link.name}.rx").index
            iry = model.variable(f"{link.name}.ry").index
            cones.append((irx, iry, math.cos(lim.cone)))
    return lower, upper, cones
