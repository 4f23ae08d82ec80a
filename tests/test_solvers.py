"""Inverse and forward kinematics, working mode, joint limits and the velocity model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinematics import (
    ConstraintKind,
    KinematicsError,
    check_configuration,
    euler_xyz_to_matrix,
    forward_kinematics,
    forward_velocity,
    inverse_kinematics,
    inverse_velocity,
    passive_velocity,
    working_mode,
)


def _poses(robot, n: int, seed: int, spread: float) -> np.ndarray:
    """Seeded random operational coordinates around the reference (spread in scaled units)."""
    k = robot.kernels
    rng = np.random.default_rng(seed)
    cs = k.col_scale[k.operational]
    return k.x_ref[k.operational] + rng.uniform(-spread, spread, size=(n, cs.size)) * cs


@pytest.mark.parametrize("name", ["3sps-paper", "6ups", "delta", "3rpr"])
def test_inverse_kinematics_solutions_satisfy_the_closure_equations(robots, name):
    """IK at seeded random poses converges with ||F||_2 <= 1e-10, in the working mode and within limits."""
    r = robots(name)
    for x_op in _poses(r, 20, seed=10, spread=0.08):
        sol = inverse_kinematics(r, x_op)
        assert sol.ok, sol.message
        assert np.linalg.norm(r.model.f_numeric(sol.x)) <= 1e-10
        np.testing.assert_array_equal(sol.x_op, x_op)
        assert sol.message.startswith("ok")


@pytest.mark.parametrize("name", ["3sps-paper", "6ups", "3rpr"])
def test_forward_of_inverse_is_the_identity(robots, name):
    """FK of the actuator values found by IK, started from the reference, returns the same pose."""
    r = robots(name)
    L = r.mechanism.length_scale()
    for x_op in _poses(r, 10, seed=11, spread=0.08):
        ik = inverse_kinematics(r, x_op)
        fk = forward_kinematics(r, ik.q_a)
        assert fk.ok, fk.message
        assert np.linalg.norm(r.model.f_numeric(fk.x)) <= 1e-10
        np.testing.assert_allclose(fk.x_op, x_op, atol=1e-9 * L)
        np.testing.assert_allclose(fk.x, ik.x, atol=1e-8 * L)


def test_gough_stewart_inverse_kinematics_equals_closed_form(robots):
    """6-UPS leg lengths from IK equal ||p + R b_i - a_i|| at seeded random poses (1e-10)."""
    r = robots("6ups")
    mech = r.mechanism
    legs = []
    for c in mech.constraints:
        assert c.kind is ConstraintKind.POINT and c.second == "platform" and c.a == (0.0, 0.0, 0.0)
        leg_u = mech.link(mech.link(c.first).father)
        legs.append((np.array(leg_u.placement.translation), np.array(c.b), r.model.variable(f"{c.first}.z").index))
    ix = {c: r.model.variable(f"platform.{c}").index for c in ("rx", "ry", "rz", "x", "y", "z")}
    for x_op in _poses(r, 25, seed=13, spread=0.1):
        sol = inverse_kinematics(r, x_op)
        assert sol.ok, sol.message
        R = euler_xyz_to_matrix(sol.x[ix["rx"]], sol.x[ix["ry"]], sol.x[ix["rz"]])
        p = np.array([sol.x[ix["x"]], sol.x[ix["y"]], sol.x[ix["z"]]])
        for a, b, i in legs:
            assert abs(sol.x[i] - np.linalg.norm(p + R @ b - a)) <= 1e-10


def test_delta_inverse_kinematics_equals_closed_form(robots):
    """Delta arm angles from IK are roots of its closed form A cos t + B sin t = C at seeded poses."""
    r = robots("delta")
    m, mech = r.model, r.mechanism
    bar = None
    legs = []
    for arm in ("leg1", "leg2", "leg3"):
        cs = [c for c in mech.constraints if c.first.startswith(f"{arm}_bar")]
        assert len(cs) == 2 and all(c.second == "platform" for c in cs)
        bar = np.linalg.norm(cs[0].a)
        legs.append((arm, cs, m.variable(f"{arm}_arm.rz").index))
    for x_op in _poses(r, 15, seed=14, spread=0.1):
        sol = inverse_kinematics(r, x_op)
        assert sol.ok, sol.message
        p = np.array(x_op)
        for arm, cs, i in legs:
            # elbow centre (midpoint of the two bar joints) is affine in (cos t, sin t)
            def elbow(t, arm=arm, i=i, sol=sol):
                x = sol.x.copy()
                x[i] = t
                T = m.transforms_numeric(x)
                return 0.5 * (T[f"{arm}_bar1"][:3, 3] + T[f"{arm}_bar2"][:3, 3])

            c0, c90, c180 = elbow(0.0), elbow(math.pi / 2), elbow(math.pi)
            centre = 0.5 * (c0 + c180)
            e1, e2 = c0 - centre, c90 - centre
            target = p + 0.5 * (np.array(cs[0].b) + np.array(cs[1].b))
            d = centre - target
            A, B = 2 * d @ e1, 2 * d @ e2
            C = bar**2 - d @ d - e1 @ e1
            base = math.atan2(B, A)
            spread = math.acos(C / math.hypot(A, B))
            roots = [base + spread, base - spread]
            t = sol.x[i]
            assert min(abs(math.remainder(t - root, 2 * math.pi)) for root in roots) <= 1e-9


def test_unreachable_target_is_reported_not_solved(robots):
    """IK of a Delta platform far out of reach returns converged=False with a message saying so."""
    r = robots("delta")
    x_op = r.kernels.x_ref[r.kernels.operational] + np.array([0.0, 0.0, -2.0])
    sol = inverse_kinematics(r, x_op)
    assert not sol.converged and not sol.ok
    assert sol.residual > 1e-10
    assert "did not converge" in sol.message and "out of reach" in sol.message


def test_joint_limit_violations_are_named(robots):
    """A pose beyond a stroke, and one beyond a cone, are solved but reported with the limit's name and value."""
    r = robots("3sps-paper")
    far = inverse_kinematics(r, [14.43, 25.0, 150.0])
    assert far.converged and far.in_working_mode and not far.limits_ok and not far.ok
    assert far.limit.startswith("stroke of leg") and "[10, 90]" in far.limit
    assert "joint limit violated: stroke of leg" in far.message
    tilted = inverse_kinematics(r, [60.0, 60.0, 5.0])
    assert tilted.converged and not tilted.limits_ok
    assert "cone of S joint" in tilted.limit and "75 deg" in tilted.limit
    free = inverse_kinematics(r, [14.43, 25.0, 150.0], check_limits=False)
    assert free.ok


