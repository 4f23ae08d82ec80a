"""Tests of the enclosure pre-check of the fcl path: its distances are lower bounds, and it never changes a verdict."""

from pathlib import Path

import numpy as np
import pytest

from planner import SceneChecker, load_scene, task_vector
from planner.geometry.enclosures import segment_box_distance
from planner.geometry.narrowphase import segment_segment_distance

SCENES = Path(__file__).resolve().parent.parent / "scenes"


def _segment_box_brute(a, b, R, c, h, n=20001):
    t = np.linspace(0, 1, n)[:, None]
    p = a + t * (b - a)
    u = (p - c) @ R
    return float(np.min(np.linalg.norm(np.maximum(np.abs(u) - h, 0.0), axis=1)))


def test_segment_box_distance_is_a_tight_lower_bound():
    """Segment-to-oriented-box distance is below the brute-force minimum and within 1e-6 of it (seeded)."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        a, b = rng.normal(size=3) * 2, rng.normal(size=3) * 2
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        c, h = rng.normal(size=3), rng.uniform(0.1, 1.0, 3)
        d = segment_box_distance(a, b, q, c, h)
        brute = _segment_box_brute(a, b, q, c, h)
        assert d <= brute + 1e-12 and brute - d < 1e-6


def test_segment_segment_distance_matches_brute_force():
    """Segment-to-segment distance never exceeds a dense brute-force minimum and is within 2e-3 of it (seeded)."""
    rng = np.random.default_rng(6)
    t = np.linspace(0, 1, 401)
    for _ in range(100):
        p1, q1, p2, q2 = (rng.normal(size=3) for _ in range(4))
        d = segment_segment_distance(p1, q1, p2, q2)
        P = p1 + t[:, None] * (q1 - p1)
        Q = p2 + t[:, None] * (q2 - p2)
        brute = np.min(np.linalg.norm(P[:, None] - Q[None], axis=2))
        assert d <= brute + 1e-12 and brute - d < 2e-3  # the brute force samples 401 points a segment


@pytest.mark.parametrize("scene_name", ["tripod-cell.toml"])
def test_precheck_never_changes_a_verdict(scene_name):
    """With and without the enclosure pre-check of the fcl path, the validity checker agrees on 400 seeded states
    near the tasks."""
    scene = load_scene(SCENES / scene_name)
    fast = SceneChecker(scene, precheck=True, collision="fcl")
    slow = SceneChecker(scene, precheck=False, collision="fcl")
    a = np.concatenate([task_vector(r, "start") for r in fast.moving])
    b = np.concatenate([task_vector(r, "goal") for r in fast.moving])
    rng = np.random.default_rng(8)
    verdicts = []
    for _ in range(400):
        x = a + (b - a) * rng.uniform() + rng.normal(size=a.size) * 0.05 * (np.abs(b - a) + 1e-2)
        v = fast.is_valid(x)
        assert v == slow.is_valid(x)
        verdicts.append(v)
    assert 0 < sum(verdicts) < len(verdicts)  # both kinds of states were met
