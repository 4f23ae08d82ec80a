"""The rules that certify a motion between checked states: the sweep bound and the shapes' bounding radii."""

import math
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from planner import load_scene
from planner.geometry import derive_geometry
from planner.validity import sweep_bound

SCENES = Path(__file__).resolve().parent.parent / "scenes"


def _points_in(shape, rng, n=400):
    """Points of a shape in its frame: its rim, cap and corner points, and random ones inside."""
    k, s = shape.kind.value, shape.size
    if k == "box":
        corners = np.array(np.meshgrid(*[(-0.5, 0.5)] * 3)).reshape(3, -1).T * s
        return np.r_[corners, rng.uniform(-0.5, 0.5, (n, 3)) * s]
    a = rng.uniform(0, 2 * math.pi, n)
    if k == "cylinder":
        z = rng.choice([-0.5, 0.5], n) * s[1]
        return np.c_[s[0] * np.cos(a), s[0] * np.sin(a), z]
    u = rng.normal(size=(n, 3))
    u = s[0] * u / np.linalg.norm(u, axis=1)[:, None]
    if k == "capsule":
        u[:, 2] += np.sign(u[:, 2]) * 0.5 * s[1]
    return u


def test_bounding_radii_contain_every_shape_and_touch_it():
    """Each link shape of the shipped robots lies within its bounding radius of its centre, reached by some point."""
    rng = np.random.default_rng(0)
    for path in sorted(SCENES.glob("*.toml")):
        for sr in load_scene(path).robots:
            g = derive_geometry(sr)
            for ls, radius in zip(g.shapes, g.bounding_radii, strict=True):
                reach = np.linalg.norm(_points_in(ls.shape, rng), axis=1).max()
                assert reach <= radius * (1 + 1e-12) and reach >= radius * (1 - 1e-3), (ls.shape.name, reach, radius)


def test_sweep_bound_bounds_every_point_and_is_tight_for_a_turn():
    """No point of a shape moves farther than the bound between two random poses; a pure turn reaches it exactly."""
    rng = np.random.default_rng(1)
    sr = load_scene(SCENES / "tripod-cell.toml").robot("tripod_a")
    g = derive_geometry(sr)
    for _ in range(200):
        P0, P1 = np.tile(np.eye(4), (len(g.shapes), 1, 1)), np.tile(np.eye(4), (len(g.shapes), 1, 1))
        for P in (P0, P1):
            P[:, :3, :3] = Rotation.random(len(g.shapes), random_state=rng.integers(1 << 30)).as_matrix()
            P[:, :3, 3] = rng.normal(size=(len(g.shapes), 3)) * 0.01
        bound = sweep_bound(P0, P1, g.bounding_radii)
        moved = max(np.linalg.norm((p @ P1[i, :3, :3].T + P1[i, :3, 3]) - (p @ P0[i, :3, :3].T + P0[i, :3, 3]),
                                   axis=1).max()
                    for i, p in enumerate(_points_in(ls.shape, rng) for ls in g.shapes))
        assert moved <= bound * (1 + 1e-12)
    still, turned = np.eye(4)[None].copy(), np.eye(4)[None].copy()
    turned[0, :3, :3] = Rotation.from_rotvec([0.0, 0.0, 0.3]).as_matrix()
    # a point 0.2 from the axis moves along a chord of 0.3 rad: 2 x 0.2 sin(0.15)
    assert math.isclose(sweep_bound(still, turned, np.array([0.2])), 0.4 * math.sin(0.15), rel_tol=1e-12)
