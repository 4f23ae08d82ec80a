"""Why a plan fails: rejections counted by their true reason, blocking pairs, the closest approach; plan --json."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scene_text import tripod_robot

from planner import SceneChecker, load_scene, plan_scene
from planner.commands.cli import main
from planner.planning import SearchRequest
from planner.validity import STATE_REASONS

SCENES = Path(__file__).resolve().parent.parent / "scenes"

TRIPOD_AND_BLOCK = """name = "tripod-and-block"
length_unit = "m"
""" + tripod_robot("tripod", '"platform.x" = 14, "platform.y" = 25, "platform.z" = 30',
                   '"platform.x" = 14, "platform.y" = 25, "platform.z" = 35').replace(
    '"leg3_p.z" = [25, 50] }',
    '"leg3_p.z" = [25, 50], "leg1_s.cone" = 89.9, "leg2_s.cone" = 89.9, "leg3_s.cone" = 89.9 }') + """
[[obstacles]]
name = "block"
shape = "box"
size = [0.05, 0.05, 0.05]
pose = { translation = [0.3, 0.25, 0.30] }
"""


def _walled_stewart(tmp_path: Path, time: float) -> Path:
    """stewart-window with the platform's tilt bounded to 4 deg: it cannot pass the slot, whose edges stop any
    state tilted less than 12 deg (tests/test_scenes_shipped.py), so the goal above the plate is walled off."""
    text = (SCENES / "stewart-window.toml").read_text()
    text = text.replace('"platform.rx" = [-10, 10]', '"platform.rx" = [-4, 4]')
    text = text.replace('"platform.ry" = [-30, 30]', '"platform.ry" = [-4, 4]')
    text = text.replace("time = 30.0", f"time = {time}")
    path = tmp_path / "walled.toml"
    path.write_text(text)
    return path


def _category(reason: str) -> str:
    return "singular" if reason.startswith("singular_") else reason


def _assert_examples_are_true(scene, diagnosis: dict) -> None:
    """Each reason's example state, checked afresh by the diagnosis of `parakin check`, fails for that reason."""
    checker = SceneChecker(scene)
    for robot, examples in diagnosis["examples"].items():
        for reason, state in examples.items():
            sr = scene.robot(robot)
            x = np.array([state[label] for label in sr.operational_labels])
            report = checker.diagnose(x)[0]
            assert _category(reason) in report["categories"], (reason, report)
            if reason.startswith("singular_"):
                k = reason[-1]
                assert report["sigma"][k] < sr.thresholds[k]


def test_rejections_are_counted_under_the_reason_that_refused_them(tmp_path):
    """States refused for their stroke, a singularity of N and a collision are counted once each, by reason and pair."""
    path = tmp_path / "scene.toml"
    path.write_text(TRIPOD_AND_BLOCK)
    checker = SceneChecker(load_scene(path))
    states = {"limits": [14, 25, 52], "singular_N": [14.4, 25, 0.3], "collision": [30, 25, 30]}
    for reason, x in states.items():
        assert checker.is_valid(np.array(x, dtype=float)) is False
        assert checker.rejections.states[("tripod", reason)] == 1, dict(checker.rejections.states)
    assert checker.is_valid(np.array([14.0, 25.0, 30.0])) is True
    assert sum(checker.rejections.states.values()) == 3
    assert dict(checker.rejections.pairs) == {("block", "tripod/leg1_p/inner"): 1}
    for reason, x in states.items():  # the same states, diagnosed afresh, fail for those reasons
        report = checker.diagnose(np.array(x, dtype=float))[0]
        assert _category(reason) in report["categories"]
    assert set(r for _, r in checker.rejections.states) <= set(STATE_REASONS)


def test_an_unreachable_state_is_counted_as_closure():
    """A Delta platform 3 m below its base is refused because its closure equations have no solution."""
    scene = load_scene(SCENES / "delta-pair.toml")
    checker = SceneChecker(scene)
    x = np.array([-0.3, 0.25, -3.0, -0.3, 0.25, -0.55])
    assert checker.is_valid(x) is False
    assert dict(checker.rejections.states) == {("delta_a", "closure"): 1}
    assert checker.diagnose(x)[0]["categories"] == ["closure"]


