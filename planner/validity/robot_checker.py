"""Kinematic validity of one scene robot: closure in its working mode, joint limits, singularity margins."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinematics import KINDS, Chain, JointKind, SerialLink, solve_closure, within_limits
from kinematics import kernels as kn

from ..scene import SceneRobot
from .rejections import STATE_REASONS, Rejections

NOT_CONVERGED, WRONG_MODE, LIMITS = kn.S_NOT_CONVERGED, kn.S_WRONG_MODE, kn.S_LIMITS
"""Status bits of the kernels, read once (the rejection path tests them)."""

REASONS = ("closure", "working_mode", "limits", "singular", "collision")
"""Categories of invalidity, in the order the full solve (:meth:`RobotChecker.solve`) reports them."""
STATE_ORDER = ("closure", "limits", "working_mode", "singular")
"""The order in which the state checks (:meth:`RobotChecker.solve_fast`, the one-call check) test and count
a robot's kinematic reasons: limits right after the closure is solved, before the elimination that the
working mode and the measures need, so a state out of its limits pays for neither. A state both out of a
limit and off its working mode is counted under "limits"; one out of a limit and near-singular too."""
_UNDECIDED = kn.S_NOT_CONVERGED | kn.S_WRONG_MODE | kn.S_FALSE_ROOT  # status bits that depend on the guess


@dataclass
class JointSolution:
    """One robot's joint solution at given operational coordinates."""

    x: np.ndarray
    """Every variable of X, (n_x,) [robot unit, rad]."""
    converged: bool
    """Closure equations solved (max|F| <= tolerance)."""
    residual: float
    """max|F| [robot unit]."""
    sigma: dict[str, float]
    """Scaled r-th singular values of N, A, B."""
    det_signs: tuple[int, int]
    """Signs of det A and det B (0 where not square)."""
    problem: str | None
    """Why the state is kinematically invalid, or None."""
    category: str | None
    """One of REASONS, or None."""


