"""Views in a real headless Chromium: the framed camera, labels and legend in the DOM, the clock, the live page."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest
from chromium import launch

from planner import load_scene
from planner.commands.cli import main
from planner.playback import Keyframes, LiveViewer, ViewSpec, VisualShape, choose_camera, record_scene, write_html
from planner.playback.framing import Framed, shape_box
from planner.playback.overlay import Label

pytestmark = pytest.mark.slow

SCENES = Path(__file__).resolve().parent.parent / "scenes"
VIEWPORT = {"width": 1024, "height": 768}


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for the module; skips with the reason when it is unavailable."""
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    with sync_api.sync_playwright() as p:
        b = launch(p)
        yield b
        b.close()


def _open(browser, url: str):
    page = browser.new_page(viewport=VIEWPORT)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url)
    page.wait_for_function("window.parakinOverlay && parakinOverlay.applied", timeout=30_000)
    page.wait_for_timeout(300)
    page.errors = errors  # type: ignore[attr-defined]
    return page


def _pixels(page):
    from matplotlib import image

    return image.imread(io.BytesIO(page.screenshot()), format="png")[..., :3]


# meshcat's world (z up) in three.js (y up)
_THREE = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def test_show_html_frames_the_scene_with_labels_and_legend(browser, tmp_path, capsys):
    """tripod-cell's `show --html`: the scene's objects cover >= 25 % of the frame, seen from where the view
    says, every robot's label and the legend in the page."""
    html = tmp_path / "show.html"
    assert main(["show", str(SCENES / "tripod-cell.toml"), "--html", str(html)]) == 0
    capsys.readouterr()
    page = _open(browser, html.as_uri())
    assert page.errors == []
    scene = _pixels(page)
    page.evaluate("viewer.scene_tree.children['meshcat'].object.visible = false; viewer.set_dirty();")
    page.wait_for_timeout(300)
    background = _pixels(page)
    covered = float(np.mean(np.abs(scene - background).max(axis=-1) > 0.02))
    assert covered >= 0.25, f"the scene covers only {covered:.1%} of the frame"
    labels = page.evaluate("Array.from(document.querySelectorAll('.parakin-label')).map(e => e.textContent)")
    for name in ("tripod_a", "tripod_b", "stewart"):
        assert any(t.startswith(name + "start: valid") for t in labels), labels
        assert any(t.startswith(name + " goalgoal: valid") for t in labels), labels
    legend = page.evaluate("document.querySelector('.parakin-legend').textContent")
    assert "tripod_a: 3sps-paper" in legend and "grid: 0.2 m squares" in legend
    spec = page.evaluate("viewer.scene_tree.children['parakin'].object.parakin_view.camera")
    camera = page.evaluate("""(() => { const c = viewer.camera.position, t = viewer.controls.target;
        return [[c.x, c.y, c.z], [t.x, t.y, t.z], viewer.camera.fov]; })()""")
    eye, target, fov = np.array(camera[0]), np.array(camera[1]), camera[2]
    d = _THREE @ spec["direction"]
    np.testing.assert_allclose((eye - target) / np.linalg.norm(eye - target), d, atol=1e-9)
    assert abs((target - _THREE @ spec["target"]) @ d) < 1e-9  # centring moves the target across the view only
    assert fov == 45
    page.close()


