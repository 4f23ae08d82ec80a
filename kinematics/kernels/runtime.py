"""The runtime face of the compiled kernels: :class:`Kernels` and :func:`load_kernels`.

Fastest call for one state (the planner's validity check)::

    from kinematics import Robot, kernels as kn
    k = Robot.load("3sps-paper").kernels             # generated/compiled once, disk-cached
    params = k.params(thresholds={"N": 1e-3, "A": 1e-3, "B": 1e-3})   # once
    x, info = k.new_outputs()                          # once; overwritten by every call
    status = k.solve(x_op, guess, params, x, info, kn.IK)   # x_op (n_op,), guess (n_x,):
    # contiguous float64 arrays; guess = k.x_ref or the previous solution (continuation)
    valid = status == 0     # converged, working mode, joint limits, not near-singular
    sigma_N, sigma_A, sigma_B = info[kn.I_SIGMA_N], info[kn.I_SIGMA_A], info[kn.I_SIGMA_B]
"""
from __future__ import annotations

import math
from pathlib import Path
from types import ModuleType

import numpy as np

from ..analysis.mobility import analyze
from ..analysis.singularity import DEFAULT_THRESHOLD
from ..description.topology import ConstraintKind, JointKind, SerialLink
from . import layout
from .cache import CacheState, load_module


