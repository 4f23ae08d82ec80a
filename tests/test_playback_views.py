"""How views are framed and what `parakin show` draws: camera choice, [view], labels, legend, invalid robots."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from planner import load_scene
from planner.commands.cli import main
from planner.exceptions import SceneError
from planner.playback import animation_view, scene_snapshot, scene_visuals
from planner.playback.framing import Box, choose_camera, grid_cell, mattering
from planner.playback.scene_show import GHOST_ALPHA, INVALID_COLOR, bounds_wire
from planner.playback.scene_view import framed

SCENES = Path(__file__).resolve().parent.parent / "scenes"


def _scene_copy(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    """A modified shipped scene in ``tmp_path``, with the meshes it names beside it."""
    shutil.copytree(SCENES / "meshes", tmp_path / "meshes", dirs_exist_ok=True)
    path = tmp_path / name
    path.write_text(text)
    return path


def _view_of(name: str):
    scene = load_scene(SCENES / name)
    shapes, static, keyframes = scene_visuals(scene)
    return scene, framed(shapes, static, keyframes), animation_view(scene, None, shapes, static, keyframes)


def test_the_two_deltas_are_seen_side_by_side():
    """delta-pair is seen from 30 deg above, from a side where the line between the two Deltas crosses the view."""
    _, box, view = _view_of("delta-pair.toml")
    d = view.camera.direction
    a, b = (np.mean([bx.centre for bx in box.robots[n]], axis=0) for n in ("delta_a", "delta_b"))
    v = b - a
    assert np.linalg.norm(np.cross(v, d)) / np.linalg.norm(v) > 0.9  # not one behind the other
    assert view.camera.elevation == pytest.approx(math.radians(30))
    assert d[2] == pytest.approx(0.5)


def test_the_tripod_cell_plate_is_not_seen_edge_on():
    """From the chosen side every plate piece shows at least half its area (sin 30 deg), and no robot is hidden."""
    _, box, view = _view_of("tripod-cell.toml")
    d = view.camera.direction
    plates = [b for b, _ in mattering(box) if b.half[2] < 0.02]
    assert len(plates) == 5
    for b in plates:
        assert b.projected_area(d) >= 0.5 * b.largest_area() - 1e-9
    eye = view.camera.target + 5.0 * d
    opaque = [b for b, solid in box.obstacles if solid]
    for name, boxes in box.robots.items():
        centre = np.mean([b.centre for b in boxes], axis=0)
        assert not any(b.hit_by(eye, centre) for b in opaque), name


def test_the_framed_box_holds_every_robot_and_nearby_obstacle():
    """The corners handed to the page enclose every robot shape and every obstacle that matters."""
    _, box, view = _view_of("stewart-window.toml")
    lo, hi = view.camera.corners.min(axis=0), view.camera.corners.max(axis=0)
    for b in [b for bs in box.robots.values() for b in bs] + [b for b, _ in mattering(box)]:
        blo, bhi = b.aabb()
        assert np.all(blo >= lo - 1e-9) and np.all(bhi <= hi + 1e-9)


def test_a_scene_view_table_fixes_the_camera(tmp_path):
    """[view] azimuth / elevation / distance, or position and target, are taken as given."""
    text = (SCENES / "tripod-cell.toml").read_text()
    path = _scene_copy(tmp_path, text.replace("[planning]", "[view]\nazimuth = 90\nelevation = 45\ndistance = 3.0\n\n"
                                                          "[planning]"))
    shapes, static, kf = scene_visuals(scene := load_scene(path))
    cam = choose_camera(framed(shapes, static, kf), scene.view)
    np.testing.assert_allclose(cam.direction, [0.0, math.cos(math.pi / 4), math.sin(math.pi / 4)], atol=1e-12)
    assert cam.distance == 3.0
    path.write_text(text.replace("[planning]", "[view]\ntarget = [0.5, 0.5, 0.3]\nposition = [0.5, -1.5, 1.3]\n\n"
                                 "[planning]"))
    scene = load_scene(path)
    cam = choose_camera(framed(shapes, static, kf), scene.view)
    np.testing.assert_allclose(cam.target, [0.5, 0.5, 0.3])
    np.testing.assert_allclose(cam.target + cam.distance * cam.direction, [0.5, -1.5, 1.3], atol=1e-12)


@pytest.mark.parametrize(("table", "match"), [
    ("elevation = 90", r"view\.elevation: expected an elevation strictly between -90 and 90 deg, got 90"),
    ("position = [1, 2, 3]\nazimuth = 10", r"view\.position: give either position, or azimuth"),
    ("distance = 0", r"view\.distance: expected a number in \(0, 1e\+06\] \(size\), got 0"),
    ("zoom = 2", r"view\.zoom: unknown key 'zoom'; accepted here: azimuth, distance, elevation, position, target"),
])
def test_a_bad_view_table_is_refused_with_its_place(tmp_path, table, match):
    """Each malformed [view] entry is an error naming the key, the value and what is accepted."""
    path = _scene_copy(tmp_path, (SCENES / "tripod-cell.toml").read_text().replace(
        "[planning]", f"[view]\n{table}\n\n[planning]"))
    with pytest.raises(SceneError, match=match):
        load_scene(path)


def test_grid_cells_are_round_numbers_near_a_tenth_of_the_scene():
    """The grid spacing is 1, 2 or 5 times a power of ten, within a factor 2.5 of a tenth of the largest side."""
    for side in (0.07, 0.5, 1.3, 2.0, 4.4, 17.0, 63.0):
        corners = Box(np.zeros(3), np.eye(3), np.array([side / 2, side / 4, side / 8])).corners()
        cell = grid_cell(corners)
        mantissa = cell / 10 ** math.floor(math.log10(cell) + 1e-9)
        assert round(mantissa, 9) in (1.0, 2.0, 5.0)
        assert 0.4 <= cell / (side / 10) <= 2.5


def test_show_draws_every_robot_at_its_start_and_goal():
    """tripod-cell's snapshot: each robot at start (solid) and goal (faint), bounds, labels, all valid."""
    scene = load_scene(SCENES / "tripod-cell.toml")
    snap = scene_snapshot(scene)
    paths = {s.path: s for s in snap.shapes}
    for r in scene.robots:
        start = [p for p in paths if p.startswith(f"robots/{r.name}/start/") and "/frames/" not in p]
        goal = [p for p in paths if p.startswith(f"robots/{r.name}/goal/") and "/frames/" not in p]
        assert start and len(start) == len(goal)
        assert all(paths[p].color[3] == r.color[3] for p in start)
        assert all(paths[p].color[3] == GHOST_ALPHA for p in goal)
        assert f"bounds/{r.name}" in paths
    assert {lb.text for lb in snap.view.labels} == {n for r in scene.robots for n in (r.name, f"{r.name} goal")}
    assert all(r[w]["valid"] for r in snap.report["robots"] for w in ("start", "goal"))