class RobotChecker:
    """Kinematic validity of one scene robot: closure, working mode, limits, singularity.

    Backends (same semantics): "compiled" solves and measures in the robot's numba
    kernels (:mod:`kinematics.kernels`: inverse kinematics leg by leg fused with the
    sigmas of N, A, B and the working-mode signature); "numpy" uses the symbolic
    model's lambdified F and E_k, a Python damped Newton and the reference singularity
    report (the baseline of the planning benchmark).
    """

    def __init__(self, sr: SceneRobot, backend: str = "compiled") -> None:
        if backend not in ("compiled", "numpy"):
            raise ValueError(f"backend must be 'compiled' or 'numpy', got {backend!r}")
        self.backend = backend
        self.scene_robot = sr
        robot = sr.robot
        self.model = robot.model
        self.analysis = robot.analysis
        m = self.model
        self.op = np.array(m.operational, dtype=int)
        self.free = np.array(sorted(set(m.active) | set(m.passive)), dtype=int)
        self.x_ref = self.analysis.x.copy()
        self.length = robot.mechanism.length_scale()
        self._free_scale = m.column_scale(self.length)[self.free]
        self.thresholds = dict(sr.thresholds)
        n = m.n_variables
        self.lower = np.full(n, -np.inf)
        self.upper = np.full(n, np.inf)
        self.cones: list[tuple[int, int, float, str]] = []
        for link in robot.mechanism.links:
            if not isinstance(link, SerialLink):
                continue
            lim = link.joint.limits
            for k, comp in enumerate(link.joint.kind.components):
                i = m.variable(f"{link.name}.{comp}").index
                if lim.lower and lim.lower[k] is not None:
                    self.lower[i] = lim.lower[k]
                if lim.upper and lim.upper[k] is not None:
                    self.upper[i] = lim.upper[k]
            cone = sr.cones.get(link.name, lim.cone)
            if cone is not None and link.joint.kind in (JointKind.U, JointKind.S):
                self.cones.append((m.variable(f"{link.name}.rx").index, m.variable(f"{link.name}.ry").index,
                                   math.cos(cone), link.name))
        for label, (lo, hi) in sr.limits.items():
            i = m.variable(label).index
            self.lower[i], self.upper[i] = lo, hi
        self.labels = [v.label for v in m.variables]
        self.rejections = Rejections()
        """Where the rejections of :meth:`solve_fast` are counted (a scene checker shares one)."""
        self._keys = {reason: (sr.name, reason) for reason in STATE_REASONS}
        ref = self.reference_measures(self.x_ref)
        self.ref_signs = ref[1]
        self.chain = Chain(m)
        self.cone_rx = np.array([c[0] for c in self.cones], dtype=np.int64)
        self.cone_ry = np.array([c[1] for c in self.cones], dtype=np.int64)
        self.cone_cos = np.array([c[2] for c in self.cones])
        if backend == "compiled":
            self.kn = kn
            self.kernels = robot.kernels
            # limits are checked here, with the scene's overrides, not with the robot file's
            self.params = self.kernels.params(thresholds=self.thresholds, check_limits=False, max_iter=30)
            self._x, self._info = self.kernels.new_outputs()
        # 1e-12 of slack on every bound, folded in: the bounds every limit test here reads
        self.lower_slack = self.lower - 1e-12
        self.upper_slack = self.upper + 1e-12

    # -- kinematics ----------------------------------------------------------------------
    def reference_measures(self, x: np.ndarray) -> tuple[dict[str, float], tuple[int, int]]:
        """Sigmas of N, A, B and the signs of det A, det B by the reference singularity report."""
        rep = self.scene_robot.robot.singularity_report(x)
        ms = rep.measures
        return ({k: ms[k].sigma for k in "NAB"}, (ms["A"].det_sign or 0, ms["B"].det_sign or 0))

    def solve(self, x_op: np.ndarray, guess: np.ndarray | None = None) -> JointSolution:
        """Joint solution at operational coordinates ``x_op`` (n_op,), continued from ``guess`` (n_x,)."""
        if self.backend == "numpy":
            return self._solve_numpy(x_op, guess)
        kn, info = self.kn, self._info
        self.kernels.ik(np.ascontiguousarray(x_op, dtype=float), self.x_ref if guess is None else guess,
                        self.params, self._x, info)
        x = self._x.copy()
        if info[kn.I_CONVERGED] < 0.5 or info[kn.I_FALSE_ROOT] >= 0:
            return JointSolution(x, False, float(info[kn.I_RESIDUAL]), {k: 0.0 for k in "NAB"}, (0, 0),
                                 f"closure equations not solved (|F| = {info[kn.I_RESIDUAL]:.2g})", "closure")
        sigma = {"N": float(info[kn.I_SIGMA_N]), "A": float(info[kn.I_SIGMA_A]), "B": float(info[kn.I_SIGMA_B])}
        signs = (int(info[kn.I_DET_A]), int(info[kn.I_DET_B]))
        if info[kn.I_IN_MODE] < 0.5:
            entry = int(info[kn.I_MODE_ENTRY])
            what = self.kernels.signature_labels[entry] if 0 <= entry < len(self.kernels.signature_labels) else "?"
            return JointSolution(x, True, float(info[kn.I_RESIDUAL]), sigma, signs,
                                 f"left the working mode: the sign of {what} differs from the reference's",
                                 "working_mode")
        problem, category = self._problem(x, sigma, signs)
        return JointSolution(x, True, float(info[kn.I_RESIDUAL]), sigma, signs, problem, category)

    def solve_fast(self, x_op: np.ndarray, guess: np.ndarray | None = None) -> np.ndarray | None:
        """The hot path: the joint vector when the state is kinematically valid, else None (compiled backend)."""
        if self.backend == "numpy":
            s = self._solve_numpy(x_op, guess)
            if s.converged and s.problem is None:
                return s.x
            self.rejections.state(self.scene_robot.name, self.reason_of(s), x_op)
            return None
        status = self.kernels.ik_within(x_op, self.x_ref if guess is None else guess, self.params, self._x,
                                        self._info, self.lower_slack, self.upper_slack, self.cone_rx, self.cone_ry,
                                        self.cone_cos)
        if status != 0:  # not converged, false root, limits, working mode or singular (STATE_ORDER)
            self._reject(self.rejection_reason(status), x_op)
            return None
        return self._x.copy()

    def solve_valid(self, x_op: np.ndarray) -> JointSolution | None:
        """:meth:`solve` from the reference when the state is kinematically valid (the kernels' status 0: then
        :meth:`solve` finds no problem either), else None, counting nothing (compiled backend; numpy: None)."""
        if self.backend == "numpy":
            return None
        kn, info = self.kn, self._info
        status = self.kernels.ik_within(x_op, self.x_ref, self.params, self._x, info, self.lower_slack,
                                        self.upper_slack, self.cone_rx, self.cone_ry, self.cone_cos)
        if status != 0:
            return None
        sigma = {"N": float(info[kn.I_SIGMA_N]), "A": float(info[kn.I_SIGMA_A]), "B": float(info[kn.I_SIGMA_B])}
        return JointSolution(self._x.copy(), True, float(info[kn.I_RESIDUAL]), sigma,
                             (int(info[kn.I_DET_A]), int(info[kn.I_DET_B])), None, None)

    def solve_closure(self, x_op: np.ndarray) -> np.ndarray | None:
        """The closure solved from the reference at ``x_op`` (joint vector), or None when it is not (no other
        check, nothing counted): the fresh solve a motion's end is compared with."""
        if self.backend == "numpy":
            s = self._solve_numpy(x_op, None)
            return s.x if s.converged else None
        status = self.kernels.ik(x_op, self.x_ref, self.params, self._x, self._info)
        return None if status & (NOT_CONVERGED | kn.S_FALSE_ROOT) else self._x.copy()

    def solve_verdict(self, x_op: np.ndarray, guess: np.ndarray) -> tuple[np.ndarray | None, bool]:
        """Motion rakes: (joint vector, False) when valid; (None, True) when solved in the working mode but
        out of a limit or near-singular (invalid whatever the guess); (None, False) when not solved in
        the working mode from ``guess`` (undecided)."""
        if self.backend == "numpy":
            s = self._solve_numpy(x_op, guess)
            if s.converged and s.problem is None:
                return s.x, False
            return None, s.converged and s.category in ("limits", "singular")
        status = self.kernels.ik(x_op, guess, self.params, self._x, self._info)
        if status & _UNDECIDED:
            return None, False
        if status != 0 or not within_limits(self._x, self.lower_slack, self.upper_slack, self.cone_rx, self.cone_ry,
                                            self.cone_cos):
            return None, True
        return self._x.copy(), False

    def _reject(self, reason: str, x_op: np.ndarray) -> None:
        """Count a refused state (the hot path: one counter; the first state of a reason kept as its example)."""
        key = self._keys[reason]
        states = self.rejections.states
        states[key] += 1
        if states[key] == 1:
            self.rejections.examples[key] = np.array(x_op, dtype=float)

    def rejection_reason(self, status: int) -> str:
        """The first reason (in the order of :data:`STATE_ORDER`) behind a non-zero status of ``solve_within``.

        The kernels test the scene's limits right after the closure is solved and stop
        there (S_LIMITS alone), so a state out of them has no working mode or measures.
        """
        if status & NOT_CONVERGED:  # S_FALSE_ROOT comes with it
            return "closure"
        if status & LIMITS:
            return "limits"
        if status & WRONG_MODE:
            return "working_mode"
        kn, info = self.kn, self._info
        return self.singular_reason((info[kn.I_SIGMA_N], info[kn.I_SIGMA_A], info[kn.I_SIGMA_B]))

    def reason_key(self, status: int) -> tuple[str, str]:
        """(robot name, :meth:`rejection_reason`) of a non-zero status of ``solve_within``, the key of
        :attr:`Rejections.states`."""
        return self._keys["limits" if status == LIMITS else self.rejection_reason(status)]

    def singular_reason(self, sigmas) -> str:
        """The reason of a state refused as near-singular with sigma of N, A, B ``sigmas``: the first below its
        threshold."""
        for k, sigma in zip("NAB", sigmas, strict=True):
            if sigma < self.thresholds[k]:
                return f"singular_{k}"
        return "closure"  # pragma: no cover - a singular status has a sigma below its threshold

    def status_reason(self, status: int, sigmas) -> str:
        """:meth:`rejection_reason` of a solve whose status and sigma of N, A, B were kept (batches)."""
        if status & (NOT_CONVERGED | LIMITS | WRONG_MODE):
            return self.rejection_reason(status)
        return self.singular_reason(sigmas)

    def solve_step(self, x_op: np.ndarray, guess: np.ndarray) -> tuple[np.ndarray | None, tuple[int, int]]:
        """Motion checks: (joint vector or None when invalid, orientation signs), continued from ``guess``."""
        if self.backend == "numpy":
            s = self._solve_numpy(x_op, guess)
            return (s.x if s.converged and s.problem is None else None), s.det_signs
        kn, info = self.kn, self._info
        status = self.kernels.ik(x_op, guess, self.params, self._x, info)
        signs = (int(info[kn.I_DET_A]), int(info[kn.I_DET_B]))
        if status != 0 or not within_limits(self._x, self.lower_slack, self.upper_slack, self.cone_rx, self.cone_ry,
                                            self.cone_cos):
            return None, signs
        return self._x.copy(), signs

    def reason_of(self, s: JointSolution) -> str:
        """The rejection reason of an invalid solution (a ``REASONS`` category, singular by matrix)."""
        if s.category == "singular":
            return next((f"singular_{k}" for k in "NAB" if s.sigma[k] < self.thresholds[k]), "singular_N")
        return s.category or "closure"

    def _solve_numpy(self, x_op: np.ndarray, guess: np.ndarray | None) -> JointSolution:
        x0 = (self.x_ref if guess is None else guess).copy()
        x0[self.op] = x_op
        res = solve_closure(self.model.f_numeric, self.model.jacobian_numeric, x0, free=self.free,
                            tol=1e-11, max_iter=30, scale=self.length)
        x = res.x
        if not res.converged:
            return JointSolution(x, False, res.residual, {k: 0.0 for k in "NAB"}, (0, 0),
                                 f"closure equations not solved (max|F| = {res.residual:.2g})", "closure")
        sigma, signs = self.reference_measures(x)
        problem, category = self._problem(x, sigma, signs)
        return JointSolution(x, True, res.residual, sigma, signs, problem, category)

    def _problem(self, x, sigma, signs) -> tuple[str | None, str | None]:
        """The first kinematic problem (the hot path stops there), or (None, None)."""
        for found in self.problems(x, sigma, signs):
            return found
        return None, None

    def problems(self, x, sigma, signs):
        """Every kinematic problem at a solved configuration: yields (message, category)."""
        for k in (0, 1):
            if self.ref_signs[k] and signs[k] and signs[k] != self.ref_signs[k]:
                yield (f"left the working mode: sign of det {'AB'[k]} is {signs[k]:+d}, "
                       f"{self.ref_signs[k]:+d} at the reference"), "working_mode"
        for i in np.nonzero((x < self.lower - 1e-12) | (x > self.upper + 1e-12))[0]:
            yield (f"joint limit: {self.labels[i]} = {x[i]:.6g} outside [{self.lower[i]:.6g}, "
                   f"{self.upper[i]:.6g}]"), "limits"
        for irx, iry, cmin, name in self.cones:
            c = math.cos(x[irx]) * math.cos(x[iry])
            if c < cmin:
                yield (f"cone limit: {name} tilted {math.degrees(math.acos(max(-1, min(1, c)))):.2f} deg "
                       f"> {math.degrees(math.acos(cmin)):.2f} deg"), "limits"
        for k in "NAB":
            if sigma[k] < self.thresholds[k]:
                yield (f"near-singular {k}: sigma = {sigma[k]:.4g} < threshold {self.thresholds[k]:g} "
                       f"({KINDS[k].split(':')[0]})"), "singular"

    def same_branch(self, x1: np.ndarray, x2: np.ndarray) -> bool:
        """Two joint solutions are the same (no branch jump): joint values agree to 1e-6 (scaled)."""
        free = self.free
        if not free.size:
            return True
        return bool(np.max(np.abs((x1[free] - x2[free]) / self._free_scale)) < 1e-6)
