"""Structure of one geometry bound to the shared kernels: sparsity, blocks, generic ranks, limits.

Computed once per geometry (plain Python and numpy, a millisecond): the bipartite
components of E_k that make the inverse kinematics block diagonal (one block per leg),
the blocks of N with their generic ranks and pivot columns at the reference, the scaling
D_r, D_c, and the joint limits as bounds and cones. Rows are those of the topology's
F(X, p) (``n_rows``): the geometry's trivial rows belong to no block.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.mobility import RANK_RTOL
from ..description.topology import JointKind, SerialLink


def _components(pattern: list[set[int]], rows, unknowns: list[int]) -> list[tuple[list[int], list[int]]]:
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
    """Sparsity, blocks, scaling, limits and generic ranks of one geometry, in the topology's rows."""

    n_x: int
    n_rows: int
    """Rows of the topology's F(X, p)."""
    kept: tuple[int, ...]
    """The rows of this geometry's F (the others vanish identically)."""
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
    def n_eq(self) -> int:
        """Rows of this geometry's F."""
        return len(self.kept)

    @property
    def trivial(self) -> tuple[int, ...]:
        """Rows of the topology's F that vanish for this geometry."""
        kept = set(self.kept)
        return tuple(r for r in range(self.n_rows) if r not in kept)

    @property
    def n_out(self) -> int:
        """Rows of A and B."""
        return self.n_eq - self.rank_N - self.n_redundant

    def full_rows(self, J: np.ndarray) -> np.ndarray:
        """A (n_eq, ...) array of this geometry's rows as (n_rows, ...), zeros on the trivial rows."""
        out = np.zeros((self.n_rows, *J.shape[1:]))
        out[list(self.kept)] = J
        return out


def build_structure(model, analysis) -> KernelStructure:
    """Blocks, generic ranks and limits of ``model`` (a BoundModel) at the reference of ``analysis``."""
    n_x, n_rows = model.n_variables, model.table.n_rows
    kept = model.kept_rows
    L = model.mechanism.length_scale()
    rs = np.ones(n_rows)
    for k, r in enumerate(kept):
        rs[r] = model.row_scale(L)[k]
    cs = model.column_scale(L)
    pattern: list[set[int]] = [set() for _ in range(n_rows)]
    for k, r in enumerate(kept):
        pattern[r] = set(model.pattern[k])
    act, pas, ops = list(model.active), list(model.passive), list(model.operational)
    ik_blocks = _components(pattern, kept, sorted(act + pas))
    fk_blocks = _components(pattern, kept, sorted(pas + ops))
    x_ref = np.asarray(analysis.x, dtype=float)
    J = np.zeros((n_rows, n_x))
    J[list(kept)] = model.jacobian_numeric(x_ref)
    Es = J * rs[:, None] * cs[None, :]
    rank_N = analysis.expected_ranks["N"]
    n_blocks, ranks, pivots = _passive_blocks(pattern, Es, kept, pas, rank_N)
    lower, upper, cones = _joint_limits(model)
    return KernelStructure(
        n_x=n_x, n_rows=n_rows, kept=tuple(kept), active=tuple(act), passive=tuple(pas),
        operational=tuple(ops), row_scale=tuple(float(v) for v in rs), col_scale=tuple(float(v) for v in cs),
        length=float(L), pattern=tuple(tuple(sorted(p)) for p in pattern),
        ik_blocks=tuple((tuple(r), tuple(c)) for r, c in ik_blocks),
        fk_blocks=tuple((tuple(r), tuple(c)) for r, c in fk_blocks),
        n_blocks=tuple(n_blocks), n_block_ranks=tuple(ranks), n_block_pivots=tuple(pivots),
        rank_N=rank_N, rank_A=analysis.expected_ranks["A"], rank_B=analysis.expected_ranks["B"],
        n_redundant=analysis.n_equations - analysis.rank_Ek,
        lower=tuple(float(v) for v in lower), upper=tuple(float(v) for v in upper),
        cones=tuple(cones),
        x_ref=tuple(float(v) for v in x_ref),
    )


def _passive_blocks(pattern: list[set[int]], Es: np.ndarray, kept, pas: list[int], rank_N: int):
    """Blocks of N (rows, passive-local columns), their ranks and pivots at the scaled reference Es."""
    local = {c: k for k, c in enumerate(pas)}
    n_blocks, ranks, pivots = [], [], []
    for r, c in _components(pattern, kept, pas):
        sub = Es[np.ix_(r, c)] if c else np.zeros((len(r), 0))
        rk = _rank(sub, RANK_RTOL)
        n_blocks.append((tuple(r), tuple(local[j] for j in c)))
        ranks.append(rk)
        pivots.append(tuple(_pivots(sub, rk)))
    if sum(ranks) != rank_N:
        # Blocks do not reveal the generic rank at the reference: one dense block.
        sub = Es[np.ix_(list(kept), pas)]
        n_blocks = [(tuple(kept), tuple(range(len(pas))))]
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
