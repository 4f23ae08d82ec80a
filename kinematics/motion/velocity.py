"""Velocity model (paper eq. 11 and 13): actuator, platform and passive joint rates.

At an assembled configuration, eq. (11) ``M q_a' + N q_p' + K X_op' = 0`` is multiplied
by O^T (O^T N = 0, eq. 12) to give eq. (13) ``B q_a' + A X_op' = 0``. Then

- inverse velocity: ``q_a' = -B^-1 A X_op'`` (B invertible);
- forward velocity: ``X_op' = -A^-1 B q_a'`` (A invertible);
- passive rates: ``N q_p' = -(M q_a' + K X_op')``, solved in the least-squares sense
  (exactly when N has full column rank and the right-hand side is consistent).

Everything is computed on the unit-consistent scale of the singularity measures
(``D_r E_k D_c``, :mod:`kinematics.kernels`) and converted back. Where B (or A) is not
square or not invertible the rates are least-squares solutions and ``exact`` is False;
``residual`` always reports ``||E_k X'||_2``, zero for a true motion.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..exceptions import KinematicsError

INVERTIBLE_RTOL = 1e-12
"""A square B (or A) counts as invertible when sigma_min > INVERTIBLE_RTOL * max(1, sigma_max)."""


@dataclass(frozen=True)
class Velocities:
    """Rates of every variable of X at one configuration."""

    x_dot: np.ndarray
    """dX/dt, (n_x,) [length unit / time, rad / time]; idle variables get 0."""
    residual: float
    """||E_k x_dot||_2: 0 for rates compatible with the closure equations."""
    exact: bool
    """True when eq. (13) was solved with an invertible B (inverse) or A (forward) and
    eq. (11) exactly for q_p'."""
    method: str
    """How the rates were obtained, in words."""
    indices: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def q_a_dot(self) -> np.ndarray:
        """Actuator rates, (n_a,)."""
        return self.x_dot[self.indices["active"]]

    @property
    def q_p_dot(self) -> np.ndarray:
        """Passive joint rates, (n_p,)."""
        return self.x_dot[self.indices["passive"]]

    @property
    def x_op_dot(self) -> np.ndarray:
        """Operational rates, (n_op,)."""
        return self.x_dot[self.indices["operational"]]


def _vec(v, n: int, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (n,):
        raise KinematicsError(f"{what} must have {n} values, got {a.size}: {np.asarray(v)!r}")
    return a


def _solve(X: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, bool, str]:
    """X y = rhs: exact solve where X is square and invertible, else least squares."""
    if X.shape[0] == X.shape[1] and X.size:
        s = np.linalg.svd(X, compute_uv=False)
        if s[-1] > INVERTIBLE_RTOL * max(1.0, s[0]):
            return np.linalg.solve(X, rhs), True, "solved"
        why = f"singular (sigma_min = {s[-1]:.3g})"
    else:
        why = f"not square ({X.shape[0]}x{X.shape[1]})"
    y = np.linalg.lstsq(X, rhs, rcond=None)[0] if X.size else np.zeros(X.shape[1])
    return y, False, f"least squares, matrix {why}"


def _finish(robot, x: np.ndarray, Es: np.ndarray, ya: np.ndarray, yop: np.ndarray, exact: bool,
            method: str) -> Velocities:
    k = robot.kernels
    Ms, Ns, Ks = Es[:, k.active], Es[:, k.passive], Es[:, k.operational]
    rhs = -(Ms @ ya + Ks @ yop)
    yp = np.linalg.lstsq(Ns, rhs, rcond=None)[0] if Ns.size else np.zeros(len(k.passive))
    res_p = float(np.linalg.norm(Ns @ yp - rhs))
    y = np.zeros(k.n_x)
    y[k.active], y[k.passive], y[k.operational] = ya, yp, yop
    x_dot = y * k.col_scale
    residual = float(np.linalg.norm(k.jacobian(x) @ x_dot))
    scale = max(1.0, float(np.linalg.norm(Es, 2)) * float(np.linalg.norm(y)))
    exact = exact and res_p <= 1e-9 * scale
    return Velocities(
        x_dot, residual, exact, f"{method}; eq. (11) for q_p' (residual {res_p:.2g})",
        {"active": k.active, "passive": k.passive, "operational": k.operational},
    )


def inverse_velocity(robot, x, x_op_dot) -> Velocities:
    """Rates of every joint for platform rates ``x_op_dot`` (n_op,) at configuration ``x`` (n_x,).

    ``q_a' = -B^-1 A X_op'`` (eq. 13), then q_p' from eq. (11).
    """
    k = robot.kernels
    xv = _vec(x, k.n_x, "x")
    Es, _, A, B, _ = k.eliminated(xv)
    yop = _vec(x_op_dot, len(k.operational), "x_op_dot") / k.col_scale[k.operational]
    ya, exact, how = _solve(B, -A @ yop)
    return _finish(robot, xv, Es, ya, yop, exact, f"q_a' from B q_a' = -A X_op' ({how})")


def forward_velocity(robot, x, q_a_dot) -> Velocities:
    """Rates of the platform and passive joints for actuator rates ``q_a_dot`` (n_a,) at ``x``.

    ``X_op' = -A^-1 B q_a'`` (eq. 13), then q_p' from eq. (11).
    """
    k = robot.kernels
    xv = _vec(x, k.n_x, "x")
    Es, _, A, B, _ = k.eliminated(xv)
    ya = _vec(q_a_dot, len(k.active), "q_a_dot") / k.col_scale[k.active]
    yop, exact, how = _solve(A, -B @ ya)
    return _finish(robot, xv, Es, ya, yop, exact, f"X_op' from A X_op' = -B q_a' ({how})")


def passive_velocity(robot, x, q_a_dot, x_op_dot) -> tuple[np.ndarray, float]:
    """Passive rates (n_p,) from eq. (11) for given actuator and platform rates, and ||residual||.

    The residual is that of the scaled eq. (11); it is 0 when the given rates satisfy
    eq. (13).
    """
    k = robot.kernels
    xv = _vec(x, k.n_x, "x")
    Es, _, _, _, _ = k.eliminated(xv)
    ya = _vec(q_a_dot, len(k.active), "q_a_dot") / k.col_scale[k.active]
    yop = _vec(x_op_dot, len(k.operational), "x_op_dot") / k.col_scale[k.operational]
    Ns = Es[:, k.passive]
    rhs = -(Es[:, k.active] @ ya + Es[:, k.operational] @ yop)
    yp = np.linalg.lstsq(Ns, rhs, rcond=None)[0] if Ns.size else np.zeros(len(k.passive))
    return yp * k.col_scale[k.passive], float(np.linalg.norm(Ns @ yp - rhs))
