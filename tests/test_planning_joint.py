"""Headless plan-validity tests: plan with a fixed seed, then re-check the written trajectory state by state."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scene_text import tripod_robot

from planner import TrajectoryFileError, load_scene, plan_scene, read_trajectory, write_trajectory
from planner.commands.cli import main
from planner.geometry import CollisionWorld, derive_geometry, obstacle_shape

SCENES = Path(__file__).resolve().parent.parent / "scenes"

ONE_TRIPOD = """
name = "one-tripod"
length_unit = "m"
[planning]
time = 30.0
seed = 3
""" + tripod_robot(
    "tripod", '"platform.x" = 5, "platform.y" = 30, "platform.z" = 23',
    '"platform.x" = 18, "platform.y" = 24, "platform.z" = 36') + """[[obstacles]]
name = "plate_south"
shape = "box"
size = [1.0, 0.32, 0.02]
pose = { translation = [0.2, -0.04, 0.30] }
[[obstacles]]
name = "plate_north"
shape = "box"
size = [1.0, 0.32, 0.02]
pose = { translation = [0.2, 0.54, 0.30] }
[[obstacles]]
name = "plate_west"
shape = "box"
size = [0.37, 0.26, 0.02]
pose = { translation = [-0.115, 0.25, 0.30] }
[[obstacles]]
name = "plate_east"
shape = "box"
size = [0.3, 0.26, 0.02]
pose = { translation = [0.48, 0.25, 0.30] }
"""


def check_trajectory_state_by_state(scene, traj: dict, factor: int = 10) -> None:
    """Assert every claim of a valid trajectory, interpolating `factor` states per step, by direct computation."""
    from kinematics import solve_closure

    geoms = {r.name: derive_geometry(r) for r in scene.robots}
    world = CollisionWorld([s.shape for g in geoms.values() for s in g.shapes],
                           [(obstacle_shape(o), o.T_world_obstacle) for o in scene.obstacles],
                           [p for g in geoms.values() for p in g.allowed_pairs])
    entries = {e["name"]: e for e in traj["robots"]}
    for sr in scene.robots:
        if sr.name not in entries:
            world.set_group_poses(sr.name, geoms[sr.name].poses(sr.T_world_base,
                                                                 sr.robot.model.transforms_numeric(sr.robot.analysis.x)))
    n = len(next(iter(entries.values()))["steps"])
    state = {}
    signs = {}
    for k in range(n):
        for f in ([1.0] if k == 0 else [j / factor for j in range(1, factor + 1)]):
            for name, e in entries.items():
                sr = scene.robot(name)
                m = sr.robot.model
                names = [v.name for v in m.variables]
                q1 = np.array([e["steps"][k]["q"][v] for v in names])
                q0 = np.array([e["steps"][max(k - 1, 0)]["q"][v] for v in names])
                x = state.get(name, q1).copy()
                x[list(m.operational)] = (q0 + f * (q1 - q0))[list(m.operational)]
                free = sorted(set(m.active) | set(m.passive))
                x = solve_closure(m.f_numeric, m.jacobian_numeric, x, free=free, tol=1e-13, max_iter=50,
                                  scale=sr.robot.mechanism.length_scale()).x
                assert np.max(np.abs(m.f_numeric(x))) <= 1e-9, f"{name} step {k}: closure"
                if f == 1.0:
                    np.testing.assert_allclose(x[free], q1[free], atol=1e-6, err_msg=f"{name} step {k}: working mode")
                rep = sr.robot.singularity_report(x)
                for key in "NAB":
                    assert rep.measures[key].sigma >= sr.thresholds[key], f"{name} step {k}: sigma {key}"
                s = (rep.measures["A"].det_sign, rep.measures["B"].det_sign)
                assert signs.setdefault(name, s) == s, f"{name} step {k}: det sign change"
                for label, (lo, hi) in sr.limits.items():
                    v = x[m.variable(label).index]
                    assert lo - 1e-9 <= v <= hi + 1e-9, f"{name} step {k}: {label} = {v}"
                for link in sr.robot.mechanism.links:
                    cone = sr.cones.get(link.name, getattr(getattr(link, "joint", None), "limits", None)
                                        and link.joint.limits.cone)
                    if cone:
                        rx, ry = (x[m.variable(f"{link.name}.{c}").index] for c in ("rx", "ry"))
                        c = math.cos(rx) * math.cos(ry)
                        assert c >= math.cos(cone) - 1e-9, f"{name} step {k}: cone of {link.name}"
                state[name] = x
                world.set_group_poses(name, geoms[name].poses(sr.T_world_base, m.transforms_numeric(x)))
            assert not world.in_collision(), f"step {k} ({f}): collision {world.contacts(max_pairs=3)}"


@pytest.fixture(scope="module")
def one_tripod(tmp_path_factory):
    path = tmp_path_factory.mktemp("scene") / "one-tripod.toml"
    path.write_text(ONE_TRIPOD)
    scene = load_scene(path)
    outcome = plan_scene(scene)
    assert outcome.found, outcome.message
    out = write_trajectory(outcome, path.with_name("one-tripod.trajectory.json"))
    return scene, out


def test_one_tripod_plan_is_valid_state_by_state(one_tripod):
    """A planned 3-SPS path through a window passes closure, limit, sigma, sign, mode and collision checks at 10x."""
    scene, out = one_tripod
    traj = read_trajectory(out)
    assert traj["found"] and traj["validation"]["ok"]
    check_trajectory_state_by_state(scene, traj)


def test_validate_command_agrees(one_tripod, capsys):
    """`parakin validate` accepts the trajectory the planner wrote."""
    _, out = one_tripod
    assert main(["validate", str(out)]) == 0
    assert "VALID" in capsys.readouterr().out


def test_same_seed_gives_the_same_trajectory(one_tripod):
    """Planning the same scene with the same seed again yields the identical path."""
    scene, out = one_tripod
    again = plan_scene(scene)
    first = read_trajectory(out)
    steps = again.trajectory["robots"][0]["steps"]
    assert [s["x_op"] for s in steps] == [s["x_op"] for s in first["robots"][0]["steps"]]


def test_corrupted_trajectory_is_rejected(one_tripod, tmp_path, capsys):
    """validate rejects a file with a broken schema, and one whose joints were tampered with, naming the problem."""
    _, out = one_tripod
    data = json.loads(out.read_text())
    bad = tmp_path / "bad.json"
    broken = dict(data)
    del broken["robots"][0]["steps"][3]["q"]["x3"]
    bad.write_text(json.dumps(broken))
    with pytest.raises(TrajectoryFileError, match=r"robots\[0\]\.steps\[3\]\.q: missing variables \['x3'\]"):
        read_trajectory(bad)
    assert main(["validate", str(bad)]) == 2
    assert "missing variables" in capsys.readouterr().err
    tampered = json.loads(out.read_text())
    step = tampered["robots"][0]["steps"][len(tampered["robots"][0]["steps"]) // 2]
    step["q"]["x3"] += 5.0  # a leg length that no longer closes the loop
    bad.write_text(json.dumps(tampered))
    assert main(["validate", str(bad)]) == 1
    assert "differs from the stored joint values" in capsys.readouterr().out
    bad.write_text("{not json")
    assert main(["validate", str(bad)]) == 2
    assert "not valid JSON" in capsys.readouterr().err


def _impossible(tmp_path, replace: tuple[str, str]) -> str:
    text = ONE_TRIPOD.replace(*replace)
    path = tmp_path / "impossible.toml"
    path.write_text(text)
    outcome = plan_scene(load_scene(path), time_limit=2.0)
    assert not outcome.found
    return outcome.message


def test_goal_inside_an_obstacle_is_diagnosed(tmp_path):
    """A goal whose platform sits in an obstacle is refused before planning, naming the colliding pair."""
    msg = _impossible(tmp_path, ('[[obstacles]]\nname = "plate_south"',
                                 '[[obstacles]]\nname = "post"\nshape = "sphere"\nsize = [0.03]\n'
                                 'pose = { translation = [0.18, 0.24, 0.36] }\n[[obstacles]]\nname = "plate_south"'))
    assert "goal of robot 'tripod' is invalid" in msg and "tripod/platform touches post" in msg


def test_singular_goal_is_diagnosed(tmp_path):
    """A goal whose sigma(A) is below the robot's threshold is refused, naming matrix A and the type II kind."""
    # sigma(A) is 0.806 at the start and 0.745 at the goal: a threshold of 0.8 makes only the goal near-singular
    msg = _impossible(tmp_path, ("thresholds = { N = 0.05, A = 0.05, B = 0.05 }",
                                 "thresholds = { N = 0.05, A = 0.8, B = 0.05 }"))
    assert "goal of robot 'tripod' is invalid" in msg and "start of robot" not in msg
    assert "near-singular A: sigma = 0.745" in msg and "type II (parallel) singularity" in msg


