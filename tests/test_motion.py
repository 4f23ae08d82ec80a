"""Simulated motion: stops before singularities, working-mode changes, limits; parakin move."""

from __future__ import annotations

import json
import math

import numpy as np

from kinematics import DEFAULT_THRESHOLD, KINDS, check_configuration, forward_kinematics, simulate_motion
from planner.commands.cli import main as cli_main


def test_3sps_through_the_base_plane_stops_before_the_type_ii_singularity(robots):
    """Driving the 3-SPS platform point through z = 0 stops with z > 0 and reports matrix A, type II."""
    r = robots("3sps-paper")
    m = simulate_motion(r, [[20.0, 20.0, -10.0]], check_limits=False, samples=40)
    assert not m.completed
    assert m.stop.reason == "singularity" and m.stop.matrix == "A" and m.stop.kind == KINDS["A"]
    assert m.stop.detection == "threshold"
    assert np.all(m.x_op[:, 2] > 0) and m.x_op[-1, 2] < 0.1
    assert m.sigma[-1, 1] >= DEFAULT_THRESHOLD and m.stop.event_s > m.stop.s
    assert m.stop.event_s - m.stop.s <= 1e-6
    assert "type II" in m.stop.message and "sigma_A" in m.stop.message
    assert np.all(np.diff(m.history_s) > 0) and m.history_sigma.shape == (len(m.history_s), 3)


def test_sign_change_of_det_a_is_located_by_bisection(robots):
    """With zero thresholds the crossing is caught by the sign change of det A and stopped just above z = 0."""
    r = robots("3sps-paper")
    m = simulate_motion(r, [[20.0, 20.0, -10.0]], check_limits=False, samples=4,
                        thresholds={"N": 0.0, "A": 0.0, "B": 0.0})
    assert m.stop.reason == "singularity" and m.stop.matrix == "A"
    assert m.stop.detection == "sign change"
    assert 0 < m.x_op[-1, 2] < 1e-4
    assert np.all(m.signature == m.signature[0])


def test_motion_never_changes_working_mode_silently(robots):
    """Every returned state of a long motion has the start's working-mode signature and is assembled."""
    r = robots("3sps-paper")
    m = simulate_motion(r, [[20, 20, 30], [5, 35, 60], [30, 10, 25], [14, 25, 40]], samples=30)
    assert m.completed, m.stop.message
    assert np.all(m.signature == r.kernels.ref_signature)
    for x in m.x:
        assert np.linalg.norm(r.model.f_numeric(x)) <= 1e-10


def test_joint_limit_stops_the_motion_with_its_name(robots):
    """With limits on, the same descent stops first at a cone limit, named, and the last state is within limits."""
    r = robots("3sps-paper")
    m = simulate_motion(r, [[20.0, 20.0, -10.0]], samples=20)
    assert m.stop.reason == "joint_limit"
    assert m.stop.limit.startswith("cone of S joint") and "75 deg" in m.stop.limit
    assert check_configuration(r, m.x[-1]).limits_ok


def test_3rpr_stops_before_its_legs_become_concurrent(robots):
    """Turning the 3-RPR platform towards radial legs stops (matrix A) where the three leg lines nearly meet."""
    r = robots("3rpr")
    k = r.kernels
    x_op = k.x_ref[k.operational].copy()
    irz = list(k.operational).index(r.model.variable("platform.rz").index)
    target = x_op.copy()
    target[irz] = -0.3
    m = simulate_motion(r, [target], check_limits=False, samples=20)
    assert m.stop.reason == "singularity" and m.stop.matrix == "A" and m.stop.kind == KINDS["A"]
    mech = r.mechanism

    def concurrency(x):
        T = r.model.transforms_numeric(x)
        normals, offsets = [], []
        for c in mech.constraints:
            a = np.array(mech.link(mech.link(c.first).father).placement.translation[:2])
            p = (T["platform"] @ np.array([*c.b, 1.0]))[:2]
            u = (p - a) / np.linalg.norm(p - a)
            n = np.array([-u[1], u[0]])
            normals.append(n)
            offsets.append(n @ a)
        N, d = np.array(normals), np.array(offsets)
        c = np.linalg.lstsq(N, d, rcond=None)[0]
        return float(np.linalg.norm(N @ c - d))

    L = mech.length_scale()
    assert concurrency(m.x[-1]) < 1e-2 * concurrency(m.x[0])
    assert concurrency(m.x[-1]) < 5e-3 * L