def test_other_assembly_mode_is_flagged_not_returned_silently(robots):
    """FK started from the mirror image of the platform (below the base) is flagged outside the working mode."""
    r = robots("3sps-paper")
    k = r.kernels
    x = k.x_ref.copy()
    x[r.model.variable("platform.z").index] *= -1
    for leg in ("leg1_s", "leg2_s", "leg3_s"):
        x[r.model.variable(f"{leg}.rx").index] = math.pi - x[r.model.variable(f"{leg}.rx").index]
    mirrored = forward_kinematics(r, k.x_ref[k.active], guess=x)
    assert mirrored.converged and mirrored.x_op[2] < 0
    assert not mirrored.in_working_mode and not mirrored.ok
    assert "outside the working mode" in mirrored.message
    assert check_configuration(r, x).in_working_mode is False
    assert working_mode(r).signature.tolist() == check_configuration(r, k.x_ref).signature.tolist()


def test_bad_inputs_raise_with_the_expected_shape(robots):
    """Wrong-sized inputs raise KinematicsError naming the expected variables."""
    r = robots("3sps-paper")
    with pytest.raises(KinematicsError, match=r"x_op must have 3 values \(platform.x, platform.y, platform.z\)"):
        inverse_kinematics(r, [1.0, 2.0])
    with pytest.raises(KinematicsError, match="q_a must have 3 values"):
        forward_kinematics(r, [1.0])
    with pytest.raises(KinematicsError, match="must be finite"):
        inverse_kinematics(r, [1.0, math.nan, 3.0])


