"""Tests of scene files: the shipped scenes load, and bad scenes give clear errors."""

from pathlib import Path

import pytest

from planner import load_scene
from planner.exceptions import SceneError

SCENES = Path(__file__).resolve().parent.parent / "scenes"

GOOD = """
name = "mini"
length_unit = "m"
[[robots]]
name = "a"
model = "3sps-paper"
scale = 0.01
[robots.bounds]
"platform.x" = [-5, 40]
"platform.y" = [5, 45]
"platform.z" = [15, 45]
[robots.task]
start = { "platform.x" = 14, "platform.y" = 25, "platform.z" = 30 }
goal = { "platform.x" = 16, "platform.y" = 24, "platform.z" = 37 }
[[robots]]
name = "b"
model = "3sps-paper"
scale = 0.01
base = { translation = [2.0, 0, 0] }
[robots.bounds]
"platform.x" = [-5, 40]
"platform.y" = [5, 45]
"platform.z" = [15, 45]
[[obstacles]]
name = "box"
shape = "box"
size = [0.1, 0.1, 0.1]
pose = { translation = [1.0, 1.0, 0.05] }
"""


def _write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _replace(old: str, new: str) -> str:
    assert old in GOOD, old
    return GOOD.replace(old, new, 1)


@pytest.mark.parametrize("name", sorted(p.name for p in SCENES.glob("*.toml")))
def test_shipped_scenes_load(name):
    """Every shipped scene file loads into a Scene with at least one robot and one task."""
    scene = load_scene(SCENES / name)
    assert scene.robots and any(r.task for r in scene.robots)
    assert len(scene.sha256) == 64


def test_good_scene_loads(tmp_path):
    """The minimal scene of these tests loads with its units, scale and obstacle."""
    scene = load_scene(_write(tmp_path, GOOD))
    assert [r.name for r in scene.robots] == ["a", "b"]
    assert scene.robots[0].scale == 0.01 and scene.robots[1].task is None
    assert scene.obstacles[0].size == (0.1, 0.1, 0.1)


BAD = [
    ("unknown robot", _replace('model = "3sps-paper"', 'model = "tripodd"'),
     r"robots\[0\]\.model: unknown robot 'tripodd': library robots: 3rpr, .*; or give a robot file \(\.toml\)"),
    ("missing robot file", _replace('model = "3sps-paper"', 'model = "robots/none.toml"'),
     r"robots\[0\]\.model: robot file .*none\.toml' not found"),
    ("missing mesh file", GOOD + '[[obstacles]]\nname = "rock"\nshape = "mesh"\nfile = "rock.stl"\n',
     r"obstacles\[1\]\.file: mesh file .*rock\.stl' not found"),
    ("mesh format", GOOD + '[[obstacles]]\nname = "rock"\nshape = "mesh"\nfile = "rock.dae"\n',
     r"obstacles\[1\]\.file: unsupported mesh format '\.dae'; accepted: \.stl, \.obj, \.ply"),
    ("nan pose", _replace("translation = [2.0, 0, 0]", "translation = [nan, 0, 0]"),
     r"robots\[1\]\.base\.translation\[0\]: expected a finite number, got nan"),
    ("goal out of bounds", _replace('"platform.z" = 37', '"platform.z" = 99'),
     r"robots\[0\]\.task\.goal\.\"platform\.z\": value 99 is outside the bounds \[15, 45\]"),
    ("bases overlap", _replace("translation = [2.0, 0, 0]", "translation = [0.1, 0, 0]"),
     r"robots\[1\]\.base: the base of robot 'b' overlaps the base of 'a'"),
    ("unknown field", _replace('name = "box"', 'name = "box"\ncolour = "red"'),
     r"obstacles\[0\]\.colour: unknown key 'colour'; accepted here: .*color"),
    ("wrong type", _replace("size = [0.1, 0.1, 0.1]", 'size = "big"'),
     r"obstacles\[0\]\.size: expected 3 numbers, got 'big'"),
    ("unknown shape", _replace('shape = "box"', 'shape = "cone"'),
     r"obstacles\[0\]\.shape: unknown shape 'cone'; accepted: box, cylinder, sphere, capsule, mesh"),
    ("missing bounds", _replace('"platform.x" = [-5, 40]\n', ""),
     r"robots\[0\]\.bounds: missing bounds for operational variables \['platform\.x'\]"),
    ("unit mismatch without scale", _replace("scale = 0.01\n", ""),
     r"robots\[0\]\.scale: robot '3sps-paper' is in 'unit' and the scene in 'm': give `scale`"),
    ("duplicate robot", _replace('name = "b"', 'name = "a"'), r"robots\[1\]\.name: duplicate robot name 'a'"),
    ("negative size", _replace("size = [0.1, 0.1, 0.1]", "size = [0.1, -0.1, 0.1]"),
     r"obstacles\[0\]\.size\[1\]: expected a number in \(0, 1e\+06\] \(size\), got -0.1"),
    ("unknown limit", _replace("scale = 0.01\n", 'scale = 0.01\nlimits = { "leg9_p.z" = [1, 2] }\n'),
     r"robots\[0\]\.limits\.\"leg9_p\.z\": not a joint variable"),
    ("syntax error", GOOD + "[[robots]\n", r"scene\.toml: TOML syntax error"),
]


@pytest.mark.parametrize(("what", "text", "match"), BAD, ids=[b[0] for b in BAD])
def test_bad_scene_gives_a_clear_error(tmp_path, what, text, match):
    """Each malformed scene raises SceneError naming the file, the key path and the value."""
    path = _write(tmp_path, text)
    with pytest.raises(SceneError, match=match) as info:
        load_scene(path)
    assert str(info.value).startswith(str(path))


def test_empty_mesh_is_rejected(tmp_path):
    """A mesh obstacle whose file holds no triangles is rejected when the geometry is built."""
    from planner import SceneChecker

    (tmp_path / "empty.stl").write_text("solid empty\nendsolid empty\n")
    path = _write(tmp_path, GOOD + '[[obstacles]]\nname = "rock"\nshape = "mesh"\nfile = "empty.stl"\n')
    scene = load_scene(path)
    with pytest.raises(SceneError, match=r"empty\.stl"):
        SceneChecker(scene)


def test_check_json_reports_start_and_goal(capsys):
    """`parakin check --json` on the default scene gives every robot's start and goal as valid, with sigmas."""
    import json

    from planner.commands.cli import main

    assert main(["check", str(SCENES / "tripod-cell.toml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {r["name"] for r in out["robots"]} == {"tripod_a", "tripod_b", "stewart"}
    for r in out["robots"]:
        for which in ("start", "goal"):
            assert r[which]["valid"] is True and r[which]["reasons"] == []
            assert set(r[which]["sigma"]) == {"N", "A", "B"} and r[which]["clearance"] > 0
