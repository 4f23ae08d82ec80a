"""Plots (matplotlib, PNG): singularity measures and clearance along a path; measure maps."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from kinematics import solve_closure

from ..files import output_mode


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_atomic(fig, path: str | Path) -> Path:
    """Save a matplotlib figure through a temporary file in the same folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = output_mode(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".png", dir=path.parent)
    os.fchmod(fd, mode)  # mkstemp's 0600 would ignore the umask
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110)
        os.replace(tmp, path)
    finally:
        Path(tmp).unlink(missing_ok=True)
    return path


def plot_margins(traj: dict, path: str | Path) -> Path:
    """sigma of N, A, B and the clearance along the path of every robot, with thresholds."""
    plt = _figure()
    robots = traj["robots"]
    fig, axes = plt.subplots(len(robots) + 1, 1, figsize=(8, 2.4 * (len(robots) + 1)), sharex=True, squeeze=False)
    colors = {"N": "tab:blue", "A": "tab:red", "B": "tab:green"}
    for ax, r in zip(axes[:-1, 0], robots, strict=True):
        t = [s["t"] for s in r["steps"]]
        for k in "NAB":
            ax.plot(t, [s["sigma"][k] for s in r["steps"]], color=colors[k], label=f"sigma {k}")
            ax.axhline(r["thresholds"][k], color=colors[k], ls="--", lw=0.8)
        ax.set_ylabel(r["name"])
        ax.set_yscale("log")
        ax.legend(loc="upper right", fontsize=7, ncol=3)
        ax.grid(True, alpha=0.3)
    ax = axes[-1, 0]
    r = robots[0]
    ax.plot([s["t"] for s in r["steps"]], [s["clearance"] for s in r["steps"]], color="k")
    ax.axhline(0.0, color="r", lw=0.8)
    ax.set_ylabel(f"clearance [{traj.get('length_unit', '')}]")
    ax.set_xlabel("t [s]")
    ax.grid(True, alpha=0.3)
    fig.suptitle(f"{Path(traj['scene']).name}: singularity margins (dashed: thresholds) and clearance")
    fig.tight_layout()
    out = save_atomic(fig, path)
    plt.close(fig)
    return out


def plot_measure_map(robot, axis_values: dict, xs: np.ndarray, ys: np.ndarray, free_axes: tuple[str, str],
                     measure: str, path: str | Path) -> Path:
    """Map of sigma(measure) over a slice of the operational space (singular loci in dark).

    Args:
        robot: a kinematics.Robot.
        axis_values: fixed operational labels -> value.
        xs, ys: grid values of the two free operational labels ``free_axes``.
        measure: "N", "A", "B" or "min" (the smallest of the three).
        path: PNG file.
    """
    plt = _figure()
    m = robot.model
    op = list(m.operational)
    labels = [m.variables[i].label for i in op]
    free = sorted(set(m.active) | set(m.passive))
    x = robot.analysis.x.copy()
    L = robot.mechanism.length_scale()
    grid = np.full((len(ys), len(xs)), np.nan)
    for j, yv in enumerate(ys):
        row_start = None
        for i, xv in enumerate(xs):
            vals = dict(axis_values)
            vals[free_axes[0]], vals[free_axes[1]] = xv, yv
            x0 = (row_start if i == 0 and row_start is not None else x).copy()
            x0[op] = [vals[lab] for lab in labels]
            res = solve_closure(m.f_numeric, m.jacobian_numeric, x0, free=free, tol=1e-11, max_iter=40, scale=L)
            if not res.converged:
                continue
            x = res.x
            if i == 0:
                row_start = x.copy()
            ms = robot.singularity_report(x).measures
            grid[j, i] = min(v.sigma for v in ms.values()) if measure == "min" else ms[measure].sigma
        x = row_start if row_start is not None else robot.analysis.x.copy()
    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    im = ax.pcolormesh(xs, ys, np.log10(np.maximum(grid, 1e-6)), shading="auto", cmap="viridis")
    fig.colorbar(im, ax=ax, label=f"log10 sigma({measure})")
    fixed = ", ".join(f"{k} = {v:g}" for k, v in axis_values.items())
    ax.set_title(f"{robot.name}: sigma({measure}) at {fixed}\n(white: no assembly)")
    ax.set_xlabel(free_axes[0])
    ax.set_ylabel(free_axes[1])
    fig.tight_layout()
    out = save_atomic(fig, path)
    plt.close(fig)
    return out
