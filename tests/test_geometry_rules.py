"""The documented collision geometry rules: whose radius is whose, a platform's plate, a link's own mesh."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from planner import load_scene
from planner.geometry import ShapeKind, derive_geometry

ROBOTS = Path(__file__).resolve().parent.parent / "kinematics" / "robots"
SCENES = Path(__file__).resolve().parent.parent / "scenes"

SCENE = """name = "one"
length_unit = "unit"
[[robots]]
name = "r"
model = "robot.toml"
[robots.bounds]
"platform.x" = [-5, 40]
"platform.y" = [5, 45]
"platform.z" = [15, 45]
"""


def _robot(tmp_path: Path, edit) -> object:
    """The paper's 3-SPS with its file edited by ``edit(text)``, alone in a scene; its derived geometry."""
    text = edit((ROBOTS / "3sps-paper.toml").read_text())
    (tmp_path / "robot.toml").write_text(text)
    (tmp_path / "scene.toml").write_text(SCENE)
    sr = load_scene(tmp_path / "scene.toml").robots[0]
    return sr, {ls.shape.name: ls.shape for ls in derive_geometry(sr).shapes}


def _without_leg_radii(text: str) -> str:
    return text.replace('radius = "leg_radius"\n', "")


def test_a_platform_radius_is_its_plate_only(tmp_path):
    """With a radius on the platform only (10 units), the legs' tubes are 3 % of L (1.5 units), not 10."""
    sr, shapes = _robot(tmp_path, lambda t: _without_leg_radii(t).replace("radius = 4.0", "radius = 10.0"))
    L = sr.robot.mechanism.length_scale()
    assert shapes["r/leg1_p/outer"].size[0] == pytest.approx(0.03 * L)
    assert shapes["r/leg1_p/inner"].size[0] == pytest.approx(0.7 * 0.03 * L)
    assert shapes["r/platform"].kind is ShapeKind.SPHERE and shapes["r/platform"].size[0] == pytest.approx(10.0)


def test_a_leg_radius_is_that_legs(tmp_path):
    """A radius on one leg's links only sets those links; the other legs take the default (its first leg's)."""
    sr, shapes = _robot(tmp_path, lambda t: _without_leg_radii(t).replace(
        'joint = "P"\nactive = true\nstroke = ["stroke_min", "stroke_max"]\n',
        'joint = "P"\nactive = true\nstroke = ["stroke_min", "stroke_max"]\nradius = 2.5\n', 1))
    assert shapes["r/leg1_p/outer"].size[0] == pytest.approx(2.5)
    # leg1_p is the first serial link with a radius: it is the default of the links without one
    assert shapes["r/leg2_p/outer"].size[0] == pytest.approx(2.5)
    sr2, shapes2 = _robot(tmp_path, lambda t: _without_leg_radii(t))
    assert shapes2["r/leg2_p/outer"].size[0] == pytest.approx(0.03 * sr2.robot.mechanism.length_scale())


def test_a_link_mesh_replaces_its_derived_shapes(tmp_path):
    """A platform with a mesh is that mesh (scaled to the scene) and no sphere; the legs keep their tubes."""
    shutil.copyfile(SCENES / "meshes" / "rock.stl", tmp_path / "rock.stl")
    sr, shapes = _robot(tmp_path, lambda t: t.replace('operational = ["x", "y", "z"]\nradius = 4.0',
                                                      'operational = ["x", "y", "z"]\nmesh = "rock.stl"'))
    assert "r/platform" not in shapes
    mesh = shapes["r/platform/mesh"]
    assert mesh.kind is ShapeKind.MESH and "r/leg1_p/inner" in shapes
    import trimesh

    raw = trimesh.load(tmp_path / "rock.stl")
    np.testing.assert_allclose(np.ptp(mesh.mesh.vertices, axis=0), np.ptp(raw.vertices, axis=0) * sr.scale)


def test_a_missing_link_mesh_names_robot_link_and_file(tmp_path):
    """A mesh file that is not there is a collision-geometry error naming the robot, the link and the path."""
    from planner.exceptions import CollisionGeometryError

    with pytest.raises(CollisionGeometryError, match=r"robot 'r', link 'platform': mesh: .*nowhere\.stl"):
        _robot(tmp_path, lambda t: t.replace('radius = 4.0', 'mesh = "nowhere.stl"'))
