"""The one-call state check gives the verdicts and the rejection counts of the separate calls it fuses."""

from pathlib import Path

import numpy as np
import pytest

from planner import SceneChecker, load_scene

SCENES = Path(__file__).resolve().parent.parent / "scenes"


def _unfused(scene, moving=None) -> SceneChecker:
    """A checker whose states go through the separate compiled calls (solve, limits, poses, world query)."""
    checker = SceneChecker(scene, moving=moving)
    checker.fused = None
    return checker


def _uniform(checker, rng, n):
    lo = np.concatenate([[r.bounds[lab][0] for lab in r.operational_labels] for r in checker.moving])
    hi = np.concatenate([[r.bounds[lab][1] for lab in r.operational_labels] for r in checker.moving])
    return rng.uniform(lo, hi, size=(n, len(lo)))


@pytest.mark.parametrize(("name", "moving"), [("tripod-cell.toml", ["tripod_a"]), ("tripod-cell.toml", None),
                                              ("stewart-window.toml", None), ("delta-pair.toml", None)])
def test_fused_states_give_the_separate_calls_verdicts_and_counts(name, moving):
    """On 400 seeded states uniform in the bounds: the same verdict state by state, the same rejections by robot
    and reason, the same blocking pairs, and the same poses left in the buffer after a valid state."""
    scene = load_scene(SCENES / name)
    fused, separate = SceneChecker(scene, moving=moving), _unfused(scene, moving)
    assert fused.fused is not None
    states = _uniform(fused, np.random.default_rng(4), 400)
    for x in states:
        verdict = fused.is_valid(x)
        assert verdict == separate.is_valid(x), x
        if verdict:
            np.testing.assert_array_equal(fused.collision.P, separate.collision.P)
    assert fused.rejections.states == separate.rejections.states
    assert fused.rejections.pairs == separate.rejections.pairs
    assert sum(fused.rejections.states.values()) > 0
