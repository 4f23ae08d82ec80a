"""A scene's safety distance (clearance): read, honoured by the fast checker and by the independent re-validation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scene_text import tripod_robot

from planner import SceneChecker, load_scene, plan_scene, revalidate
from planner.certify.document import robot_entries
from planner.exceptions import SceneError
from planner.planning.joint import joint_steps

# Two tripods 0.7 m apart and a block above tripod a: with a's platform at (14, 25, 30) cm its
# sphere (4 cm) tops out at z = 0.34 m and the block's underside is at 0.395 m: 5.5 cm apart.
TWO_TRIPODS = """name = "two"
length_unit = "m"
CLEARANCE
""" + tripod_robot("a", '"platform.x" = 14, "platform.y" = 25, "platform.z" = 30',
                   '"platform.x" = 14, "platform.y" = 25, "platform.z" = 31') + tripod_robot(
    "b", '"platform.x" = 14, "platform.y" = 25, "platform.z" = 30', '"platform.x" = 14, "platform.y" = 25, '
    '"platform.z" = 31', base="base = { translation = [0.7, 0.0, 0.0] }") + """
[[obstacles]]
name = "block"
shape = "box"
size = [0.05, 0.05, 0.05]
pose = { translation = [0.144, 0.25, 0.42] }
"""
GAP = 0.055  # [m] a's platform to the block at the state below
SCENES = Path(__file__).resolve().parent.parent / "scenes"
STATE = np.array([14.0, 25.0, 30.0, 14.0, 25.0, 30.0])


def _scene(tmp_path: Path, scene_line: str = "", a: str = "", b: str = ""):
    text = TWO_TRIPODS.replace("CLEARANCE", scene_line)
    if a:
        text = text.replace('name = "a"\n', f'name = "a"\n{a}\n')
    if b:
        text = text.replace('name = "b"\n', f'name = "b"\n{b}\n')
    path = tmp_path / "two.toml"
    path.write_text(text)
    return load_scene(path)


def test_clearance_is_read_scene_wide_and_per_robot(tmp_path):
    """The scene's clearance is every robot's default; a robot's own replaces it; both default to 0."""
    assert [r.clearance for r in _scene(tmp_path).robots] == [0.0, 0.0]
    scene = _scene(tmp_path, "clearance = 0.01", b="clearance = 0.03")
    assert scene.clearance == 0.01 and [r.clearance for r in scene.robots] == [0.01, 0.03]


def test_a_negative_clearance_is_refused_with_its_place(tmp_path):
    """clearance = -0.01 is an error naming the key, the value and what is accepted."""
    with pytest.raises(SceneError, match=r"robots\[0\]\.clearance: expected a distance >= 0 \(scene unit\), got -0.01"):
        _scene(tmp_path, a="clearance = -0.01")
    with pytest.raises(SceneError, match=r"clearance: expected a number"):
        _scene(tmp_path, 'clearance = "big"')


@pytest.mark.parametrize(("clearance", "valid"), [(0.0, True), (0.05, True), (0.06, False)])
def test_the_checker_refuses_states_closer_than_the_clearance(tmp_path, clearance, valid):
    """5.5 cm from the block, a state is valid with a clearance of 0 or 5 cm and refused with 6 cm, as "clearance"."""
    checker = SceneChecker(_scene(tmp_path, a=f"clearance = {clearance}"))
    assert checker.is_valid(STATE) is valid
    report = checker.diagnose(STATE)[0]
    assert report["valid"] is valid and report["clearance"] == pytest.approx(GAP, abs=1e-9)
    if not valid:
        assert dict(checker.rejections.states) == {("a", "clearance"): 1}
        assert dict(checker.rejections.pairs) == {("a/platform", "block"): 1}
        assert report["categories"] == ["clearance"]
        assert "a/platform - block 0.055 m apart, closer than the clearance 0.06 m" in report["reasons"][0]


def _deltas(tmp_path: Path, clearance_b: float) -> SceneChecker:
    """delta-pair with a clearance on delta_b only."""
    text = (SCENES / "delta-pair.toml").read_text()
    text = text.replace('name = "delta_b"\n', f'name = "delta_b"\nclearance = {clearance_b}\n')
    path = tmp_path / "deltas.toml"
    path.write_text(text)
    return SceneChecker(load_scene(path))


def test_a_pair_of_robots_keeps_the_larger_clearance(tmp_path):
    """Two Deltas whose bars pass 1.86 cm apart: valid when delta_b asks 1.5 cm, refused (that pair) at 2.5 cm,
    although delta_a asks for none."""
    x = np.array([-0.3, 0.1, -0.55, -0.3, -0.25, -0.55])
    loose, tight = _deltas(tmp_path, 0.015), _deltas(tmp_path, 0.025)
    report = loose.diagnose(x)[0]
    pair = tuple(report["closest_pair"])
    assert pair[0].startswith("delta_a/") and pair[1].startswith("delta_b/")
    assert report["clearance"] == pytest.approx(0.0186, abs=5e-4)
    assert loose.is_valid(x) is True
    assert tight.is_valid(x) is False
    assert dict(tight.rejections.pairs) == {tuple(sorted(pair)): 1}
    assert tight.rejections.states[("delta_a", "clearance")] == 1


def test_the_revalidation_refuses_a_path_closer_than_the_clearance(tmp_path):
    """A path from the start to the goal (1 cm up, 4.5 cm from the block at its end), re-validated independently,
    passes with no clearance and fails with 6 cm, naming the pair."""
    free = _scene(tmp_path)
    checker = SceneChecker(free)
    dense = np.array([STATE, STATE + np.array([0, 0, 1.0, 0, 0, 1.0])])
    entries = robot_entries(joint_steps(checker, dense))
    assert revalidate(free, entries, factor=2).ok
    strict = _scene(tmp_path, a="clearance = 0.06")
    report = revalidate(strict, entries, factor=2)
    assert not report.ok
    assert any("a/platform - block" in p and "closer than the clearance 0.06 of a" in p for p in report.problems)


def test_base_plates_closer_than_the_clearance_make_every_state_invalid(tmp_path):
    """Bases 9 cm apart and a 10 cm clearance: no state is valid, and the check says which pair is too close."""
    checker = SceneChecker(_scene(tmp_path, "clearance = 0.1"))
    assert checker.static_violation is not None
    (a, b), d, need = checker.static_violation
    assert {a, b} == {"a/base", "b/base"} and d < need == 0.1
    assert checker.is_valid(STATE) is False
    a_report, b_report = checker.diagnose(STATE)
    assert "a/base - b/base 0.09265 m apart, closer than the clearance 0.1 m" in b_report["reasons"][0]
    assert a_report["categories"] == ["clearance"]  # its platform is 5.5 cm from the block, too


@pytest.mark.slow
def test_a_plan_keeps_the_scene_clearance(tmp_path):
    """Planned with a 1 cm clearance, the path's smallest clearance is at least 1 cm, by the re-validation too."""
    from test_planning_joint import ONE_TRIPOD

    path = tmp_path / "one.toml"
    path.write_text(ONE_TRIPOD.replace('length_unit = "m"', 'length_unit = "m"\nclearance = 0.01'))
    outcome = plan_scene(load_scene(path), seed=3)
    assert outcome.found, outcome.message
    assert outcome.validation.ok and outcome.validation.min_clearance >= 0.01
    steps = outcome.trajectory["robots"][0]["steps"]
    assert min(s["clearance"] for s in steps) >= 0.01
