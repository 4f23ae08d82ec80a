"""Tests of planner.playback's pages in a real headless Chromium, with the network blocked."""

from __future__ import annotations

import io

import numpy as np
import pytest
from chromium import launch
from scipy.spatial.transform import Rotation

from planner.playback import Keyframes, LiveViewer, VisualShape, record_scene, write_html

FPS = 30.0
# three.js stores key times and values as float32; 1e-6 leaves room for that rounding.
BROWSER_TOL = 1e-6

pytestmark = pytest.mark.slow


def _keyframes(paths: list[str], seed: int) -> Keyframes:
    """Moves every 0.5 s (15 frames at 30 fps) from t = 1 s to 5 s: on the frame grid."""
    rng = np.random.default_rng(seed)
    times = 1.0 + 0.5 * np.arange(9)
    poses = {}
    for path in paths:
        R = Rotation.random(random_state=rng)
        p = rng.uniform(-1.0, 1.0, 3)
        Ts = []
        for _ in times:
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R.as_matrix(), p
            Ts.append(T)
            R = Rotation.from_rotvec(rng.uniform(-0.3, 0.3, 3)) * R
            p = p + rng.uniform(-0.15, 0.15, 3)
        poses[path] = np.array(Ts)
    return Keyframes(times, poses)


def _shapes() -> list[VisualShape]:
    shapes = [VisualShape.box("obstacles/red_block", (0.6, 0.6, 0.6), (1.0, 0.0, 0.0, 1.0))]
    for r in range(1, 4):
        base = f"robots/tripod{r}"
        shapes += [
            VisualShape.cylinder(f"{base}/leg1_inner", 0.02, 0.4, (0.2, 0.4, 0.9, 1.0)),
            VisualShape.capsule(f"{base}/leg1_outer", 0.015, 0.3, (0.9, 0.9, 0.2, 1.0)),
            VisualShape.sphere(f"{base}/joint", 0.04, (0.1, 0.8, 0.1, 1.0)),
            VisualShape.frame(f"{base}/platform_frame", 0.15),
        ]
    shapes.append(VisualShape.line("paths/tripod1", [[0, 0, 0], [0.5, 0.5, 0.2], [1, 0, 0.4]]))
    return shapes


ANIMATED = [f"robots/tripod{r}/{n}" for r in range(1, 4) for n in ("leg1_inner", "leg1_outer")]


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for the module; skips with the reason when it is unavailable."""
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    with sync_api.sync_playwright() as p:
        b = launch(p)
        yield b
        b.close()


@pytest.fixture(scope="module")
def scene():
    """Shapes and keyframes of three moving robots and a red block."""
    return _shapes(), _keyframes(ANIMATED, seed=7)


@pytest.fixture(scope="module")
def page(browser, scene, tmp_path_factory):
    """The exported page opened from file:// with every other URL aborted."""
    shapes, keyframes = scene
    html = record_scene(shapes, None, keyframes, fps=FPS)
    path = write_html(tmp_path_factory.mktemp("html") / "scene.html", html)
    page = browser.new_page(viewport={"width": 800, "height": 600})
    requested: list[str] = []
    errors: list[str] = []
    page.on("request", lambda request: requested.append(request.url))
    page.on("pageerror", lambda error: errors.append(str(error)))

    def only_files(route):
        if route.request.url.startswith("file://"):
            route.continue_()
        else:
            route.abort()

    page.route("**/*", only_files)
    page.goto(path.as_uri())
    page.wait_for_function(
        f"window.viewer !== undefined && viewer.animator.actions.length == {len(ANIMATED)}",
        timeout=20_000,
    )
    page.requested = requested  # type: ignore[attr-defined]
    page.errors = errors  # type: ignore[attr-defined]
    yield page
    page.close()


_HAS_PATH = """(paths) => paths.map((path) => {
    let node = viewer.scene_tree.children["meshcat"];
    for (const name of path.split("/")) { node = node === undefined ? undefined : node.children[name]; }
    return node !== undefined;
})"""

# Pause, seek to each time and read each shape's matrix relative to the meshcat root
# (the three.js scene above it is rotated -90 deg about X to make +Z point up).
_SEEK_POSES = """([paths, times]) => {
    const find = (path) => {
        let node = viewer.scene_tree.children["meshcat"];
        for (const name of path.split("/")) { node = node.children[name]; }
        return node.object;
    };
    const root = viewer.scene_tree.children["meshcat"].object;
    viewer.animator.pause();
    const out = [];
    for (const t of times) {
        viewer.animator.seek(t);
        viewer.scene.updateMatrixWorld(true);
        const inv = root.matrixWorld.clone().invert();
        out.push(paths.map((p) => {
            const o = find(p);
            return {
                relative: Array.from(inv.clone().multiply(o.matrixWorld).elements),
                world: Array.from(o.matrixWorld.elements),
            };
        }));
    }
    return out;
}"""


