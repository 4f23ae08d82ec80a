"""Inverse and forward kinematics by Newton from a guess (the fast path), with joint limits.

Both solvers run a damped Newton (Gauss-Newton where the system is not square) on the
closure equations F(X) = 0 inside the compiled kernels (:mod:`kinematics.kernels`):

- inverse kinematics (X_op given, unknowns q_a and q_p): with the platform given, the
  Jacobian of the unknowns is block diagonal, one block per leg, so each leg's linear
  system is solved on its own;
- forward kinematics (q_a given, unknowns q_p and X_op): one coupled system.

They start from the *working-mode reference* (the assembled reference configuration,
``robot.analysis.x``) or from a given guess (the previous solution, for continuation).
When the direct solve fails or lands outside the working mode, the target is reached by
continuation from the guess (the path from the guess's value to the target is cut in
2, 4, ... 64 steps, each solve starting from the previous one).

**Working mode.** A configuration is in the robot's working mode when its *signature*
equals the reference's: the signs of det A and det B (where square; O oriented
canonically, see :mod:`kinematics.kernels`) and, for each leg block of the inverse
kinematics that is square, the sign of the determinant of its Jacobian. A sign changes
only through a singularity of that matrix (a leg changing branch, the platform crossing
a type II singularity), so equal signs together with continuation from the reference
identify the assembly and leg branches. Joint limits are checked too: P strokes, R
ranges, explicit bounds, and U/S cones (the angle between the joint's outgoing z axis
and its rest z axis: cos = cos(rx) cos(ry)).

Signs are not enough on every robot: on a *cuspidal* one (the generic 3-RPR) two
assembly modes can share every sign, and a Newton solve from the reference may land on the
other one. :func:`solve_inverse` and :func:`solve_forward` are the fast path, deciding the
working mode by signs only; the public :func:`kinematics.forward_kinematics` and
:func:`kinematics.inverse_kinematics` (:mod:`kinematics.motion.modes`) confirm the robot's
mode by continuation along the straight path.

Every result says what it is (converged, in working mode, within limits, why not);
nothing is returned silently wrong.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import KinematicsError
from ..kernels import layout as kn

CONTINUATION_STEPS = (2, 4, 8, 16, 32, 64)
"""Numbers of sub-steps tried, in turn, when a direct solve fails."""


@dataclass(frozen=True)
class WorkingMode:
    """The working-mode signature of a robot and what each entry means."""

    signature: np.ndarray
    """Reference signs, (n_sig,): det A, det B, then each leg block (0: not defined)."""
    labels: tuple[str, ...]
    """What each entry is the sign of."""

    def describe(self) -> str:
        """One line per defined entry."""
        return "\n".join(
            f"  {label}: {int(s):+d}" for label, s in zip(self.labels, self.signature, strict=True) if s
        )


@dataclass(frozen=True)
class Solution:
    """Outcome of an inverse or forward kinematics solve, or of :func:`check_configuration`."""

    converged: bool
    """True when ||F(x)||_2 <= tol and no link constraint is met at a false (half-turn) root."""
    x: np.ndarray
    """The configuration reached, every variable of X, (n_x,) [length unit, rad]."""
    residual: float
    """||F(x)||_2 [length unit]."""
    in_working_mode: bool
    """x is in the robot's mode (False when not converged). From
    :func:`kinematics.forward_kinematics` / :func:`kinematics.inverse_kinematics` (default
    ``mode_check="continuation"``): x is the solution reached from the reference by
    continuation along the straight actuator (resp. operational) path without meeting a
    singularity (path-dependent on a cuspidal robot). From :func:`solve_forward`, :func:`solve_inverse`,
    :func:`check_configuration` or ``mode_check="signs"``: only that the signature at x
    equals the reference's, which another assembly mode of a cuspidal robot can share."""
    limits_ok: bool
    """Every joint limit holds (False when not converged)."""
    limit: str | None
    """The first violated limit, with the offending value, or None."""
    iterations: int
    """Newton iterations of the last solve."""
    message: str
    """What happened, in words."""
    sigma: dict[str, float]
    """Scaled r-th singular values of N, A, B (nan when not converged)."""
    signature: np.ndarray
    """Working-mode signature at x, (n_sig,)."""
    status: int
    """Status bits of the kernels (0: valid; see kinematics.kernels.S_*)."""
    continuation_steps: int = 1
    """Number of sub-steps the target was reached in (1: direct solve)."""
    indices: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    labels: tuple[str, ...] = field(default=(), repr=False)
    """Label of every variable of X ("leg1_p.z", "platform.x"), in X order."""

    def named(self, kind: str | None = None) -> dict[str, float]:
        """The configuration by label: every variable, or only ``kind`` ("active", "passive", "operational")."""
        if kind is None:
            idx = range(len(self.x))
        elif kind in self.indices:
            idx = self.indices[kind]
        else:
            raise KinematicsError(f"unknown kind {kind!r}; accepted: None, {', '.join(sorted(self.indices))}")
        return {self.labels[int(i)]: float(self.x[int(i)]) for i in idx}

    @property
    def ok(self) -> bool:
        """Converged, in the robot's mode (see ``in_working_mode``) and within the joint limits."""
        return self.converged and self.in_working_mode and self.limits_ok

    @property
    def singular(self) -> bool:
        """A measure is below its threshold."""
        return bool(self.status & kn.S_SINGULAR)

    @property
    def q_a(self) -> np.ndarray:
        """Active joint values, (n_a,)."""
        return self.x[self.indices["active"]]

    @property
    def q_p(self) -> np.ndarray:
        """Passive joint values, (n_p,)."""
        return self.x[self.indices["passive"]]

    @property
    def x_op(self) -> np.ndarray:
        """Operational coordinates, (n_op,)."""
        return self.x[self.indices["operational"]]