@pytest.mark.slow
def test_an_impossible_plan_says_what_walls_the_goal_off(tmp_path):
    """With the tilt bounded, the search fails; its rejections are collisions with the slot's edges, the
    closest approach stays below the plate's mid-plane, and every example reason is true."""
    scene = load_scene(_walled_stewart(tmp_path, 2.0))
    outcome = plan_scene(scene, seed=0)
    assert not outcome.found and outcome.trajectory is None
    d = outcome.search_diagnosis
    assert d["states_checked"] > 100 and d["states_rejected"] == sum(d["rejections"]["stewart"].values())
    top_reason = max(d["rejections"]["stewart"], key=d["rejections"]["stewart"].get)
    assert top_reason == "collision"
    top_pair = d["blocking_pairs"][0]["pair"]
    assert any(p.startswith("plate_") for p in top_pair) and any(p.startswith("stewart/") for p in top_pair)
    closest = d["closest_to_goal"]["robots"]["stewart"]
    assert closest["state"]["platform.z"] < 0.60  # never up to the plate's mid-plane: it did not pass
    assert closest["length_to_goal"] >= 0.71 - closest["state"]["platform.z"] > 0.11  # the goal is at z = 0.71
    _assert_examples_are_true(scene, d)


@pytest.mark.slow
def test_a_too_short_plan_says_it_ran_out_of_time(tmp_path, capsys):
    """With a 1 ms budget the shipped stewart-window finds no path; the command says so, hints at --time,
    prints the counts and the closest approach, writes no file, and --json says the same as one document."""
    scene = SCENES / "stewart-window.toml"
    assert main(["plan", str(scene), "--time", "0.001", "--out-dir", str(tmp_path)]) == 1
    text = capsys.readouterr().out
    assert "no solution: no solution within 0.001 s" in text
    assert "the search checked" in text and "closest approach to the goal" in text
    assert "give more time (--time)" in text and "no trajectory written" in text
    assert list(tmp_path.iterdir()) == []
    assert main(["plan", str(scene), "--time", "0.001", "--out-dir", str(tmp_path), "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert doc["found"] is False
    d = doc["diagnosis"]
    assert set(d) >= {"rejections", "blocking_pairs", "closest_to_goal", "trees_gap", "states_checked"}
    assert d["states_checked"] < 1000
    assert d["closest_to_goal"]["robots"]["stewart"]["goal"]["platform.z"] == pytest.approx(0.71)
    assert list(tmp_path.iterdir()) == []
    _assert_examples_are_true(load_scene(scene), d)


@pytest.mark.slow
def test_plan_json_summarises_a_found_path(tmp_path, capsys):
    """On success `plan --json` prints one JSON document: the summary, thresholds, clearance and files written."""
    from test_planning_joint import ONE_TRIPOD

    scene = tmp_path / "one-tripod.toml"
    scene.write_text(ONE_TRIPOD)
    assert main(["plan", str(scene), "--json", "--no-html", "--no-plots", "--out-dir", str(tmp_path / "o")]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["found"] is True and doc["validation"]["ok"] is True
    assert doc["robots"]["tripod"]["thresholds"] == {"N": 0.05, "A": 0.05, "B": 0.05}
    assert doc["files"] == [str(tmp_path / "o" / "one-tripod.trajectory.json")]
    assert doc["min_clearance"] > 0 and len(doc["closest_pair"]) == 2


def test_margin_objective_takes_an_optimizing_planner(tmp_path):
    """--objective margin with the scene's RRTConnect plans with RRTstar; naming RRTConnect is refused clearly."""
    scene = load_scene(SCENES / "tripod-cell.toml")
    assert SearchRequest.for_scene(scene, objective="margin").planner == "RRTstar"
    assert SearchRequest.for_scene(scene, objective="margin", planner="BITstar").planner == "BITstar"
    assert SearchRequest.for_scene(scene).planner == "RRTConnect"
    from planner import PlanningError

    with pytest.raises(PlanningError, match="needs an optimizing planner"):
        plan_scene(scene, objective="margin", planner="RRTConnect", time_limit=0.01)


@pytest.mark.slow
def test_a_failed_prioritized_plan_says_why_too(tmp_path):
    """In prioritized mode the failing robot's search is diagnosed the same way, with the time of its approach."""
    scene = load_scene(_walled_stewart(tmp_path, 1.0))
    outcome = plan_scene(scene, seed=0, mode="prioritized")
    assert not outcome.found and "could not be planned" in outcome.message
    d = outcome.search_diagnosis
    assert d["states_rejected"] > 0 and "collision" in d["rejections"]["stewart"]
    closest = d["closest_to_goal"]["robots"]
    assert closest["stewart"]["state"]["platform.z"] < 0.60 and closest["t"] >= 0.0
    _assert_examples_are_true(scene, d)