def test_actuator_drive_completes_and_agrees_with_forward_kinematics(robots):
    """Driving the 3-SPS actuators to new lengths ends where forward kinematics puts the platform."""
    r = robots("3sps-paper")
    m = simulate_motion(r, [[45.0, 50.0, 55.0]], drive="actuators", samples=10)
    assert m.completed, m.stop.message
    np.testing.assert_allclose(m.q_a[-1], [45.0, 50.0, 55.0], atol=1e-12)
    fk = forward_kinematics(r, [45.0, 50.0, 55.0])
    np.testing.assert_allclose(m.x[-1], fk.x, atol=1e-8)


def test_path_as_a_function_of_time(robots):
    """A platform path given as f(t) on [0, duration] is followed at the requested sample times."""
    r = robots("3sps-paper")
    c = r.kernels.x_ref[r.kernels.operational]

    def circle(t):
        return c + np.array([5 * math.sin(math.pi * t), 5 * (1 - math.cos(math.pi * t)), 0.0])

    m = simulate_motion(r, circle, duration=2.0, samples=8)
    assert m.completed, m.stop.message
    np.testing.assert_allclose(m.t, np.linspace(0, 2, 9))
    for t, x_op in zip(m.t, m.x_op, strict=True):
        np.testing.assert_allclose(x_op, circle(t), atol=1e-12)


def test_unreachable_target_stops_where_the_workspace_ends(robots):
    """Driving the Delta platform far down stops as "unreachable" with an assembled last state."""
    r = robots("delta")
    k = r.kernels
    target = k.x_ref[k.operational] + np.array([0.0, 0.0, -1.0])
    m = simulate_motion(r, [target], check_limits=False, samples=10)
    assert m.stop.reason in ("unreachable", "singularity"), m.stop.message
    assert not m.completed
    assert np.linalg.norm(r.model.f_numeric(m.x[-1])) <= 1e-10


def test_move_command_writes_the_trajectory_atomically(tmp_path, capsys):
    """`parakin move` writes a JSON trajectory (no temporary left), prints the stop, and exits 1 when stopped."""
    out = tmp_path / "traj.json"
    rc = cli_main(["move", "3sps-paper", "--platform", "20,20,-10", "--steps", "10", "--no-limits",
                   "--out", str(out)])
    assert rc == 1
    data = json.loads(out.read_text())
    assert [p.name for p in tmp_path.iterdir()] == ["traj.json"]
    assert data["stop"]["reason"] == "singularity" and data["stop"]["matrix"] == "A"
    assert all(s["x_op"][2] > 0 for s in data["robots"][0]["steps"])
    assert data["waypoints"] == [[20.0, 20.0, -10.0]] and data["found"] is False
    printed = capsys.readouterr().out
    assert "STOPPED" in printed and "type II" in printed
    rc = cli_main(["move", "3sps-paper", "--actuators", "45,50,55", "--steps", "5"])
    assert rc == 0 and "COMPLETED" in capsys.readouterr().out


def test_move_command_rejects_malformed_waypoints(capsys):
    """A waypoint with the wrong number of values is an error naming the expected coordinates."""
    assert cli_main(["move", "3sps-paper", "--platform", "1,2"]) == 2
    assert "expected 3: platform.x, platform.y, platform.z" in capsys.readouterr().err
