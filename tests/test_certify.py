"""Certification: validate checks the whole claim, re-validation sees between steps, files are written whole."""

import copy
import json
import math
import os
import random
import stat

import numpy as np
import pytest
from hostile import DOCTORINGS, PAIR_SCENE, doctor, planned_trajectory
from scene_text import tripod_robot

from planner import PlannerError, load_scene, read_trajectory, revalidate
from planner.certify import TASK_TOLERANCE, write_json_atomic
from planner.commands.cli import main
from planner.files import write_atomic
from planner.validity import RobotChecker


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """The two-tripod scene (and a tripod without a task) planned once: (folder, trajectory file, its content)."""
    folder = tmp_path_factory.mktemp("pair")
    path = planned_trajectory(folder)
    return folder, path, json.loads(path.read_text())


def _validate(path, *args, capsys) -> tuple[int, str]:
    code = main(["validate", str(path), *args])
    out = capsys.readouterr()
    return code, out.out + out.err


def test_planned_trajectory_is_valid_from_any_directory(pair, tmp_path, monkeypatch, capsys):
    """A planned trajectory names its scene as given and relative to itself, and validates from another directory."""
    folder, path, data = pair
    assert data["scene"] == str(folder / "pair.toml")
    assert data["scene_from_trajectory"] == "pair.toml"
    assert data["validation"]["task_tolerance"] == TASK_TOLERANCE
    moved = tmp_path / "elsewhere"
    moved.mkdir()
    (moved / "pair.toml").write_text((folder / "pair.toml").read_text())
    (moved / "run").mkdir()
    copy_ = moved / "run" / "t.json"
    copy_.write_text(json.dumps({**data, "scene": "nowhere/pair.toml", "scene_from_trajectory": "../pair.toml"}))
    monkeypatch.chdir(tmp_path)
    code, text = _validate(copy_, capsys=capsys)
    assert code == 0, text
    n_states = 10 * (len(data["robots"][0]["steps"]) - 1) + 1
    assert f"VALID ({n_states} states at 10x; every task from its start to its goal within 1e-06" in text


REASONS = {
    "cut": r"robot '(left|right)', step \d+: the last state is [\d.]+ away from the task's goal",
    "first": r"robot 'left', step 0: the last state is [\d.]+ away from the task's goal",
    "reversed": r"robot 'left', step 0: the first state is [\d.]+ away from the task's start",
    "deleted": r"robot '(left|right)': the robot has a task in the scene but no entry in the trajectory",
    "duplicate": r"robot '(left|right)', entry 1: a second entry for this robot \(the first is entry 0\)",
    "moved start": r"step 0: the first state is [\d.]+ away from the task's start",
    "moved goal": r"step \d+: the last state is [\d.]+ away from the task's goal",
    "time": r"steps\[\d+\]\.t: times must increase",
    "thresholds": r"entry \d: threshold N = 0\.0 differs from the scene's 0\.05",
    "sigma": r"step \d+: the stored sigma\(A\) = 5 is not the measured 0\.\d+",
    "x_op": r"step \d+: x_op differs from the operational values of q by 0\.\d+ \(scaled\)",
    "base": r"entry \d: base_pose differs from the robot's base in the scene",
    "extra robot": r"robot 'idle', entry 2: this robot has no task: it stays where the scene puts it",
    "factor 0": r"argument --factor: expected an integer in \[1, 1000\] \(factor\), got 0",
    "factor negative": r"argument --factor: expected an integer in \[1, 1000\] \(factor\), got -2",
}


def test_every_doctoring_has_its_expected_reason():
    """The table of expected reasons covers every doctoring the hostile campaign applies."""
    assert set(REASONS) == set(DOCTORINGS)


@pytest.mark.parametrize("how", DOCTORINGS)
def test_doctored_trajectory_is_refused_with_its_reason(pair, how, capsys):
    """A valid trajectory whose claim was made false (cut, reversed, a robot deleted...) is refused, saying why."""
    import re

    folder, _, data = pair
    doctored, args = doctor(data, how, random.Random(0))
    path = folder / f"doctored-{how.replace(' ', '-')}.json"
    path.write_text(json.dumps(doctored))
    try:
        code, text = _validate(path, *args, capsys=capsys)
    except SystemExit as e:  # argparse refuses the argument itself
        code, text = e.code, capsys.readouterr().err
    assert code in (1, 2) and ": VALID (" not in text
    assert re.search(REASONS[how], text), text


def test_factor_is_an_integer_of_at_least_one_in_the_api(pair):
    """revalidate refuses a factor of 0, a negative one and a non-integer one, naming the accepted range."""
    folder, _, data = pair
    scene = load_scene(folder / "pair.toml")
    for factor in (0, -3, 2.5, True):
        with pytest.raises(PlannerError, match=r"factor: expected an integer"):
            revalidate(scene, data["robots"], factor=factor)