@pytest.mark.parametrize("name", ["3sps-paper", "6ups"])
def test_velocity_model_matches_finite_differences_of_the_solvers(robots, name):
    """Inverse (eq. 13 then 11) and forward velocities equal central differences of IK and FK (rtol 1e-6)."""
    r = robots(name)
    k = r.kernels
    L = r.mechanism.length_scale()
    rng = np.random.default_rng(15)
    for x_op in _poses(r, 3, seed=16, spread=0.05):
        sol = inverse_kinematics(r, x_op)
        direction = rng.normal(size=x_op.size) * k.col_scale[k.operational]
        h = 1e-5
        dx = (inverse_kinematics(r, x_op + h * direction, sol).x
              - inverse_kinematics(r, x_op - h * direction, sol).x) / (2 * h)
        v = inverse_velocity(r, sol.x, direction)
        assert v.exact and v.residual <= 1e-9 * L
        np.testing.assert_allclose(v.x_dot, dx, rtol=1e-6, atol=1e-6 * np.abs(dx).max())
        qdir = rng.normal(size=len(k.active)) * k.col_scale[k.active]
        dq = (forward_kinematics(r, sol.q_a + h * qdir, sol).x
              - forward_kinematics(r, sol.q_a - h * qdir, sol).x) / (2 * h)
        w = forward_velocity(r, sol.x, qdir)
        assert w.exact
        np.testing.assert_allclose(w.x_dot, dq, rtol=1e-6, atol=1e-6 * np.abs(dq).max())
        qp, res = passive_velocity(r, sol.x, v.q_a_dot, direction)
        assert res <= 1e-9
        np.testing.assert_allclose(qp, v.q_p_dot, atol=1e-9 * np.abs(v.q_p_dot).max())


def test_velocity_at_a_singularity_is_least_squares_with_residual(robots):
    """At a type II singularity (3-SPS platform in the base plane) forward velocity is inexact and says so."""
    r = robots("3sps-paper")
    sol = inverse_kinematics(r, [20.0, 20.0, 0.0], check_limits=False)
    assert sol.converged and sol.sigma["A"] < 1e-9
    w = forward_velocity(r, sol.x, [1.0, 0.0, 0.0])
    assert not w.exact and "least squares" in w.method


def test_inverse_kinematics_takes_a_labelled_target_in_any_order(robots):
    """A dict by label, or by unique short name, in any order, gives the solution of the array in X order."""
    from kinematics import inverse_kinematics

    r = robots("6ups")
    labels = [r.model.variables[i].label for i in r.model.operational]
    x_op = np.array([0.05, -0.03, 0.1, 0.02, -0.01, 0.62])
    by_array = inverse_kinematics(r, x_op)
    by_label = inverse_kinematics(r, dict(reversed(list(zip(labels, x_op, strict=True)))))
    by_short = inverse_kinematics(r, {label.rsplit(".", 1)[-1]: v for label, v in zip(labels, x_op, strict=True)})
    for s in (by_label, by_short):
        assert s.ok
        np.testing.assert_allclose(s.x, by_array.x, atol=1e-14)
    named = by_label.named("operational")
    assert list(named) == labels and named == pytest.approx(dict(zip(labels, x_op, strict=True)))
    assert set(by_label.named()) == {v.label for v in r.model.variables}
    active = by_label.named("active")
    fk = r.forward_kinematics(active)
    np.testing.assert_allclose(fk.x_op, x_op, atol=1e-9)


@pytest.mark.parametrize(("target", "match"), [
    ({"x": 1.0}, r"x_op: missing platform\.y, platform\.z; give every one of platform\.x, platform\.y, platform\.z"),
    ({"x": 1.0, "y": 2.0, "w": 3.0}, r"x_op: 'w' is not one of platform\.x, platform\.y, platform\.z"),
    ({"x": 1.0, "platform.x": 1.0, "y": 2.0, "z": 3.0}, r"x_op: platform\.x is given twice"),
])
def test_a_bad_labelled_target_names_what_is_wrong(robots, target, match):
    """Missing, unknown or repeated names are errors listing the accepted labels (never a bare TypeError)."""
    with pytest.raises(KinematicsError, match=match):
        robots("3sps-paper").inverse_kinematics(target)


def test_named_refuses_an_unknown_kind(robots):
    """named("legs") is an error listing the kinds."""
    s = robots("3sps-paper").inverse_kinematics({"x": 20, "y": 20, "z": 30})
    with pytest.raises(KinematicsError, match=r"unknown kind 'legs'; accepted: None, active, operational, passive"):
        s.named("legs")