def working_mode(robot) -> WorkingMode:
    """The robot's working-mode signature at its assembled reference."""
    k = robot.kernels
    return WorkingMode(k.ref_signature.copy(), k.signature_labels)


def _vector(values, n: int, what: str, names: list[str]) -> np.ndarray:
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.shape != (n,):
        raise KinematicsError(
            f"{what} must have {n} values ({', '.join(names)}), got {v.size}: {np.asarray(values)!r}"
        )
    if not np.all(np.isfinite(v)):
        raise KinematicsError(f"{what} must be finite, got {v!r}")
    return np.ascontiguousarray(v)


def target_vector(robot, values, idx, what: str) -> np.ndarray:
    """The values of the variables ``idx``: an array in that order, or a mapping by label or unique component name."""
    labels = _labels(robot, idx)
    if not isinstance(values, Mapping):
        return _vector(values, len(idx), what, labels)
    short = {}
    for label in labels:
        short.setdefault(label.rsplit(".", 1)[-1], []).append(label)
    out = {}
    for key, v in values.items():
        label = key if key in labels else (short[key][0] if len(short.get(key, [])) == 1 else None)
        if label is None:
            raise KinematicsError(f"{what}: {key!r} is not one of {', '.join(labels)} (or their unique short "
                                  f"names {', '.join(k for k, ls in short.items() if len(ls) == 1)})")
        if label in out:
            raise KinematicsError(f"{what}: {label} is given twice")
        out[label] = v
    missing = [label for label in labels if label not in out]
    if missing:
        raise KinematicsError(f"{what}: missing {', '.join(missing)}; give every one of {', '.join(labels)}")
    return _vector([out[label] for label in labels], len(idx), what, labels)


def _guess(robot, guess) -> np.ndarray:
    k = robot.kernels
    if guess is None:
        return k.x_ref.copy()
    if isinstance(guess, Solution):
        guess = guess.x
    return _vector(guess, k.n_x, "guess", [v.name for v in robot.model.variables])


def _labels(robot, idx) -> list[str]:
    return [robot.model.variables[int(i)].label for i in idx]


def _worst_equations(robot, x: np.ndarray, n: int = 3) -> str:
    r = robot.kernels.residual(x)
    worst = np.argsort(-np.abs(r))[:n]
    eqs = robot.model.rows
    return ", ".join(f"F[{i}] ({eqs[i].constraint}.{eqs[i].component}) = {r[i]:.3g}" for i in worst)


