"""Hostile input files load or give a parakin error naming the file: no other exception, no crash, no hang.

Files are mutated from the shipped scenes, the library robots and a planned trajectory
(:mod:`hostile`), and loaded in a worker process, so that a segfault in FCL or a hang is
a failing example, not a dead test run. Hypothesis draws the mutations (derandomized:
the same examples on every run); the budget keeps the whole file under a minute.
"""

import json
import re
from pathlib import Path

import pytest
from hostile import FAILURES, SCENES, Worker, make_case, planned_trajectory, verdict
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

EXAMPLES = {"scene": 250, "robot": 40, "trajectory": 200}
"""Examples per kind of file (about 35 s together on the project's machine)."""


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """A worker process and a folder holding a planned trajectory and its scene."""
    folder = tmp_path_factory.mktemp("hostile")
    trajectory = planned_trajectory(folder)
    worker = Worker(timeout=30.0)
    yield worker, folder, trajectory
    worker.close()


def _check(campaign, kind: str, rng) -> None:
    worker, folder, trajectory = campaign
    case = make_case(kind, rng.randrange(10**9), rng, folder, trajectory)
    answer = worker.run(case.request())
    outcome = verdict(case, answer)
    assert outcome not in FAILURES, f"{outcome} ({case.how} of {Path(case.source).name}): {answer}"
    if outcome == "error":
        assert str(case.path) in answer["message"] or case.path.name in answer["message"]


