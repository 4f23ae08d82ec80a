"""Tests of the elimination of passive variables (eq. 12-13) and of the singularity measures."""

import numpy as np
import pytest

from kinematics import Robot, eliminate, left_null_space, scaled_blocks


@pytest.mark.parametrize("method", ["svd", "gram-schmidt"])
def test_left_null_space_is_orthonormal_and_annihilates(method):
    """O is orthonormal, O^T N = 0 and has n_eq - rank N columns, for random rank-deficient N."""
    rng = np.random.default_rng(7)
    for rank in (0, 2, 5):
        N = rng.normal(size=(9, rank)) @ rng.normal(size=(rank, 6)) if rank else np.zeros((9, 6))
        O = left_null_space(N, method=method)
        assert O.shape == (9, 9 - rank)
        np.testing.assert_allclose(O.T @ O, np.eye(9 - rank), atol=1e-10)
        np.testing.assert_allclose(O.T @ N, 0, atol=1e-9)


def test_gram_schmidt_and_svd_span_the_same_space():
    """The paper's Gram-Schmidt and the SVD give the same left null space (same projector)."""
    N = np.random.default_rng(1).normal(size=(9, 6))
    O1, O2 = left_null_space(N), left_null_space(N, method="gram-schmidt")
    np.testing.assert_allclose(O1 @ O1.T, O2 @ O2.T, atol=1e-10)


def test_eq13_holds_along_a_velocity():
    """B qa' + A xop' = 0 for every velocity in the null space of E_k at the assembled 3-SPS."""
    r = Robot.load("3sps-paper")
    x = r.analysis.x
    L = r.mechanism.length_scale()
    M, N, K = scaled_blocks(r.model, r.model.jacobian_numeric(x), L)
    _, A, B = eliminate(M, N, K)
    Es = np.hstack([M, N, K])
    _, s, Vt = np.linalg.svd(Es)
    for v in Vt[9:]:  # the null space of the 9x12 scaled E_k restricted to non-idle columns
        qa, xop = v[:3], v[9:]
        np.testing.assert_allclose(B @ qa + A @ xop, 0, atol=1e-10)


def _sps_configuration(p):
    """X of the 3-SPS with its platform point at p, from the closed-form leg angles."""
    x = np.zeros(18)
    bases = np.array([[0, 0, 0], [0, 50, 0], [43.3, 25, 0]])
    for b, (irx, iry, iq) in zip(bases, [(0, 1, 3), (4, 5, 7), (8, 9, 11)], strict=True):
        d = p - b  # = q (sin ry, -sin rx cos ry, cos rx cos ry)
        x[iq] = np.linalg.norm(d)
        x[iry] = np.arcsin(d[0] / x[iq])
        x[irx] = np.arctan2(-d[1], d[2])
    x[15:18] = p
    return x


def test_platform_in_base_plane_is_type_ii_singular():
    """The 3-SPS with its platform point in the base plane (z = 0) has A (type II) singular, N and B regular."""
    r = Robot.load("3sps-paper")
    x = _sps_configuration(np.array([10.0, 20.0, 0.0]))
    assert np.max(np.abs(r.model.f_numeric(x))) < 1e-9
    rep = r.singularity_report(x)
    assert rep.measures["A"].singular and rep.measures["A"].sigma < 1e-12
    assert "type II" in rep.measures["A"].kind
    assert not rep.measures["B"].singular and not rep.measures["N"].singular
    assert rep.representation == ()


def test_measure_decreases_towards_the_base_plane():
    """sigma(A) of the 3-SPS decreases monotonically from z = 20 to z = 0, linearly near the base plane."""
    r = Robot.load("3sps-paper")
    sig = [r.singularity_report(_sps_configuration(np.array([10.0, 20.0, z]))).measures["A"].sigma
           for z in (20.0, 10.0, 5.0, 1.0, 0.1)]
    assert all(a > b for a, b in zip(sig, sig[1:], strict=False))
    assert sig[-1] / sig[-2] == pytest.approx(0.1, rel=0.01)


def test_spherical_gimbal_lock_is_a_representation_singularity():
    """A leg along its S joint's x axis is a gimbal lock: N's rank loss there is reported as representation-only."""
    r = Robot.load("3sps-paper")
    # platform point on the x axis of leg 1's base point: leg 1 horizontal along +x, ry = 90 deg
    x = _sps_configuration(np.array([30.0, 1e-14, 0.0]))
    x[0] = 0.0
    assert np.max(np.abs(r.model.f_numeric(x))) < 1e-9
    rep = r.singularity_report(x)
    assert [s.link for s in rep.representation] == ["leg1_s"]
    # N loses rank only through the Euler angles: with body angular velocities it is regular
    n = rep.measures["N"]
    assert n.below_threshold and n.representation_only and not n.singular
    # the platform point is in the base plane, so the mechanism itself is type II singular
    assert rep.measures["A"].singular and not rep.measures["A"].representation_only