def _solution(robot, x: np.ndarray, info: np.ndarray, status: int, what: str,
              params: np.ndarray, steps: int = 1) -> Solution:
    k = robot.kernels
    converged = bool(info[kn.I_CONVERGED])
    in_mode = converged and bool(info[kn.I_IN_MODE])
    limits_ok = converged and bool(info[kn.I_LIMITS_OK])
    code = int(info[kn.I_LIMIT])
    limit = k.limit_text(x, code) if converged and code >= 0 else None
    sig = info[kn.I_SIGNATURE: kn.I_SIGNATURE + len(k.ref_signature)].astype(np.int64)
    sigma = {"N": float(info[kn.I_SIGMA_N]), "A": float(info[kn.I_SIGMA_A]), "B": float(info[kn.I_SIGMA_B])}
    res = float(info[kn.I_RESIDUAL])
    tol = float(params[kn.P_TOL])
    parts = []
    weld = int(info[kn.I_FALSE_ROOT])
    if weld >= 0:
        parts.append(
            f"{what} reached a false root: link constraint {k.weld_labels[weld]} is met by a "
            f"half-turn, not a weld (||F|| = {res:.2g} but the frames are not coincident); start "
            f"from a closer guess"
        )
    elif not converged:
        parts.append(
            f"{what} did not converge: ||F|| = {res:.3g} > {tol:g} after "
            f"{int(info[kn.I_ITERATIONS])} Newton iterations (and continuation in up to "
            f"{CONTINUATION_STEPS[-1]} steps) from the guess. Largest residuals: "
            f"{_worst_equations(robot, x)}"
        )
    else:
        if not in_mode:
            e = int(info[kn.I_MODE_ENTRY])
            parts.append(
                f"the solution is outside the working mode: {k.signature_labels[e]} is "
                f"{int(sig[e]):+d}, {int(k.ref_signature[e]):+d} at the reference"
            )
        if limit is not None:
            parts.append(f"joint limit violated: {limit}")
        if status & kn.S_SINGULAR:
            th = {"N": params[kn.P_TH_N], "A": params[kn.P_TH_A], "B": params[kn.P_TH_B]}
            bad = [m for m, s in sigma.items() if s < th[m]]
            parts.append(f"near-singular ({', '.join(f'sigma_{m} = {sigma[m]:.3g}' for m in bad)})")
    message = "; ".join(parts) if parts else f"ok ({what} converged, ||F|| = {res:.2g})"
    if steps > 1:
        message += f" [reached by continuation in {steps} steps]"
    return Solution(
        converged=converged, x=x, residual=res, in_working_mode=in_mode, limits_ok=limits_ok,
        limit=limit, iterations=int(info[kn.I_ITERATIONS]), message=message, sigma=sigma,
        signature=sig, status=int(status), continuation_steps=steps,
        indices={"active": k.active, "passive": k.passive, "operational": k.operational},
        labels=tuple(v.label for v in robot.model.variables),
    )