def _matrix(elements: list[float]) -> np.ndarray:
    return np.array(elements).reshape(4, 4).T  # three.js stores matrices column-major


def test_page_loads_offline_with_every_shape(page, scene):
    """From file:// with the network blocked, the scene graph holds every shape path."""
    shapes, _ = scene
    assert page.requested and all(url.startswith("file://") for url in page.requested)
    assert page.errors == []
    paths = [s.path for s in shapes] + [f"{s.path}/geometry" for s in shapes]
    assert all(page.evaluate(_HAS_PATH, paths))
    assert page.evaluate(_HAS_PATH, ["robots/not_a_shape"]) == [False]


def test_animation_duration_equals_trajectory_duration(page, scene):
    """The viewer's animation lasts exactly times[-1] - times[0] seconds."""
    _, keyframes = scene
    assert page.evaluate("viewer.animator.duration") == pytest.approx(keyframes.duration, abs=1e-12)
    assert keyframes.duration == 4.0


def test_seek_reproduces_the_interpolated_poses(page, scene):
    """After seek(t), each shape's pose is the keyframe interpolation at times[0] + t."""
    _, keyframes = scene
    seek = [0.0, 0.37, 1.0, 1.25, 2.0 + 1 / 60, 3.5, 3.99, 4.0]
    result = page.evaluate(_SEEK_POSES, [ANIMATED, seek])
    expected = keyframes.at(keyframes.times[0] + np.array(seek))
    R_scene = np.eye(4)
    R_scene[:3, :3] = Rotation.from_euler("x", -90, degrees=True).as_matrix()
    for i, t in enumerate(seek):
        for j, path in enumerate(ANIMATED):
            T = expected[path][i]
            got = _matrix(result[i][j]["relative"])
            np.testing.assert_allclose(got, T, atol=BROWSER_TOL, err_msg=f"{path} at t = {t}")
            world = _matrix(result[i][j]["world"])
            np.testing.assert_allclose(world, R_scene @ T, atol=BROWSER_TOL)
    # The keyframes themselves are reached at their times.
    result = page.evaluate(_SEEK_POSES, [ANIMATED[:1], [2.5]])
    got = _matrix(result[0][0]["relative"])
    np.testing.assert_allclose(got, keyframes.poses[ANIMATED[0]][5], atol=BROWSER_TOL)


def test_cylinder_axis_is_the_shape_z_axis(page, scene):
    """A cylinder's three.js axis (+Y of its geometry) lies along its shape's +Z axis."""
    _, keyframes = scene
    path = "robots/tripod2/leg1_inner"
    result = page.evaluate(_SEEK_POSES, [[path, f"{path}/geometry"], [1.5]])
    T_shape = _matrix(result[0][0]["relative"])
    T_geometry = _matrix(result[0][1]["relative"])
    np.testing.assert_allclose(T_geometry[:3, 1], T_shape[:3, 2], atol=BROWSER_TOL)
    np.testing.assert_allclose(T_shape, keyframes.at([2.5])[path][0], atol=BROWSER_TOL)


def test_screenshot_shows_the_scene(page):
    """A screenshot is not blank: pixel values vary and the red block is visible."""
    from matplotlib import image

    page.evaluate("viewer.animator.pause(); viewer.animator.seek(0); viewer.set_dirty();")
    page.wait_for_timeout(300)
    pixels = image.imread(io.BytesIO(page.screenshot()), format="png")[..., :3]
    assert pixels.std() > 0.05
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    red = (r > 0.35) & (g < 0.15) & (b < 0.15)
    assert red.mean() > 0.005, f"only {red.mean():.4%} red pixels"


def test_live_viewer_page_shows_the_scene(browser, scene):
    """A browser on the live viewer's URL receives the scene and its animation."""
    shapes, keyframes = scene
    with LiveViewer() as viewer:
        viewer.show(shapes, None, keyframes, fps=FPS)
        origin = viewer.url.split("/static/")[0]
        page = browser.new_page(viewport={"width": 640, "height": 480})
        requested: list[str] = []
        page.on("request", lambda request: requested.append(request.url))

        def only_viewer(route):
            if route.request.url.startswith(origin + "/"):
                route.continue_()
            else:
                route.abort()

        page.route("**/*", only_viewer)
        try:
            page.goto(viewer.url)
            page.wait_for_function(
                f"window.viewer !== undefined && viewer.animator.actions.length == {len(ANIMATED)}",
                timeout=20_000,
            )
            assert all(page.evaluate(_HAS_PATH, [s.path for s in shapes]))
            assert page.evaluate("viewer.animator.duration") == pytest.approx(keyframes.duration)
            result = page.evaluate(_SEEK_POSES, [ANIMATED[:1], [1.0]])
            np.testing.assert_allclose(
                _matrix(result[0][0]["relative"]),
                keyframes.at([2.0])[ANIMATED[0]][0],
                atol=BROWSER_TOL,
            )
        finally:
            page.close()
    assert requested and all(url.startswith(origin + "/") for url in requested)
