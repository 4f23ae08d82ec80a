"""A scene from a scene file with numbers replaced by key path and robots given: what design studies build."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from planner.exceptions import SceneError
from planner.scene import load_scene, parse_key_path, read_scene_data, with_numbers

SCENES = Path(__file__).resolve().parents[1] / "scenes"
CELL = SCENES / "tripod-cell.toml"


def test_key_paths_parse_dots_quotes_and_indices():
    """A key path splits at dots outside quotes; [i] suffixes are list indices."""
    assert parse_key_path('robots.tripod_a.limits."leg1_p.z"[1]') == ["robots", "tripod_a", "limits", "leg1_p.z", 1]
    assert parse_key_path("obstacles.table.pose.translation[2]") == ["obstacles", "table", "pose", "translation", 2]
    with pytest.raises(SceneError, match=r"bad key path 'robots\.\.x' at character 7"):
        parse_key_path("robots..x")
    with pytest.raises(SceneError, match=r"expected '\.' or the end, got '\]'"):
        parse_key_path("robots.a]")


def test_numbers_replaced_reach_the_scene():
    """A robot's base, a scene limit and an obstacle's pose set by key path are the loaded scene's."""
    scene = load_scene(CELL, numbers={"robots.tripod_b.base.translation[1]": 0.55,
                                      'robots.tripod_a.limits."leg1_p.z"[1]': 48.0,
                                      "obstacles.table.pose.translation[2]": 0.2})
    assert scene.robot("tripod_b").T_world_base[1, 3] == 0.55
    assert scene.robot("tripod_b").T_world_base[0, 3] == 1.0  # the rest of the pose as the file says
    assert scene.robot("tripod_a").limits["leg1_p.z"] == (25.0, 48.0)
    table = next(o for o in scene.obstacles if o.name == "table")
    assert table.T_world_obstacle[2, 3] == 0.2
    nominal = load_scene(CELL)
    assert nominal.robot("tripod_b").T_world_base[1, 3] == 0.5  # the file itself is untouched


def test_a_default_pose_list_may_be_set():
    """A rotation the file leaves out (default [0, 0, 0]) is created by the override, the rest of it zero."""
    data, _ = read_scene_data(CELL)
    assert "rotation" not in data["robots"][0]["base"]
    scene = load_scene(CELL, numbers={"robots.tripod_a.base.rotation[2]": 90.0})
    R = scene.robot("tripod_a").T_world_base[:3, :3]
    assert np.allclose(R, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)


@pytest.mark.parametrize(("path", "message"), [
    ("robots.tripod_c.base.translation[0]", "no robot named 'tripod_c'; robots: tripod_a, tripod_b, stewart"),
    ("robots.tripod_a.name", "leads to 'tripod_a', not a number"),
    ("robots.tripod_a.base.translation[3]", r"index \[3\] past the end of a list of 3"),
    ("obstacles.tabel.pose.translation[0]", "no obstacle named 'tabel'"),
])
def test_bad_key_paths_are_refused_with_the_file_and_the_place(path, message):
    """A key path that leads to no number of the file is an error naming the file and where the path stops."""
    with pytest.raises(SceneError, match=message) as info:
        load_scene(CELL, numbers={path: 1.0})
    assert info.value.file == str(CELL)


def test_replaced_numbers_are_validated_as_the_file_would_be():
    """A replaced number out of its bounds is refused with its key path, as if the file said it."""
    with pytest.raises(SceneError, match=r"robots\[0\]\.base\.translation\[0\]: expected a number in \[-1e\+06"):
        load_scene(CELL, numbers={"robots.tripod_a.base.translation[0]": 1e9})


def test_given_robots_replace_the_model():
    """A robot given by scene robot name (another geometry of its robot file) is the scene's; a stranger is refused."""
    nominal = load_scene(CELL)
    wider = nominal.robot("tripod_a").robot.with_parameters(side=48.0)
    scene = load_scene(CELL, robots={"tripod_a": wider})
    assert scene.robot("tripod_a").robot is wider
    assert scene.robot("tripod_b").robot.parameters["side"] == 50.0
    with pytest.raises(SceneError, match=r"robots given for \['tripod_z'\], which the scene does not have"):
        load_scene(CELL, robots={"tripod_z": wider})
    stewart = nominal.robot("stewart").robot
    with pytest.raises(SceneError, match="the robot given for 'tripod_a' was read from .*6ups.toml"):
        load_scene(CELL, robots={"tripod_a": stewart})


def test_with_numbers_copies():
    """with_numbers leaves the data it was given as it was."""
    data, _ = read_scene_data(CELL)
    out = with_numbers(data, {"obstacles.rock.pose.translation[0]": 0.0})
    assert data["obstacles"][-1]["pose"]["translation"][0] == 0.5
    assert out["obstacles"][-1]["pose"]["translation"][0] == 0.0