def _hostile(kind: str):
    return settings(max_examples=EXAMPLES[kind], derandomize=True, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@_hostile("scene")
@given(rng=st.randoms(use_true_random=False))
def test_hostile_scene_files(campaign, rng):
    """A mutated scene loads (with its collision world and start/goal diagnosis) or gives a located parakin error."""
    _check(campaign, "scene", rng)


@_hostile("robot")
@given(rng=st.randoms(use_true_random=False))
def test_hostile_robot_files(campaign, rng):
    """A mutated robot file loads, assembles and gets its collision shapes, or gives a located parakin error."""
    _check(campaign, "robot", rng)


@_hostile("trajectory")
@given(rng=st.randoms(use_true_random=False))
def test_hostile_trajectory_files(campaign, rng):
    """A mutated trajectory is VALID, INVALID or a located error; a doctored one (cut, reversed...) is never VALID."""
    _check(campaign, "trajectory", rng)


# -- the cases of the first hostile campaign, one by one -------------------------------------------

SCENE_FOLDER = SCENES[0].parent
TRIPOD_CELL = (SCENE_FOLDER / "tripod-cell.toml").read_text()

SCENE_CASES = [
    ("obstacle translation 1e38", ("translation = [0.5, -0.04, 0.30]", "translation = [1e38, -0.04, 0.30]"),
     r"obstacles\[\d\]\.pose\.translation\[0\]: expected a number in \[-1e\+06, 1e\+06\] \(length\), got 1e\+38"),
    ("box size 1e308", ("size = [1.6, 0.32, 0.02]", "size = [1e308, 0.32, 0.02]"),
     r"obstacles\[\d\]\.size\[0\]: expected a number in \(0, 1e\+06\] \(size\), got 1e\+308"),
    ("robot radius 1e300", ('name = "stewart"\n', 'name = "stewart"\nradius = 1e300\n'),
     r"robots\[2\]\.radius: expected a number in \(0, 1e\+06\] \(size\), got 1e\+300"),
    ("negative robot radius", ('name = "stewart"\n', 'name = "stewart"\nradius = -0.3\n'),
     r"robots\[2\]\.radius: expected a number in \(0, 1e\+06\] \(size\), got -0.3"),
    ("obstacles = 7", ('name = "tripod-cell"\n', 'name = "tripod-cell"\nobstacles = 7\n'),
     r"(obstacles: expected an array of tables|TOML syntax error: Cannot (overwrite|mutate))"),
    ("model name 100k long", ('model = "6ups"', 'model = "' + "x" * 100_000 + '"'),
     r"robots\[2\]\.model: a string of 100000 characters .*accepted: at most 1000"),
    ("inverted limits", ('"leg1_p.z" = [25, 50]', '"leg1_p.z" = [50, 25]'),
     r'robots\[0\]\.limits\."leg1_p\.z": expected \[low, high\] with low < high, got \[50, 25\]'),
    ("zero stroke minimum", ('"leg1_p.z" = [25, 50]', '"leg1_p.z" = [0, 50]'),
     r'robots\[0\]\.limits\."leg1_p\.z": prismatic joint leg1_p\.z needs a stroke \[min, max\] with 0 < min < max'),
    ("deep nesting", ('name = "tripod-cell"\n', 'name = "tripod-cell"\nx = ' + "[" * 200_000 + "]" * 200_000 + "\n"),
     r"arrays or tables nested too deep to read"),
    ("integer beyond float", ("seed = 1", "seed = 1" + "0" * 400),
     r"planning\.seed: expected a finite number"),
]


@pytest.mark.parametrize(("what", "replace", "message"), SCENE_CASES, ids=[c[0] for c in SCENE_CASES])
def test_first_campaign_scene_cases_are_located_errors(campaign, what, replace, message):
    """Each scene that crashed, hung or raised a foreign exception on main now gives its located error."""
    worker, folder, _ = campaign
    old, new = replace
    assert old in TRIPOD_CELL, old
    path = folder / f"case-{what.replace(' ', '-')}.toml"
    path.write_text(TRIPOD_CELL.replace(old, new, 1))
    (folder / "meshes").mkdir(exist_ok=True)
    (folder / "meshes" / "rock.stl").write_bytes((SCENE_FOLDER / "meshes" / "rock.stl").read_bytes())
    answer = worker.run({"kind": "scene", "path": str(path)})
    assert answer["outcome"] == "error", answer
    assert answer["message"].startswith(f"{path}: "), answer["message"]
    assert re.search(message, answer["message"]), answer["message"]


def test_garbage_mesh_is_a_located_error(campaign):
    """A mesh file of random bytes gives an error naming the mesh file and the obstacle, not an ImportError."""
    import random

    worker, folder, _ = campaign
    (folder / "meshes").mkdir(exist_ok=True)
    (folder / "meshes" / "rock.stl").write_bytes(random.Random(0).randbytes(3000))
    path = folder / "garbage-mesh.toml"
    path.write_text(TRIPOD_CELL)
    try:
        answer = worker.run({"kind": "scene", "path": str(path)})
    finally:
        (folder / "meshes" / "rock.stl").write_bytes((SCENE_FOLDER / "meshes" / "rock.stl").read_bytes())
    assert answer["outcome"] == "error", answer
    assert answer["message"].startswith(f"{path}: obstacles[6].file: mesh file "), answer["message"]
    assert re.search(r"meshes/rock\.stl' of obstacle 'rock': mesh is empty", answer["message"]), answer["message"]
    assert "No module named" not in answer["message"]


TRAJECTORY_CASES = [
    ("variables entry a string", lambda d: d["robots"][0]["variables"].__setitem__(0, "x0"),
     r"robots\[0\]\.variables\[0\]: expected an object, got 'x0'"),
    ("q of 1e308", lambda d: d["robots"][0]["steps"][3]["q"].__setitem__("x3", 1e308),
     r"robots\[0\]\.steps\[3\]\.q\.x3: expected a number in \[-1e\+06, 1e\+06\]"),
    ("NaN time", lambda d: d["robots"][1]["steps"][2].__setitem__("t", float("nan")),
     r"not valid JSON: NaN is not a number JSON accepts"),
    ("extra variable", lambda d: d["robots"][0]["steps"][0]["q"].__setitem__("x99", 0.0),
     r"robots\[0\]\.steps\[0\]\.q: variables \['x99'\] are not in the entry's 'variables'"),
]


@pytest.mark.parametrize(("what", "edit", "message"), TRAJECTORY_CASES, ids=[c[0] for c in TRAJECTORY_CASES])
def test_first_campaign_trajectory_cases_are_located_errors(campaign, what, edit, message):
    """Each trajectory that raised a foreign exception on main now gives its located error (exit 2)."""
    worker, _, trajectory = campaign
    data = json.loads(trajectory.read_text())
    edit(data)
    path = trajectory.with_name(f"case-{what.replace(' ', '-')}.json")
    path.write_text(json.dumps(data, allow_nan=True))
    answer = worker.run({"kind": "trajectory", "path": str(path)})
    assert answer["outcome"] == "error", answer
    assert re.search(message, answer["message"]), answer["message"]


def test_deeply_nested_trajectory_is_a_located_error(campaign):
    """A trajectory nested 200 000 levels deep is refused naming the file, not with a RecursionError."""
    worker, _, trajectory = campaign
    path = trajectory.with_name("deep.json")
    path.write_text('{"format": "parakin-trajectory", "x": ' + "[" * 200_000 + "]" * 200_000 + "}")
    answer = worker.run({"kind": "trajectory", "path": str(path)})
    assert answer["outcome"] == "error", answer
    assert f"{path}: arrays or objects nested too deep to read" in answer["message"]
