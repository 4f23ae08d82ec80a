"""The rules that certify a motion between checked states: sweep bound, step verdict, bisection walk."""

from __future__ import annotations

import math
from collections.abc import Callable

import numba
import numpy as np

REFINE = "refine"
"""What :func:`certify_step` answers when the step must be halved."""
RAKE = 7
"""How many states of a motion are raked before its walk: the middle, the quarters, the eighths."""


def certify_step(sweep: float, d0: float, d1: float, depth: int, max_depth: int) -> str | None:
    """Whether shapes moving at most ``sweep`` between two states with clearances d0, d1 can touch in between.

    Returns None (they cannot: accept), :data:`REFINE` (halve the step) or, once
    ``max_depth`` halvings did not settle it, why the motion cannot be certified.
    """
    if sweep < d0 + d1:
        return None
    if depth < max_depth:
        return REFINE
    return (f"cannot certify the motion: the links move {sweep:.3g} between checked states after "
            f"{max_depth} halvings, with clearances {d0:.3g} and {d1:.3g}")


def bisect_walk(n: int, step: Callable[[float, int], str | None]) -> str | None:
    """Walk a motion through the fractions 1/n, 2/n, ..., 1, halving a step wherever asked.

    ``step(t, depth)`` checks the state at fraction ``t`` against the last accepted one
    (``depth``: how many halvings led to ``t``). It answers None to accept ``t``, which
    becomes the last accepted state, :data:`REFINE` to check the midpoint between the
    last accepted state and ``t`` first, or a problem, which ends the walk.

    Returns:
        None when every state was accepted, else the problem.
    """
    stack = [k / n for k in range(n, 0, -1)]
    depth = {t: 0 for t in stack}
    prev_t = 0.0
    while stack:
        t = stack[-1]
        verdict = step(t, depth[t])
        if verdict is REFINE:
            mid = 0.5 * (prev_t + t)
            depth[mid] = depth[t] + 1
            stack.append(mid)
        elif verdict is not None:
            return verdict
        else:
            stack.pop()
            prev_t = t
    return None


def rake_order(n: int, limit: int | None = None) -> list[int]:
    """The inner states 1 .. n-1 of a motion cut into n steps, coarse to fine: middle, quarters, eighths, ...

    Each level halves the intervals of the one before (VAMP's "rake" spreads its checks
    the same way), so a collision anywhere along the motion is met after a few states.

    Args:
        n: Number of steps of the motion.
        limit: Return at most this many states (the coarsest ones).

    Returns:
        Step indices k (state k/n), each once.
    """
    out: list[int] = []
    intervals = [(0, n)]
    while intervals and (limit is None or len(out) < limit):
        finer = []
        for lo, hi in intervals:
            if hi - lo < 2:
                continue
            mid = (lo + hi) // 2
            out.append(mid)
            finer += [(lo, mid), (mid, hi)]
        intervals = finer
    return out if limit is None else out[:limit]


@numba.njit(cache=True)
def sweep_bound(P0: np.ndarray, P1: np.ndarray, radii: np.ndarray) -> float:
    """Upper bound of how far any point of any shape moved between poses P0 and P1 [scene unit].

    A point at distance <= rho from a shape's centre moves by at most |dt| + rho |R1 - R0|_2,
    and for rotations |R1 - R0|_2 = 2 sin(theta / 2) = sqrt(3 - trace(R0^T R1)), theta the
    angle of the relative rotation.
    """
    worst = 0.0
    for i in range(P0.shape[0]):
        dt = 0.0
        trace = 0.0
        for a in range(3):
            dt += (P1[i, a, 3] - P0[i, a, 3]) ** 2
            for b in range(3):
                trace += P0[i, a, b] * P1[i, a, b]
        worst = max(worst, math.sqrt(dt) + radii[i] * math.sqrt(max(3.0 - trace, 0.0)))
    return worst
