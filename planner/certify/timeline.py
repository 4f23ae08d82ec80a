"""The time law of a trajectory document: the grid it is sampled on at a rate, and where a time falls between steps.

Playback (meshcat keyframes) and export (CSV, JointTrajectory) read a trajectory between
its steps through these two functions, so that what is drawn and what is exported are the
same motion: a time ``t`` falls in the step interval ``[times[i], times[i + 1]]`` at the
fraction ``u``, and a value is ``(1 - u) v[i] + u v[i + 1]`` there (playback slerps the
rotations of link poses with the same ``i`` and ``u``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import PlannerError

__all__ = ["TIME_TOL", "TimelineError", "frame_times", "interpolate_steps", "step_fractions"]

TIME_TOL = 1e-9
"""[s] slack when snapping a grid onto the trajectory's end."""


class TimelineError(PlannerError, ValueError):
    """A time grid or an interpolation was asked with a bad rate, bad times or times outside the steps."""


def frame_times(duration: float, fps: float) -> NDArray[np.float64]:
    """Times [s] from 0 at which a motion of ``duration`` is sampled at ``fps``.

    The grid is ``0, 1/fps, 2/fps, ...``; its last sample is exactly ``duration`` (appended
    when ``duration`` is not a whole number of frames, snapped when it is within 1 ns).
    """
    if not (0 <= duration < np.inf and 0 < fps < np.inf):
        raise TimelineError(
            f"frame_times needs a finite duration >= 0 and fps > 0; got duration {duration!r}, fps {fps!r}"
        )
    n = int(np.floor(duration * fps + TIME_TOL * fps))
    grid = np.arange(n + 1, dtype=float) / fps
    if duration - grid[-1] > TIME_TOL:
        grid = np.append(grid, duration)
    else:
        grid[-1] = duration
    return grid


def step_fractions(times: ArrayLike, t: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Where each time of ``t`` (n,) falls among the increasing step ``times`` (k,), k >= 2.

    Returns:
        ``(i, u)``, both (n,): the interval ``[times[i], times[i + 1]]`` holding each time
        (the last one holds ``times[-1]``) and the fraction ``u`` in [0, 1] reached in it.

    Raises:
        TimelineError: If a time is outside ``[times[0], times[-1]]``.
    """
    knots = np.asarray(times, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    lo, hi = knots[0], knots[-1]
    if t.ndim != 1 or not np.all((t >= lo) & (t <= hi)):
        raise TimelineError(
            f"times to interpolate must be a 1-D array within [{lo}, {hi}] s; got"
            f" min {float(np.min(t))!r}, max {float(np.max(t))!r}"
        )
    i = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2)
    span = knots[i + 1] - knots[i]
    # a zero-length interval (two steps at one time) reads its later step
    u = np.divide(t - knots[i], span, out=np.ones_like(t), where=span > 0)
    return i, u


def interpolate_steps(times: ArrayLike, values: ArrayLike, t: ArrayLike) -> NDArray[np.float64]:
    """``values`` (k, m) given at the step ``times`` (k,), read at ``t`` (n,): linear within each interval.

    A time shared by two steps reads the later one. A single step (k = 1) holds its value
    at its only time.
    """
    knots = np.asarray(times, dtype=float)
    v = np.asarray(values, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if len(knots) == 1:
        if not np.all(np.abs(t - knots[0]) <= TIME_TOL):
            raise TimelineError(f"a single-step trajectory is defined at t = {knots[0]} s only; got {t.tolist()[:5]}")
        return np.repeat(v[:1], len(t), axis=0)
    i, u = step_fractions(knots, t)
    return (1.0 - u)[:, None] * v[i] + u[:, None] * v[i + 1]
