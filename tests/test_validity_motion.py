"""The rules that certify a motion between checked states: the sweep bound and the shapes' bounding radii."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from planner import SceneChecker, load_scene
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


def _edges(checker, rng, n):
    """n seeded edges: from a point of the robots' task motions (or a uniform state) to a random neighbour, some
    short, some long, valid and not."""
    from planner import task_vector

    lo = np.concatenate([[r.bounds[lab][0] for lab in r.operational_labels] for r in checker.moving])
    hi = np.concatenate([[r.bounds[lab][1] for lab in r.operational_labels] for r in checker.moving])
    a_task = np.concatenate([task_vector(r, "start") for r in checker.moving])
    b_task = np.concatenate([task_vector(r, "goal") for r in checker.moving])
    edges = []
    for k in range(n):
        x0 = a_task + (b_task - a_task) * rng.uniform() if k % 3 else rng.uniform(lo, hi)
        reach = (0.02, 0.1, 0.4)[k % 3] * (hi - lo)
        edges.append((x0, np.clip(x0 + rng.uniform(-reach, reach), lo, hi)))
    return edges


@pytest.mark.parametrize("name", sorted(p.name for p in SCENES.glob("*.toml")))
def test_the_compiled_edge_gives_the_python_walks_answer(name):
    """On 60 seeded edges of every shipped scene: the compiled edge (one call) gives the Python walk's verdict, its
    message (which state, why), the same motion counts and blocking pairs, and the same number of solved states."""
    scene = load_scene(SCENES / name)
    compiled, python = SceneChecker(scene), SceneChecker(scene)
    assert compiled.walk == "compiled"
    python.walk = "python"
    answers = []
    for a, b in _edges(compiled, np.random.default_rng(21), 60):
        answer = compiled.motion_problem(a, b)
        assert answer == python.motion_problem(a, b), (a, b)
        answers.append(answer)
    assert compiled.rejections.motions == python.rejections.motions
    assert compiled.rejections.motion_pairs == python.rejections.motion_pairs
    assert compiled.n_motion_states == python.n_motion_states
    assert any(a is None for a in answers) or name == "tripod-octet.toml", answers
    assert sum(compiled.rejections.motions.values()) > 0


def test_both_walks_refuse_a_sign_change_between_checked_states():
    """Started from a solution whose recorded signs of det A and det B are flipped, every step shows a sign change:
    the compiled edge and the Python walk both refuse at the first step, as a singularity crossed."""
    import dataclasses

    scene = load_scene(SCENES / "tripod-cell.toml")
    compiled, python = SceneChecker(scene, moving=["tripod_a"]), SceneChecker(scene, moving=["tripod_a"])
    a, b = np.array([5.0, 30.0, 23.0]), np.array([6.0, 30.0, 24.0])
    assert compiled.motion_problem(a, b) is None
    answers = []
    for checker, walk in ((compiled, compiled._compiled_edge), (python, python._python_edge)):
        start = checker.solve_all(a)
        flipped = [dataclasses.replace(s, det_signs=(-s.det_signs[0], -s.det_signs[1])) for s in start]
        assert any(flipped[0].det_signs)
        answers.append(walk(a, b, 5, flipped, 12))
    assert answers[0] == answers[1]
    assert "singularity is crossed" in answers[0] and answers[0].startswith("at 0.2000 ")
    assert compiled.rejections.motions["singularity_crossed"] == python.rejections.motions["singularity_crossed"] == 1