def test_the_framed_corners_are_all_in_the_window(browser, tmp_path):
    """After the page fits its camera, every corner of the framed box projects inside the window."""
    shapes = [VisualShape.box("obstacles/slab", (2.0, 0.5, 0.1), (0.5, 0.5, 0.5, 1.0)),
              VisualShape.sphere("robots/r/frames/base", 0.05, (0.2, 0.4, 0.8, 1.0))]
    static = {"obstacles/slab": np.eye(4), "robots/r/frames/base": np.eye(4)}
    static["robots/r/frames/base"][:3, 3] = [0.8, 0.0, 0.4]
    boxes = Framed({"r": [shape_box(shapes[1], static["robots/r/frames/base"])]},
                   [(shape_box(shapes[0], static["obstacles/slab"]), True)], [])
    view = ViewSpec(choose_camera(boxes), "slab", "m", 0.2, (Label("r", "robots/r/frames/base", "#3366cc"),))
    path = write_html(tmp_path / "slab.html", record_scene(shapes, static, None, view=view))
    page = _open(browser, path.as_uri())
    ndc = page.evaluate("""(corners) => corners.map((c) => {
        const p = viewer.camera.position.clone().set(c[0], c[2], -c[1]);
        viewer.camera.updateMatrixWorld(); p.project(viewer.camera); return [p.x, p.y, p.z]; })""",
                        view.camera.corners.tolist())
    ndc = np.array(ndc)
    assert np.all(np.abs(ndc[:, :2]) <= 0.91) and np.all(ndc[:, 2] < 1)
    assert np.max(np.abs(ndc[:, :2])) > 0.85  # fitted, not just somewhere inside
    page.close()


def test_the_clock_reads_the_time_and_step_while_playing(browser, tmp_path):
    """The readout shows the animation's time and the step reached: after seek(t), "t = ... step k / n"."""
    times = np.array([0.0, 0.5, 1.25, 2.0, 4.0])
    poses = np.tile(np.eye(4), (len(times), 1, 1))
    poses[:, 0, 3] = times / 4
    shape = VisualShape.box("robots/r/block", (0.1, 0.1, 0.1), (0.2, 0.4, 0.8, 1.0))
    frame = VisualShape.frame("robots/r/frames/base", 0.1)
    keyframes = Keyframes(times, {"robots/r/block": poses})
    boxes = Framed({"r": [shape_box(shape, p) for p in poses]}, [], [])
    view = ViewSpec(choose_camera(boxes), "clock", "m", 0.1, (Label("r", "robots/r/frames/base", "#3366cc"),),
                    step_times=tuple(times))
    path = write_html(tmp_path / "clock.html",
                      record_scene([shape, frame], {"robots/r/frames/base": np.eye(4)}, keyframes, view=view))
    page = _open(browser, path.as_uri())
    for t, step in ((0.0, 0), (0.7, 1), (1.25, 2), (3.9, 3), (4.0, 4)):
        page.evaluate(f"viewer.animator.pause(); viewer.animator.seek({t}); viewer.set_dirty();")
        page.wait_for_timeout(120)
        text = page.evaluate("document.querySelector('.parakin-clock').textContent")
        assert text == f"t = {t:.2f} / 4.00 s   step {step} / 4", text
    page.evaluate("viewer.animator.seek(0); viewer.animator.play();")
    page.wait_for_timeout(400)
    later = page.evaluate("document.querySelector('.parakin-clock').textContent")
    assert later != "t = 0.00 / 4.00 s   step 0 / 4"  # it moves while playing
    page.close()


def test_the_live_viewer_page_has_the_same_view(browser):
    """The live viewer's page applies the view: camera fitted, labels and legend drawn."""
    scene = load_scene(SCENES / "delta-pair.toml")
    from planner.playback import animation_view, scene_visuals

    shapes, static, keyframes = scene_visuals(scene)
    view = animation_view(scene, None, shapes, static, keyframes)
    with LiveViewer() as viewer:
        viewer.show(shapes, static, keyframes, view=view)
        page = _open(browser, viewer.url)
        try:
            labels = page.evaluate("Array.from(document.querySelectorAll('.parakin-label')).map(e => e.textContent)")
            assert sorted(labels) == ["delta_a", "delta_b"]
            legend = page.evaluate("document.querySelector('.parakin-legend').textContent")
            assert "grid: 0.2 m squares" in legend
            d = page.evaluate("""(() => { const c = viewer.camera.position, t = viewer.controls.target;
                const v = [c.x - t.x, c.y - t.y, c.z - t.z], n = Math.hypot(...v); return v.map(x => x / n); })()""")
            np.testing.assert_allclose(d, _THREE @ view.camera.direction, atol=1e-9)
            assert math.degrees(math.asin(view.camera.direction[2])) == pytest.approx(30)
        finally:
            page.close()