class Kernels:
    """Compiled kernels of one robot. Build with :func:`load_kernels` (or ``robot.kernels``).

    Compiled functions (numba dispatchers; they take preallocated outputs, the fastest way
    to call them from Python, see :meth:`new_outputs`):

    - ``solve(target, guess, params, x_out, info, mode) -> status`` with mode :data:`IK`
      (target = X_op), :data:`FK` (target = q_a) or :data:`MEASURE` (checks at ``guess``);
    - ``solve_batch(T, G, params, X_out, INFO, ST, mode)`` over rows (parallel);
    - ``f_eval(x, f)``, ``fj_eval(x, f, J)``, ``fj_batch(X, F, E)``,
      ``eliminate(x, Es, O, A, B) -> sigma_N``.

    ``status`` is 0 for a valid state, else a sum of :data:`S_NOT_CONVERGED`,
    :data:`S_WRONG_MODE`, :data:`S_LIMITS`, :data:`S_SINGULAR`, :data:`S_FALSE_ROOT`;
    ``info`` is laid out by the ``I_*`` constants and ``params`` by the ``P_*`` constants
    of :mod:`kinematics.kernels.layout`. The methods :meth:`ik`, :meth:`fk`, :meth:`measure` and their
    ``*_batch`` forms are thin Python wrappers around ``solve`` / ``solve_batch``.
    """

    def __init__(self, module: ModuleType, structure_names: dict, state: CacheState) -> None:
        self.module = module
        self.cache = state
        self.key: str = module.KEY
        self.n_x: int = module.N_X
        self.n_eq: int = module.N_EQ
        self.n_info: int = module.N_INFO
        self.n_out: int = module.N_OUT
        self.active = np.array(module.ACT)
        self.passive = np.array(module.PAS)
        self.operational = np.array(module.OPS)
        self.x_ref = np.array(module.X_REF)
        self.ref_signature = np.array(module.REF_SIG)
        self.row_scale = np.array(module.RS)
        self.col_scale = np.array(module.CS)
        self.limit_names: tuple[str, ...] = structure_names["limits"]
        self.signature_labels: tuple[str, ...] = structure_names["signature"]
        self.weld_labels: tuple[str, ...] = structure_names["welds"]
        self.solve = module.solve
        self.solve_batch = module.solve_batch
        self.fj_batch = module.fj_batch
        self.f_eval = module.f_eval
        self.fj_eval = module.fj_eval
        self.eliminate = module.eliminate
        self.default_params = self.params()
        self._no_target = np.empty(0)
        self._no_targets = np.empty((1, 0))

    # -- single states and batches -----------------------------------------------------
    def ik(self, x_op, guess, params, x_out, info) -> int:
        """Inverse kinematics: ``solve(x_op, guess, params, x_out, info, IK)``."""
        return self.solve(x_op, guess, params, x_out, info, layout.IK)

    def fk(self, q_a, guess, params, x_out, info) -> int:
        """Forward kinematics: ``solve(q_a, guess, params, x_out, info, FK)``."""
        return self.solve(q_a, guess, params, x_out, info, layout.FK)

    def measure(self, x, params, info) -> int:
        """Residual, measures, working mode and limits at ``x`` (n_x,) into ``info``."""
        return self.solve(self._no_target, np.ascontiguousarray(x, dtype=float), params,
                          np.empty(self.n_x), info, layout.MEASURE)

    def ik_batch(self, X_op, G, params, X_out, INFO, ST) -> None:
        """IK of every row of X_op (n, n_op) from G (1 or n, n_x) into X_out, INFO, ST (n,)."""
        self.solve_batch(X_op, G, params, X_out, INFO, ST, layout.IK)

    def fk_batch(self, Q_a, G, params, X_out, INFO, ST) -> None:
        """FK of every row of Q_a (n, n_a) from G (1 or n, n_x)."""
        self.solve_batch(Q_a, G, params, X_out, INFO, ST, layout.FK)

    def measure_batch(self, X, params, INFO, ST) -> None:
        """Checks at every row of X (n, n_x)."""
        self.solve_batch(self._no_targets, np.ascontiguousarray(X, dtype=float), params,
                         np.empty_like(X, dtype=float), INFO, ST, layout.MEASURE)

    # -- helpers -----------------------------------------------------------------------
    @staticmethod
    def params(
        tol: float = layout.DEFAULT_TOL,
        max_iter: int = layout.DEFAULT_MAX_ITER,
        thresholds: dict[str, float] | None = None,
        max_step: float = layout.DEFAULT_MAX_STEP,
        check_limits: bool = True,
        measure: bool = True,
    ) -> np.ndarray:
        """The ``params`` array (N_PARAMS,) of ``solve`` (see the ``P_*`` constants)."""
        th = {"N": DEFAULT_THRESHOLD, "A": DEFAULT_THRESHOLD, "B": DEFAULT_THRESHOLD, **(thresholds or {})}
        p = np.zeros(layout.N_PARAMS)
        p[layout.P_TOL], p[layout.P_MAX_ITER], p[layout.P_MAX_STEP] = tol, max_iter, max_step
        p[layout.P_TH_N], p[layout.P_TH_A], p[layout.P_TH_B] = th["N"], th["A"], th["B"]
        p[layout.P_CHECK_LIMITS] = 1.0 if check_limits else 0.0
        p[layout.P_MEASURE] = 1.0 if measure else 0.0
        return p

    def new_outputs(self, n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Preallocated (x_out, info): shapes (n_x,), (n_info,) or (n, n_x), (n, n_info)."""
        if n is None:
            return np.empty(self.n_x), np.empty(self.n_info)
        return np.empty((n, self.n_x)), np.empty((n, self.n_info))

    def residual(self, x: np.ndarray) -> np.ndarray:
        """F(x), (n_eq,)."""
        f = np.empty(self.n_eq)
        self.f_eval(np.ascontiguousarray(x, dtype=float), f)
        return f

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """E_k(x), (n_eq, n_x)."""
        f = np.empty(self.n_eq)
        J = np.zeros((self.n_eq, self.n_x))
        self.fj_eval(np.ascontiguousarray(x, dtype=float), f, J)
        return J

    def eliminated(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
        """(Es, O, A, B, sigma_N) at x: scaled E_k (n_eq, n_x), O (n_eq, k), A (k, n_op), B (k, n_a)."""
        Es = np.empty((self.n_eq, self.n_x))
        O = np.empty((self.n_eq, max(self.n_out, 1)))
        A = np.empty((self.n_out, len(self.operational)))
        B = np.empty((self.n_out, len(self.active)))
        sn = self.eliminate(np.ascontiguousarray(x, dtype=float), Es, O, A, B)
        return Es, O[:, : self.n_out], A, B, float(sn)

    def limit_name(self, code: int) -> str:
        """Description of the limit with code ``code`` (info[I_LIMIT])."""
        return self.limit_names[int(code)]

    def limit_text(self, x: np.ndarray, code: int) -> str:
        """The limit with code ``code`` and the offending value at ``x`` (n_x,): the variable's, or the cone's tilt."""
        name = self.limit_name(code)
        if code < self.n_x:
            return f"{name}, value {x[code]:.6g}"
        j = code - self.n_x
        c = math.cos(x[self.module.CONE_RX[j]]) * math.cos(x[self.module.CONE_RY[j]])
        return f"{name}, tilt {math.degrees(math.acos(max(-1.0, min(1.0, c)))):.4g} deg"

    def warm_up(self, batch: bool = False) -> None:
        """Load (or compile) the single-state kernels once, and the batch one if asked."""
        x, info = self.new_outputs()
        p = self.default_params
        self.ik(self.x_ref[self.operational], self.x_ref, p, x, info)
        self.eliminated(self.x_ref)
        self.residual(self.x_ref)
        if batch:
            X, INFO = self.new_outputs(1)
            self.ik_batch(self.x_ref[None, self.operational], self.x_ref[None, :], p, X, INFO,
                          np.empty(1, dtype=np.int64))


def load_kernels(model, analysis=None, *, cache_dir: str | Path | None = None) -> Kernels:
    """Compiled kernels of ``model`` (a SymbolicModel), from the disk cache or freshly generated.

    Args:
        model: the symbolic model.
        analysis: its :class:`~kinematics.analysis.mobility.ModelAnalysis`, or a callable
            returning it (only called when the kernels must be generated); default:
            analyze(model).
        cache_dir: directory holding one sub-directory per key (default
            :func:`~kinematics.kernels.cache.cache_root`).
    """
    if analysis is None:
        def analysis_fn():
            return analyze(model)
    elif callable(analysis):
        analysis_fn = analysis
    else:
        def analysis_fn():
            return analysis
    module, state = load_module(model, analysis_fn, None if cache_dir is None else Path(cache_dir))
    return Kernels(module, _names(model, module), state)


def _names(model, module: ModuleType) -> dict:
    """Limit, signature and weld descriptions (cheap: no numerics)."""
    welds = tuple(c.label for c in model.mechanism.constraints if c.kind is ConstraintKind.LINK)
    return {"limits": _limit_names(model, module), "signature": _signature_labels(model, module),
            "welds": welds}


def _limit_names(model, module: ModuleType) -> tuple[str, ...]:
    """One description per limit code: each variable (with its bounds when it has any), then each cone."""
    labels = [f"{v.label} ({v.name})" for v in model.variables]
    limits = list(labels)
    lo, hi = np.array(module.LO), np.array(module.HI)
    for link in model.mechanism.links:
        if not isinstance(link, SerialLink):
            continue
        what = {"P": "stroke", "R": "range"}.get(link.joint.kind.value, "bound")
        for comp in link.joint.kind.components:
            i = model.variable(f"{link.name}.{comp}").index
            if math.isfinite(lo[i]) or math.isfinite(hi[i]):
                lo_s = _fmt(lo[i]) if math.isfinite(lo[i]) else "-"
                hi_s = _fmt(hi[i]) if math.isfinite(hi[i]) else "-"
                limits[i] = f"{what} of {labels[i]}: [{lo_s}, {hi_s}]"
    for link in model.mechanism.links:
        if isinstance(link, SerialLink) and link.joint.limits.cone is not None and \
                link.joint.kind in (JointKind.U, JointKind.S):
            limits.append(f"cone of {link.joint.kind.value} joint {link.name!r}: tilt <= "
                          f"{math.degrees(link.joint.limits.cone):g} deg")
    return tuple(limits)


def _signature_labels(model, module: ModuleType) -> tuple[str, ...]:
    """What each entry of the working-mode signature is the sign of."""
    rows = np.array(module.IK_ROWS)
    nr = np.array(module.IK_NR)
    sig = ["det A", "det B"]
    for b in range(int(module.IK_NB)):
        cons = sorted({model.equations[int(r)].constraint for r in rows[b, : nr[b]]})
        sig.append(f"det of the leg block of {', '.join(cons)}")
    return tuple(sig)


def _fmt(v: float | None) -> str:
    return "-" if v is None else f"{v:.6g}"
