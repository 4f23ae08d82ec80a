"""Tests of the compiled chain walk (kinematics.kernels.chain)."""

import numpy as np
import pytest

from kinematics import Chain, Robot, attached_poses, library_names


@pytest.mark.parametrize("name", library_names())
def test_link_poses_equal_the_symbolic_transforms(name):
    """Every link pose from the compiled chain equals the symbolic model's T_base_link at seeded random X (1e-12)."""
    robot = Robot.load(name)
    m = robot.model
    chain = Chain(m)
    rng = np.random.default_rng(11)
    for _ in range(5):
        x = rng.uniform(-1.5, 1.5, m.n_variables)
        T = chain.poses(x)
        for link, T_ref in m.transforms_numeric(x).items():
            np.testing.assert_allclose(T[chain.index[link]], T_ref, atol=1e-12)


def test_attached_poses_compose_world_base_scale_link_and_local():
    """attached_poses returns T_world_base @ S(scale) @ T_base_link @ T_link_frame for every frame."""
    robot = Robot.load("6ups")
    chain = Chain(robot.model)
    rng = np.random.default_rng(2)
    x = robot.analysis.x + rng.normal(scale=0.01, size=robot.model.n_variables)
    T_links = chain.poses(x)
    T_wb = np.eye(4)
    T_wb[:3, 3] = [1.0, -2.0, 0.5]
    links = np.array([1, 3, len(chain.names) - 1], dtype=np.int64)
    local = np.tile(np.eye(4), (3, 1, 1))
    local[:, :3, 3] = rng.normal(size=(3, 3))
    out = np.empty((3, 4, 4))
    attached_poses(T_links, T_wb, 0.5, links, local, out)
    for f in range(3):
        expected = T_links[links[f]] @ local[f]
        expected[:3, 3] *= 0.5
        np.testing.assert_allclose(out[f], T_wb @ expected, atol=1e-12)