def _solve(robot, kernel, target: np.ndarray, target_idx: np.ndarray, guess: np.ndarray,
           params: np.ndarray, continuation: bool) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Direct solve from ``guess``; on failure (or a mode change) continuation in sub-steps.

    Returns (x, info, status, steps). A continuation that converges is preferred to the
    direct result; among those, the first that stays in the working mode.
    """
    k = robot.kernels
    x, info = k.new_outputs()
    status = int(kernel(target, guess, params, x, info))
    bad = kn.S_NOT_CONVERGED | kn.S_WRONG_MODE
    start = guess[target_idx]
    if not (status & bad) or not continuation or np.array_equal(start, target):
        return x, info, status, 1
    result = (x, info, status, 1)
    for steps in CONTINUATION_STEPS:
        xc = guess.copy()
        xs, infos = k.new_outputs()
        st = 0
        for i in range(1, steps + 1):
            st = int(kernel(start + (target - start) * (i / steps), xc, params, xs, infos))
            if st & kn.S_NOT_CONVERGED:
                break
            xc = xs.copy()
        if st & kn.S_NOT_CONVERGED:
            continue
        if result[2] & kn.S_NOT_CONVERGED:
            result = (xs, infos, st, steps)
        if not (st & kn.S_WRONG_MODE):
            return xs, infos, st, steps
    return result


def solve_inverse(
    robot,
    x_op,
    guess=None,
    *,
    tol: float = kn.DEFAULT_TOL,
    max_iter: int = kn.DEFAULT_MAX_ITER,
    thresholds: dict[str, float] | None = None,
    check_limits: bool = True,
    continuation: bool = True,
) -> Solution:
    """Joint values (q_a and q_p, all of X) placing the platform at ``x_op``, by Newton from ``guess``.

    The fast path: the working mode is decided by signs (see ``Solution.in_working_mode``);
    :func:`kinematics.inverse_kinematics` confirms it by continuation.

    Args:
        robot: a :class:`~kinematics.robot.Robot`.
        x_op: operational coordinates [length unit, rad]: a mapping by label
            (``{"platform.x": ..., ...}``, or the unique short names ``{"x": ...}``), or an
            array (n_op,) in the order of ``robot.model.operational`` (the order of X, not
            necessarily the robot file's).
        guess: starting configuration (n_x,) or a previous :class:`Solution`; default
            the working-mode reference.
        tol: tolerance on ||F||_2 [length unit].
        max_iter: Newton iterations per solve.
        thresholds: singularity thresholds {"N", "A", "B"} (default
            kinematics.analysis.singularity.DEFAULT_THRESHOLD); only reported.
        check_limits: check joint limits.
        continuation: when the direct solve fails, approach ``x_op`` in sub-steps.
    """
    k = robot.kernels
    target = target_vector(robot, x_op, k.operational, "x_op")
    params = k.params(tol=tol, max_iter=max_iter, thresholds=thresholds, check_limits=check_limits)
    x, info, status, steps = _solve(robot, k.ik, target, k.operational, _guess(robot, guess), params,
                                    continuation)
    return _solution(robot, x, info, status, "inverse kinematics", params, steps)


def solve_forward(
    robot,
    q_a,
    guess=None,
    *,
    tol: float = kn.DEFAULT_TOL,
    max_iter: int = kn.DEFAULT_MAX_ITER,
    thresholds: dict[str, float] | None = None,
    check_limits: bool = True,
    continuation: bool = True,
) -> Solution:
    """Platform pose (X_op) and passive joints for actuator values ``q_a``, by Newton from ``guess``.

    Arguments as in :func:`solve_inverse`, with ``q_a`` a mapping by label or an
    array (n_a,) in the order of ``robot.model.active``. Forward kinematics has several
    assembly modes; the one returned is the one Newton reaches from ``guess`` (default: the
    reference), and ``in_working_mode`` only says that its signs are the reference's:
    :func:`kinematics.forward_kinematics` says whether it is the robot's mode.
    """
    k = robot.kernels
    target = target_vector(robot, q_a, k.active, "q_a")
    params = k.params(tol=tol, max_iter=max_iter, thresholds=thresholds, check_limits=check_limits)
    x, info, status, steps = _solve(robot, k.fk, target, k.active, _guess(robot, guess), params,
                                    continuation)
    return _solution(robot, x, info, status, "forward kinematics", params, steps)


def check_configuration(
    robot,
    x,
    *,
    tol: float = kn.DEFAULT_TOL,
    thresholds: dict[str, float] | None = None,
    check_limits: bool = True,
) -> Solution:
    """Residual, working-mode signs, joint limits and singularity measures at a configuration ``x`` (n_x,).

    ``in_working_mode`` is decided by signs only (see :class:`Solution`).
    """
    k = robot.kernels
    xv = _vector(x, k.n_x, "x", [v.name for v in robot.model.variables])
    _, info = k.new_outputs()
    params = k.params(tol=tol, thresholds=thresholds, check_limits=check_limits)
    status = int(k.measure(xv, params, info))
    return _solution(robot, xv, info, status, "configuration check", params)