def test_show_marks_an_invalid_robot_red_with_its_reason(tmp_path, capsys):
    """A box on tripod_a's start: drawn red there, its label says why, `show` prints it and exits 1."""
    text = (SCENES / "tripod-cell.toml").read_text() + """
[[obstacles]]
name = "intruder"
shape = "box"
size = [0.05, 0.05, 0.05]
pose = { translation = [0.05, 0.30, 0.23] }
"""
    path = _scene_copy(tmp_path, text, "bad.toml")
    snap = scene_snapshot(load_scene(path))
    red = [s for s in snap.shapes if s.path.startswith("robots/tripod_a/start/") and "/frames/" not in s.path]
    assert red and all(s.color[:3] == INVALID_COLOR for s in red)
    label = next(lb for lb in snap.view.labels if lb.text == "tripod_a")
    assert label.alarm and label.detail.startswith("start INVALID: collision: tripod_a/")
    assert "touches intruder" in label.detail
    ok = [s for s in snap.shapes if s.path.startswith("robots/tripod_b/start/") and "/frames/" not in s.path]
    assert all(s.color[:3] != INVALID_COLOR for s in ok)
    html = tmp_path / "bad.html"
    assert main(["show", str(path), "--html", str(html)]) == 1
    out = capsys.readouterr().out
    assert "tripod_a     start INVALID" in out and "touches intruder" in out
    assert html.stat().st_size > 100_000


def test_show_at_goal_draws_only_the_goals():
    """--at goal: one solid copy of each robot, at its goal."""
    snap = scene_snapshot(load_scene(SCENES / "delta-pair.toml"), "goal")
    assert not any("/start/" in s.path for s in snap.shapes)
    assert all(s.color[3] == 1.0 for s in snap.shapes if "/goal/" in s.path)


def test_the_bounds_wire_runs_along_the_twelve_edges():
    """The bounds polyline of tripod_b (turned 180 deg) visits the 8 corners of its box and covers its 12 edges."""
    scene = load_scene(SCENES / "tripod-cell.toml")
    r = scene.robot("tripod_b")
    pts = bounds_wire(r)
    lo = np.array([r.bounds[f"platform.{c}"][0] for c in "xyz"]) * r.scale
    hi = np.array([r.bounds[f"platform.{c}"][1] for c in "xyz"]) * r.scale
    corners = [np.array([a[0], b[1], c[2]]) for a in (lo, hi) for b in (lo, hi) for c in (lo, hi)]
    world = [r.T_world_base[:3, :3] @ c + r.T_world_base[:3, 3] for c in corners]
    index = [int(np.argmin([np.linalg.norm(p - w) for w in world])) for p in pts]
    assert all(np.linalg.norm(p - world[i]) < 1e-12 for p, i in zip(pts, index, strict=True))
    edges = {frozenset(e) for e in zip(index[:-1], index[1:], strict=True)}
    assert len(edges) == 12 and all(bin(a ^ b).count("1") == 1 for a, b in map(tuple, edges))