def test_changed_scene_is_an_error_unless_given_with_scene(pair, tmp_path, capsys):
    """An edited scene is a hash error naming both hashes and --scene; with --scene it is a warning, then checked."""
    folder, path, data = pair
    edited = tmp_path / "pair.toml"
    edited.write_text((folder / "pair.toml").read_text() + "# a comment\n")
    copy_ = tmp_path / "t.json"
    copy_.write_text(json.dumps({**data, "scene_from_trajectory": "pair.toml"}))
    code, text = _validate(copy_, capsys=capsys)
    assert code == 2
    assert f"changed since planning (sha256 {_sha(edited)}, the trajectory has {data['scene_sha256']})" in text
    assert f"give --scene {edited} to check against it anyway" in text
    code, text = _validate(copy_, "--scene", str(edited), capsys=capsys)
    assert code == 0, text
    assert f"warning: scene {str(edited)!r} has sha256 {_sha(edited)}" in text
    assert f"planned in a scene with sha256 {data['scene_sha256']}" in text and "VALID (" in text


def _sha(path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


# -- the re-validation finds what is wrong at and between the steps -------------------------------

def test_revalidation_finds_a_collision_on_the_path(pair):
    """With a ball put where the platform passes, the re-validation reports collisions with that ball only, there."""
    folder, _, data = pair
    entry = data["robots"][0]
    k = len(entry["steps"]) // 2
    x, y, z = (0.01 * v for v in entry["steps"][k]["x_op"])  # left's base is the world frame, scale 0.01
    blocked = folder / "blocked.toml"
    blocked.write_text(PAIR_SCENE + f'[[obstacles]]\nname = "blocker"\nshape = "sphere"\nsize = [0.01]\n'
                                    f'pose = {{ translation = [{x}, {y}, {z}] }}\n')
    report = revalidate(load_scene(blocked), data["robots"], factor=2)
    assert not report.ok
    assert all("collision" in p.reason and "blocker" in p.reason for p in report.details), report.problems
    flagged = {p.where for p in report.details}
    assert f"step {k}" in flagged and f"between steps {k - 1} and {k} (0.50)" in flagged
    assert any("left/platform - blocker" in p.reason for p in report.details)


def test_revalidation_finds_near_singular_states(pair):
    """With a threshold on sigma(A) above the path's smallest one, exactly the states below it are reported."""
    folder, _, data = pair
    low = data["validation"]["min_sigma"]["left"]["A"]
    threshold = round(low + 0.02, 3)
    robots = copy.deepcopy(data["robots"])
    robots[0]["thresholds"]["A"] = threshold
    strict = folder / "strict.toml"
    strict.write_text(PAIR_SCENE.replace("thresholds = { N = 0.05, A = 0.05, B = 0.05 }",
                                         f"thresholds = {{ N = 0.05, A = {threshold}, B = 0.05 }}", 1))
    report = revalidate(load_scene(strict), robots, factor=2)
    assert not report.ok and report.n_problems >= 1
    for p in report.details:
        assert p.robot == "left" and "near-singular: sigma(A) = " in p.reason, p
        assert float(p.reason.split("= ")[1].split(" ")[0]) < threshold
    assert report.min_sigma["left"]["A"] == pytest.approx(low, abs=1e-6)


GATE = ('name = "gate"\nlength_unit = "m"\n'
        + tripod_robot("t", '"platform.x" = 14.4, "platform.y" = 25, "platform.z" = 24',
                       '"platform.x" = 14.4, "platform.y" = 25, "platform.z" = 36')
        + '[[obstacles]]\nname = "plate"\nshape = "box"\nsize = [0.03, 0.03, 0.004]\n'
          'pose = { translation = [0.144, 0.25, 0.30] }\n')
"""A tripod whose platform rises from z = 24 to 36 (paper units) through a small plate at z = 30."""


def _two_step_entry(sr) -> dict:
    """A trajectory entry of two stored steps, the task's start and goal, with their joint values and sigmas."""
    checker = RobotChecker(sr)
    steps = []
    for t, which in ((0.0, "start"), (1.0, "goal")):
        x_op = np.array([getattr(sr.task, which)[lab] for lab in sr.operational_labels])
        sol = checker.solve(x_op)
        assert sol.problem is None, sol.problem
        ms = sr.robot.singularity_report(sol.x).measures
        q = {v.name: float(sol.x[v.index]) for v in sr.robot.model.variables}
        sigma = {k: ms[k].sigma for k in "NAB"}
        steps.append({"t": t, "x_op": x_op.tolist(), "q": q, "sigma": sigma, "clearance": None})
    m = sr.robot.model
    return {"name": sr.name, "model": sr.model, "base_pose": sr.T_world_base.tolist(), "scale": sr.scale,
            "operational": list(sr.operational_labels), "thresholds": dict(sr.thresholds), "steps": steps,
            "variables": [{"name": v.name, "label": v.label, "kind": v.kind.value} for v in m.variables]}


def test_revalidation_checks_between_the_stored_steps(tmp_path):
    """A path valid at its two stored steps but through a plate between them fails at 10x (11 states), not at 1x."""
    path = tmp_path / "gate.toml"
    path.write_text(GATE)
    scene = load_scene(path)
    robots = [_two_step_entry(scene.robots[0])]
    coarse = revalidate(scene, robots, factor=1)
    assert coarse.ok, coarse.problems
    assert coarse.checked_states == 2
    fine = revalidate(scene, robots, factor=10)
    assert fine.checked_states == 11
    assert not fine.ok
    assert {p.where for p in fine.details} <= {f"between steps 0 and 1 ({f:.2f})" for f in np.arange(1, 10) / 10}
    assert all("collision" in p.reason and "plate" in p.reason for p in fine.details), fine.problems
    assert "between steps 0 and 1 (0.50)" in {p.where for p in fine.details}


def test_a_waiting_robot_is_checked_at_every_state_it_waits(tmp_path):
    """A robot that waits at its start (steps 0 and 1 equal) below a threshold there has the problem at each of the
    states it waits; the stored-step checks of step 1 are made anew (a doctored step 1 is caught)."""
    path = tmp_path / "gate.toml"
    path.write_text(GATE)
    entry = _two_step_entry(load_scene(path).robots[0])
    start, goal = entry["steps"]
    entry["steps"] = [start, {**copy.deepcopy(start), "t": 0.5}, {**goal, "t": 1.0}]
    threshold = round(start["sigma"]["A"] + 0.001, 4)
    strict = tmp_path / "strict.toml"
    strict.write_text(GATE.replace("A = 0.05", f"A = {threshold}", 1))
    assert f"A = {threshold}" in strict.read_text()
    entry["thresholds"]["A"] = threshold
    report = revalidate(load_scene(strict), [entry], factor=4)
    waiting = {"step 0", "step 1"} | {f"between steps 0 and 1 ({f:.2f})" for f in (0.25, 0.5, 0.75)}
    singular = [p for p in report.details if "near-singular: sigma(A)" in p.reason]
    assert waiting <= {p.where for p in singular}
    assert len({p.reason for p in singular if p.where in waiting}) == 1
    doctored = copy.deepcopy(entry)
    name = next(iter(start["q"]))
    doctored["steps"][1]["q"][name] += 0.01
    wrong = revalidate(load_scene(strict), [doctored], factor=4)
    assert any(p.where == "step 1" and "differs from the stored joint values" in p.reason for p in wrong.details)


# -- files are written whole, with the umask's mode ----------------------------------------------

def test_interrupted_write_leaves_the_old_file_whole(tmp_path):
    """A write failing half-way (a NaN after some output) leaves the previous file as it was and no temporary file."""
    path = tmp_path / "t.json"
    write_json_atomic(path, {"steps": [1.0, 2.0]})
    before = path.read_bytes()
    with pytest.raises(ValueError, match="Out of range float values are not JSON compliant"):
        write_json_atomic(path, {"steps": [1.0] * 5000 + [math.nan]})
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.json"]


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_new_output_files_honour_the_umask(tmp_path, umask, mode):
    """Trajectory, text and binary output files get 0666 & ~umask, as a plain open() would give them."""
    old = os.umask(umask)
    try:
        paths = [write_json_atomic(tmp_path / "t.json", {"a": 1}),
                 write_atomic(tmp_path / "a.html", lambda f: f.write("<html></html>")),
                 write_atomic(tmp_path / "b.bin", lambda f: f.write(b"\x00"), binary=True)]
    finally:
        os.umask(old)
    for p in paths:
        assert stat.S_IMODE(p.stat().st_mode) == mode, p


def test_replaced_output_file_keeps_its_mode(tmp_path):
    """Writing over an existing file keeps that file's permission bits (as open(path, 'w') does)."""
    path = tmp_path / "t.json"
    path.write_text("{}")
    path.chmod(0o640)
    write_json_atomic(path, {"a": 2})
    assert stat.S_IMODE(path.stat().st_mode) == 0o640 and read_json(path) == {"a": 2}


def read_json(path):
    return json.loads(path.read_text())


def test_written_trajectory_reads_back(pair):
    """The planned trajectory reads back through the schema and bounds checks unchanged."""
    _, path, data = pair
    assert read_trajectory(path) == data