def test_unreachable_goal_is_diagnosed(tmp_path):
    """A goal beyond the legs' stroke is refused, naming the joint limit."""
    msg = _impossible(tmp_path, ('goal = { "platform.x" = 18, "platform.y" = 24, "platform.z" = 36 }',
                                 'goal = { "platform.x" = 39, "platform.y" = 44, "platform.z" = 44 }'))
    assert "goal of robot 'tripod' is invalid" in msg and "joint limit: leg" in msg


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(p.name for p in SCENES.glob("*.toml")))
def test_shipped_scene_plans_and_validates(name, tmp_path):
    """Each shipped scene plans with its seed, and its trajectory passes the state-by-state checks and validate."""
    scene = load_scene(SCENES / name)
    outcome = plan_scene(scene)
    assert outcome.found, outcome.message
    out = write_trajectory(outcome, tmp_path / "t.json")
    check_trajectory_state_by_state(scene, read_trajectory(out))
    assert main(["validate", str(out)]) == 0


def test_motion_check_sees_a_graze_between_checked_states():
    """A stewart-window segment whose only contact is a sub-millimetre graze between sampled states is refused."""
    scene = load_scene(SCENES / "stewart-window.toml")
    from planner import SceneChecker

    checker = SceneChecker(scene)
    a = np.array([0.0017910, -0.0029986, -0.00052998, -0.00084595, -0.00074203, 0.47952890])
    b = np.array([0.0413890, -0.1161487, -0.0166770, -0.0232985, -0.0122951, 0.48045688])
    assert checker.is_valid(a) and checker.is_valid(b)
    dense = [checker.is_valid(a + f * (b - a)) for f in np.linspace(0, 1, 2001)]
    assert not all(dense)  # the segment really grazes the plate somewhere
    assert checker.motion_problem(a, b) is not None


def test_plan_command_writes_trajectory_animation_and_plot(tmp_path, capsys):
    """`parakin plan` prints a summary and writes the trajectory, the HTML animation and the margin plot."""
    scene = tmp_path / "one-tripod.toml"
    scene.write_text(ONE_TRIPOD)
    out = tmp_path / "run" / "one.trajectory.json"
    assert main(["plan", str(scene), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "found a path with RRTConnect (seed 3, joint mode)" in text and "re-validated independently" in text
    html, png = out.with_name("one.html"), out.with_name("one_margins.png")
    for path in (out, html, png):
        assert path.is_file() and f"wrote {path}" in text
    assert read_trajectory(out)["validation"]["ok"] is True
    page = html.read_text()
    assert "<title>parakin - one-tripod</title>" in page and "viewer.handle_command_bytearray" in page
    assert main(["animate", str(out), "--html", str(tmp_path / "again.html")]) == 0
    assert (tmp_path / "again.html").stat().st_size > 100_000
