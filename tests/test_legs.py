"""Tests of the closed-form legs the IK starts from (kinematics.kernels.legs, routines.seed_legs)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import kinematics.kernels as kn
from kinematics import Robot, library_names
from kinematics.kernels.cache import LINKED_SUFFIX, guard_linked_cache
from kinematics.kernels.legs import leg_tables

LEGGED = {"3sps-paper": 3, "6ups": 6}
"""Library robots with closed-form legs (U-P or S-P from the base to a point of a link whose pose the
operational coordinates fix), and how many."""


def _legs(robot):
    st = robot.kernels.binding.structure
    return leg_tables(robot.model, tuple(st.operational), tuple(robot.model.idle))


@pytest.mark.parametrize("name", sorted(LEGGED))
def test_legs_are_found_with_their_variables(name):
    """The 3-SPS and 6-UPS legs are found; each row names the leg's joint angles and length, and the target."""
    robot = Robot.load(name)
    ints, floats = _legs(robot)
    assert len(ints) == LEGGED[name] and floats.shape == (len(ints), 16)
    labels = [v.label for v in robot.model.variables]
    mech = robot.mechanism
    for row in ints:
        joint = labels[row[1]].split(".")[0]
        slider = labels[row[3]].split(".")[0]
        assert (labels[row[1]], labels[row[2]], labels[row[3]]) == (f"{joint}.rx", f"{joint}.ry", f"{slider}.z")
        assert row[0] == len(mech.link(joint).joint.kind.components) and mech.link(slider).father == joint
        assert all(labels[i].startswith("platform.") for i in row[4:] if i >= 0)


def test_robots_without_such_legs_have_none():
    """Revolute chains, the Delta's parallelograms, the 3-UPU's and 3-RPS's legs give no closed-form leg."""
    for name in sorted(set(library_names()) - set(LEGGED)):
        ints, _ = _legs(Robot.load(name))
        assert len(ints) == 0, name


def _reachable(robot, rng, n):
    """n operational targets near the reference (every coordinate moved by up to 10 % of its scale)."""
    k = robot.kernels
    x_op = k.x_ref[k.operational]
    scale = k.col_scale[k.operational]
    return x_op + rng.uniform(-0.1, 0.1, size=(n, len(x_op))) * scale


@pytest.mark.parametrize("name", ["3sps-paper", "6ups"])
def test_seeded_ik_is_newtons_solution_found_without_iterating(name):
    """From the reference, the seeded IK returns Newton's own solution (1e-9 scaled) after 0 iterations, with the
    same status and measures; a wrong closed form would need Newton's iterations to repair it."""
    robot = Robot.load(name)
    k = robot.kernels
    rng = np.random.default_rng(5)
    seeded, plain = k.params(), k.params(seed_legs=False)
    for x_op in _reachable(robot, rng, 50):
        xs, info_s = k.new_outputs()
        xp, info_p = k.new_outputs()
        status_s = k.ik(x_op, k.x_ref, seeded, xs, info_s)
        status_p = k.ik(x_op, k.x_ref, plain, xp, info_p)
        assert info_p[kn.I_CONVERGED] == 1.0 and info_p[kn.I_ITERATIONS] > 0
        assert status_s == status_p
        assert info_s[kn.I_ITERATIONS] == 0, x_op
        np.testing.assert_allclose(xs / k.col_scale, xp / k.col_scale, atol=1e-9)
        np.testing.assert_allclose(info_s[kn.I_SIGMA_N:kn.I_DET_B + 1], info_p[kn.I_SIGMA_N:kn.I_DET_B + 1],
                                   atol=1e-9)


def test_the_seed_keeps_the_guess_branch_and_unwraps_its_angles():
    """A guess with a negative length, on the other Euler branch (cos ry < 0) and with angles turned by 2 pi
    gives the closed form on that branch: length < 0, cos ry < 0, every angle within pi of the guess."""
    robot = Robot.load("3sps-paper")
    k = robot.kernels
    labels = [v.label for v in robot.model.variables]
    i_len, i_rx, i_ry = labels.index("leg1_p.z"), labels.index("leg1_s.rx"), labels.index("leg1_s.ry")
    guess = k.x_ref.copy()
    guess[i_len] = -guess[i_len]
    guess[i_rx] += math.pi + 4 * math.pi
    guess[i_ry] = math.pi - guess[i_ry] - 2 * math.pi
    x, info = k.new_outputs()
    k.ik(k.x_ref[k.operational], guess, k.params(check_limits=False), x, info)
    assert info[kn.I_CONVERGED] == 1.0 and info[kn.I_ITERATIONS] == 0
    assert x[i_len] < 0 and math.cos(x[i_ry]) < 0
    assert abs(x[i_rx] - guess[i_rx]) < math.pi and abs(x[i_ry] - guess[i_ry]) < math.pi
    # the same leg axis as the reference: the point is reached through the other branch
    np.testing.assert_allclose(robot.model.f_numeric(x), 0.0, atol=1e-9)


def test_a_stale_cache_of_a_module_linking_the_routines_is_discarded(tmp_path):
    """numba files of a module next to a stamp of other shared sources are deleted and the stamp renewed; with
    the current stamp they are kept."""
    from numba.core.caching import FunctionCache

    module = tmp_path / "linked.py"
    module.write_text("def f():\n    return 1\n")
    namespace: dict = {}
    exec(compile(module.read_text(), str(module), "exec"), namespace)
    cache = Path(FunctionCache(namespace["f"]).cache_path)
    cache.mkdir(parents=True, exist_ok=True)
    stale = [cache / "linked.f-1.py311.nbi", cache / "linked.f-1.py311.1.nbc"]
    for f in stale:
        f.write_bytes(b"old code")
    (cache / f"linked{LINKED_SUFFIX}").write_text(json.dumps({"sources": "other"}))
    guard_linked_cache(namespace["f"])
    assert not any(f.exists() for f in stale)
    for f in stale:
        f.write_bytes(b"new code")
    guard_linked_cache(namespace["f"])
    assert all(f.exists() for f in stale)
