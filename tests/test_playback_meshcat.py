"""Tests of planner.playback's meshcat modules without a browser: recording, resampling, errors, files, server."""

from __future__ import annotations

import base64
import json
import os
import re
import select
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import umsgpack
from scipy.spatial.transform import Rotation

from planner.exceptions import PlannerError
from planner.playback import (
    AnimationError,
    Keyframes,
    LiveViewer,
    ShapeKind,
    ViewerError,
    VisualShape,
    frame_times,
    meshcat_html,
    record,
    record_scene,
    write_html,
)

EXACT = 1e-9  # tolerance for values that go through float64 only

REPO = Path(__file__).resolve().parents[1]


def _pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def _random_keyframes(paths: list[str], times: np.ndarray, seed: int = 0, max_step: float = 0.8) -> Keyframes:
    """Keyframes for `paths` with random rotations (steps up to `max_step` rad) and moves."""
    rng = np.random.default_rng(seed)
    poses = {}
    for path in paths:
        R = Rotation.random(random_state=rng)
        p = rng.uniform(-1.0, 1.0, 3)
        Ts = []
        for _ in times:
            Ts.append(_pose(R.as_matrix(), p))
            R = Rotation.from_rotvec(rng.uniform(-1, 1, 3) * max_step / np.sqrt(3)) * R
            p = p + rng.uniform(-0.2, 0.2, 3)
        poses[path] = np.array(Ts)
    return Keyframes(times, poses)


def _scene_shapes() -> list[VisualShape]:
    return [
        VisualShape.box("obstacles/table", (1.0, 0.6, 0.05), (0.5, 0.3, 0.1, 1.0)),
        VisualShape.cylinder("robots/r1/leg1", 0.02, 0.4, (1.0, 0.0, 0.0, 1.0)),
        VisualShape.capsule("robots/r1/leg2", 0.03, 0.3, (0.0, 1.0, 0.0, 0.5)),
        VisualShape.sphere("robots/r1/joint", 0.05),
        VisualShape.frame("robots/r1/platform_frame", 0.2),
        VisualShape.mesh(
            "robots/r2/platform",
            [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
            [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]],
        ),
        VisualShape.line(
            "paths/r1",
            [[0, 0, 0], [1, 1, 1], [2, 0, 1]],
            point_colors=[[1, 0, 0], [0, 1, 0], [0, 0, 1]],
        ),
        VisualShape("robots/r2/leg1", "cylinder", (0.02, 0.5)),
    ]


def _decode_animation(commands) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """Path -> (times [s] from the start, poses (n, 4, 4), clip duration) from a recording."""
    animations = [c for c in commands if c["type"] == "set_animation"]
    assert len(animations) == 1
    out = {}
    for animation in animations[0]["animations"]:
        clip = animation["clip"]
        tracks = {t["name"]: t for t in clip["tracks"]}
        frames = np.frombuffer(tracks[".position"]["times"].data, "<f8")
        assert np.array_equal(frames, np.frombuffer(tracks[".quaternion"]["times"].data, "<f8"))
        positions = np.frombuffer(tracks[".position"]["values"].data, "<f8").reshape(-1, 3)
        quats_xyzw = np.frombuffer(tracks[".quaternion"]["values"].data, "<f8").reshape(-1, 4)
        Ts = np.tile(np.eye(4), (len(frames), 1, 1))
        Ts[:, :3, 3] = positions
        Ts[:, :3, :3] = Rotation.from_quat(quats_xyzw).as_matrix()
        out[animation["path"]] = (frames / clip["fps"], Ts, clip["duration"])
    return out


def _matrix(command: dict) -> np.ndarray:
    """The 4x4 matrix of a set_transform command (meshcat sends it column-major)."""
    return np.array(command["matrix"]).reshape(4, 4).T


def _html_commands(html: str) -> list[dict]:
    blobs = re.findall(r'^"([A-Za-z0-9+/=]+)",?$', html, re.MULTILINE)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


# --- shapes and keyframes --------------------------------------------------------------


def test_shape_kind_accepts_strings_and_rgb():
    """A kind given as a string becomes the ShapeKind and an RGB colour gets alpha 1."""
    shape = VisualShape("a/b", "sphere", (0.1,), (0.2, 0.4, 0.6))
    assert shape.kind is ShapeKind.SPHERE
    assert shape.color == (0.2, 0.4, 0.6, 1.0)
    assert shape.size == (0.1,)


def test_mesh_arrays_are_read_only_copies():
    """Mesh vertices and faces are copied and cannot be modified through the shape."""
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    shape = VisualShape.mesh("m", v, [[0, 1, 2]])
    v[0, 0] = 5.0
    assert shape.vertices is not None and shape.vertices[0, 0] == 0.0
    with pytest.raises(ValueError, match="read-only"):
        shape.vertices[0, 0] = 1.0


def test_frame_times_cover_duration_exactly():
    """The frame grid steps by 1/fps from 0 and its last sample is exactly the duration."""
    grid = frame_times(10.0, 30.0)
    assert len(grid) == 301 and grid[-1] == 10.0
    np.testing.assert_allclose(np.diff(grid), 1 / 30, atol=EXACT)
    assert frame_times(0.0, 30.0).tolist() == [0.0]
    with pytest.raises(AnimationError, match="fps > 0; got duration 1.0, fps -2"):
        frame_times(1.0, -2)
    grid = frame_times(1.05, 10.0)
    assert len(grid) == 12 and grid[-1] == 1.05
    np.testing.assert_allclose(grid[:11], np.arange(11) / 10.0, atol=EXACT)


def test_keyframes_at_interpolates_linearly_and_by_slerp():
    """Halfway between keyframes the translation is the mean and the rotation is half-way."""
    R0 = Rotation.from_rotvec([0.3, -0.2, 0.1])
    step = Rotation.from_rotvec([0.0, 0.0, 1.2])
    poses = np.array([_pose(R0.as_matrix(), [0, 0, 0]), _pose((step * R0).as_matrix(), [1, 2, 3])])
    kf = Keyframes([1.0, 3.0], {"x": poses})
    T = kf.at([2.0])["x"][0]
    np.testing.assert_allclose(T[:3, 3], [0.5, 1.0, 1.5], atol=EXACT)
    half = Rotation.from_rotvec([0.0, 0.0, 0.6]) * R0
    np.testing.assert_allclose(T[:3, :3], half.as_matrix(), atol=EXACT)
    np.testing.assert_allclose(kf.at([1.0, 3.0])["x"], poses, atol=EXACT)
    assert kf.duration == 2.0


# --- recordings ------------------------------------------------------------------------


def test_recording_and_html_contain_every_shape_path():
    """Every shape path is drawn in the recording and in the commands embedded in the HTML."""
    shapes = _scene_shapes()
    kf = _random_keyframes(["robots/r1/leg1", "robots/r2/platform"], np.linspace(0, 2, 5))
    rec = record(shapes, {"obstacles/table": np.eye(4)}, kf)
    html = rec.html()
    embedded = _html_commands(html)
    assert [c["type"] for c in embedded] == [c["type"] for c in rec.commands]
    assert [c["path"] for c in embedded] == [c["path"] for c in rec.commands]
    for commands in (rec.commands, embedded):
        object_paths = {c["path"] for c in commands if c["type"] == "set_object"}
        posed_paths = {c["path"] for c in commands if c["type"] == "set_transform"}
        for shape in shapes:
            assert f"/meshcat/{shape.path}/geometry" in object_paths
            assert f"/meshcat/{shape.path}" in posed_paths
    # the viewer script, the recorded commands, the overlay (camera, labels, legend, clock)
    assert record_scene(shapes, {"obstacles/table": np.eye(4)}, kf).count("<script") == 3


def test_html_is_self_contained():
    """The page inlines the viewer and loads nothing from elsewhere."""
    html = record_scene(_scene_shapes())
    assert "MeshCat.Viewer" in html
    assert re.search(r"<(script|link|img)[^>]*\b(src|href)=", html) is None
    assert "https://" not in html


def test_geometry_is_sent_once_and_frames_carry_only_transforms():
    """Each shape's geometry is one set_object; the animation holds no geometry."""
    shapes = _scene_shapes()
    kf = _random_keyframes([s.path for s in shapes], np.linspace(0, 10, 11))
    rec = record(shapes, None, kf, fps=30)
    n_objects = sum(c["type"] == "set_object" for c in rec.commands)
    assert n_objects == len(shapes) + 2  # a capsule is a cylinder and two caps
    decoded = _decode_animation(rec.commands)
    assert set(decoded) == {f"/meshcat/{s.path}" for s in shapes}
    for times, _, _ in decoded.values():
        assert len(times) == 301


def test_animation_keyframes_equal_given_poses_at_keyframe_times():
    """With keyframes on the frame grid, the recorded poses equal the given ones there."""
    fps = 30.0
    times = 2.0 + np.arange(9) * 0.5  # every 15 frames, starting at t = 2 s
    paths = ["robots/r1/leg1", "robots/r1/leg2", "robots/r2/platform"]
    kf = _random_keyframes(paths, times, seed=3)
    decoded = _decode_animation(record(_scene_shapes(), None, kf, fps=fps).commands)
    for path in paths:
        t_rec, Ts, duration = decoded[f"/meshcat/{path}"]
        assert duration == pytest.approx(4.0, abs=EXACT)
        assert t_rec[-1] == pytest.approx(4.0, abs=EXACT)
        for k, t in enumerate(times - times[0]):
            (i,) = np.flatnonzero(np.abs(t_rec - t) < EXACT)
            np.testing.assert_allclose(Ts[i], kf.poses[path][k], atol=EXACT)


def test_off_grid_keyframes_are_resampled_by_interpolation():
    """Off-grid keyframes are sampled at the fps grid with Keyframes.at, ends kept exact."""
    times = np.array([0.0, 0.13, 0.71, 1.0, 1.618])
    kf = _random_keyframes(["robots/r1/leg1"], times, seed=5)
    t_rec, Ts, duration = _decode_animation(record(_scene_shapes(), None, kf, fps=25).commands)[
        "/meshcat/robots/r1/leg1"
    ]
    assert duration == pytest.approx(1.618, abs=EXACT)
    np.testing.assert_allclose(t_rec, frame_times(1.618, 25), atol=EXACT)
    np.testing.assert_allclose(Ts, kf.at(t_rec)["robots/r1/leg1"], atol=EXACT)
    np.testing.assert_allclose(Ts[0], kf.poses["robots/r1/leg1"][0], atol=EXACT)
    np.testing.assert_allclose(Ts[-1], kf.poses["robots/r1/leg1"][-1], atol=EXACT)


def test_static_and_initial_poses_are_sent():
    """Static shapes get their pose, animated ones their first keyframe, others identity."""
    shapes = _scene_shapes()
    T_table = _pose(Rotation.from_rotvec([0, 0, 0.4]).as_matrix(), [0.1, 0.2, 0.3])
    kf = _random_keyframes(["robots/r1/leg1"], np.linspace(0, 1, 3))
    rec = record(shapes, {"obstacles/table": T_table}, kf)
    sent = {c["path"]: _matrix(c) for c in rec.commands if c["type"] == "set_transform"}
    np.testing.assert_allclose(sent["/meshcat/obstacles/table"], T_table, atol=EXACT)
    np.testing.assert_allclose(sent["/meshcat/robots/r1/leg1"], kf.poses["robots/r1/leg1"][0])
    np.testing.assert_allclose(sent["/meshcat/robots/r1/joint"], np.eye(4))


def test_cylinder_and_capsule_axes_follow_local_z():
    """Cylinder geometry is turned so three.js' +Y axis lies along the shape's +Z."""
    rec = record(_scene_shapes())
    sent = {c["path"]: _matrix(c) for c in rec.commands if c["type"] == "set_transform"}
    for path in ("robots/r1/leg1", "robots/r1/leg2"):
        R = sent[f"/meshcat/{path}/geometry"][:3, :3]
        np.testing.assert_allclose(R @ [0, 1, 0], [0, 0, 1], atol=EXACT)
    np.testing.assert_allclose(sent["/meshcat/robots/r1/leg2/cap_plus_z"][:3, 3], [0, 0, 0.15])
    np.testing.assert_allclose(sent["/meshcat/robots/r1/leg2/cap_minus_z"][:3, 3], [0, 0, -0.15])


def test_play_and_loop_options():
    """Looping repeats forever, loop=False plays once, no keyframes means no animation."""
    kf = _random_keyframes(["robots/r1/leg1"], np.linspace(0, 1, 3))
    looped = record(_scene_shapes(), None, kf).commands[-1]
    assert looped["type"] == "set_animation"
    assert looped["options"] == {"play": True, "repetitions": float("inf")}
    once = record(_scene_shapes(), None, kf, loop=False, play=False).commands[-1]
    assert once["options"] == {"play": False, "repetitions": 1}
    assert all(c["type"] != "set_animation" for c in record(_scene_shapes()).commands)


def test_colors_reach_the_materials():
    """The RGBA colour becomes the material colour and opacity."""
    rec = record([VisualShape.box("b", (1, 1, 1), (1.0, 0.5, 0.0, 0.25))])
    (obj,) = [c for c in rec.commands if c["type"] == "set_object"]
    (material,) = obj["object"]["materials"]
    assert material["color"] == 0xFF8000
    assert material["opacity"] == 0.25 and material["transparent"] is True


# --- errors ----------------------------------------------------------------------------


def _eye(k: int) -> np.ndarray:
    return np.tile(np.eye(4), (k, 1, 1))


def _nan_poses() -> np.ndarray:
    T = _eye(3)
    T[1, 0, 3] = np.nan
    return T


def _skewed_poses() -> np.ndarray:
    T = _eye(3)
    T[2, 0, 1] = 0.1
    return T


def _mirrored_poses() -> np.ndarray:
    T = _eye(3)
    T[0, 0, 0] = -1.0
    return T


def _bad_row_poses() -> np.ndarray:
    T = _eye(3)
    T[1, 3, 0] = 0.5
    return T


@pytest.mark.parametrize(
    ("times", "poses", "match"),
    [
        ([0.0, 1.0, 1.0], {"a": _eye(3)}, r"strictly increasing; times\[1\] = 1.0"),
        ([0.0, 2.0, 1.0], {"a": _eye(3)}, "strictly increasing"),
        ([0.0], {"a": _eye(1)}, r"expected \(k,\) with k >= 2"),
        ([0.0, np.inf, 5.0], {"a": _eye(3)}, "NaN or inf"),
        ([0.0, 1.0, 2.0], {"a": _eye(2)}, r"shape \(2, 4, 4\); expected \(3, 4, 4\)"),
        ([0.0, 1.0, 2.0], {"a": np.zeros((3, 3, 3))}, r"expected \(3, 4, 4\)"),
        ([0.0, 1.0, 2.0], {"a": _nan_poses()}, r"index \[1\] contain NaN"),
        ([0.0, 1.0, 2.0], {"a": _skewed_poses()}, "index 2 has a rotation block"),
        ([0.0, 1.0, 2.0], {"a": _mirrored_poses()}, "det must be"),
        ([0.0, 1.0, 2.0], {"a": _bad_row_poses()}, r"last row .*expected \[0, 0, 0, 1\]"),
        ([0.0, 1.0, 2.0], {}, "non-empty mapping"),
        ([0.0, 1.0, 2.0], {"/a": _eye(3)}, "empty component"),
    ],
)
def test_bad_keyframes_are_rejected(times, poses, match):
    """Non-monotonic times, non-finite or misshapen or non-rigid poses raise AnimationError."""
    with pytest.raises(AnimationError, match=match):
        Keyframes(np.array(times), poses)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: VisualShape("a", "cone", (1.0,)), r"unknown kind 'cone'; accepted: \['box'"),
        (lambda: VisualShape.box("a", (1.0, 2.0)), r"expected 3 positive finite .*'x', 'y'"),
        (lambda: VisualShape.sphere("a", -1.0), "positive finite"),
        (lambda: VisualShape.cylinder("a", 0.1, np.nan), "positive finite"),
        (lambda: VisualShape.box("a", (1, 1, 1), (1.0, 2.0, 0.0, 1.0)), r"in \[0, 1\]"),
        (lambda: VisualShape.box("", (1, 1, 1)), "non-empty string"),
        (lambda: VisualShape.box("a//b", (1, 1, 1)), "empty component"),
        (lambda: VisualShape.mesh("a", [[0, 0, 0]] * 3, [[0, 1, 3]]), r"span \[0, 3\] but"),
        (lambda: VisualShape.mesh("a", [[0, 0, 0]] * 3, [[0.0, 1.0, 2.0]]), "integer indices"),
        (lambda: VisualShape.line("a", [[0, 0, 0]]), r"expected \(n, 3\) with n >= 2"),
        (lambda: VisualShape.line("a", [[0, 0], [1, 1]]), r"shape \(2, 2\)"),
        (lambda: VisualShape.line("a", np.zeros((2, 3)), point_colors=[[1, 0, 0]]), "vertex_c"),
        (lambda: VisualShape("a", "box", (1, 1, 1), vertices=np.zeros((3, 3))), "no vertices"),
    ],
)
def test_bad_shapes_are_rejected(make, match):
    """Unknown kinds, wrong sizes, colours, paths and mesh data raise AnimationError."""
    with pytest.raises(AnimationError, match=match):
        make()


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (dict(static_poses={"nope": np.eye(4)}), r"unknown shape path\(s\) \['nope'\]; avail"),
        (dict(static_poses={"a": np.eye(3)}), r"static pose of 'a' has shape \(3, 3\)"),
        (dict(static_poses={"a": 2 * np.eye(4)}), "static pose of 'a'"),
        (dict(keyframes=Keyframes([0, 1], {"zz": _eye(2)})), r"keyframes name unknown.*'zz'"),
        (
            dict(static_poses={"a": np.eye(4)}, keyframes=Keyframes([0, 1], {"a": _eye(2)})),
            r"\['a'\] have both a static pose and keyframes",
        ),
        (dict(fps=0), "fps must be a positive finite number, got 0"),
        (dict(fps=float("inf")), "fps must be"),
        (dict(keyframes={"a": _eye(2)}), "keyframes must be a Keyframes instance"),
    ],
)
def test_bad_scene_arguments_are_rejected(args, match):
    """Unknown paths, bad static poses, conflicting poses and bad rates raise AnimationError."""
    shapes = [VisualShape.box("a", (1, 1, 1)), VisualShape.sphere("b", 0.1)]
    with pytest.raises(AnimationError, match=match):
        record(shapes, **args)


def test_duplicate_and_nested_paths_are_rejected():
    """Two shapes may not share a path, nor may one path be an ancestor of another."""
    box = VisualShape.box("robots/r1", (1, 1, 1))
    with pytest.raises(AnimationError, match="'robots/r1' is used by more than one shape"):
        record([box, VisualShape.sphere("robots/r1", 0.1)])
    with pytest.raises(AnimationError, match="'robots/r1' is an ancestor of shape path"):
        record([VisualShape.sphere("robots/r1/leg", 0.1), box])
    record([VisualShape.sphere("robots/r1-leg", 0.1), box])  # a shared name prefix is fine


def test_interpolation_outside_keyframes_is_rejected():
    """Keyframes.at refuses times outside the keyframe span."""
    kf = Keyframes([0.0, 1.0], {"a": _eye(2)})
    with pytest.raises(AnimationError, match=r"within \[0.0, 1.0\] s; got min -0.5"):
        kf.at([-0.5, 0.5])


def test_inputs_are_validated_before_anything_is_recorded():
    """Errors raise before a single command is produced (no half-drawn scenes)."""
    with pytest.raises(AnimationError):
        record([VisualShape.box("a", (1, 1, 1)), "not a shape"])  # type: ignore[list-item]


# --- files -----------------------------------------------------------------------------


def test_write_html_writes_the_page(tmp_path):
    """write_html stores the exact text, readable by others, and leaves no temporary file."""
    html = record_scene(_scene_shapes())
    out = write_html(tmp_path / "scene.html", html)
    assert out.read_text(encoding="utf-8") == html
    assert out.stat().st_mode & 0o777 == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["scene.html"]


def test_write_html_failure_leaves_no_partial_new_file(tmp_path, monkeypatch):
    """A failure while writing a new file leaves neither the target nor a temporary file."""

    def broken_fsync(fd):
        raise OSError("disk full")

    monkeypatch.setattr(meshcat_html.os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="disk full"):
        write_html(tmp_path / "scene.html", "<html>" + "x" * 100_000)
    assert list(tmp_path.iterdir()) == []


def test_write_html_failure_keeps_the_old_file(tmp_path, monkeypatch):
    """A failure before the rename leaves an existing target untouched."""
    target = tmp_path / "scene.html"
    target.write_text("old page", encoding="utf-8")

    def broken_replace(src, dst):
        raise OSError("rename failed")

    monkeypatch.setattr(meshcat_html.os, "replace", broken_replace)
    with pytest.raises(OSError, match="rename failed"):
        write_html(target, "new page")
    assert target.read_text(encoding="utf-8") == "old page"
    assert [p.name for p in tmp_path.iterdir()] == ["scene.html"]


def test_write_html_missing_directory(tmp_path):
    """A missing folder is created; one that cannot be (a file is in the way) is a planner error naming it."""
    assert write_html(tmp_path / "new" / "deeper" / "scene.html", "x").read_text() == "x"
    (tmp_path / "plain").write_text("a file")
    with pytest.raises(PlannerError, match=r"folder '.*plain' cannot be created \(.*\); give a file in a folder"):
        write_html(tmp_path / "plain" / "scene.html", "x")


# --- live viewer -----------------------------------------------------------------------


def _port(url: str) -> int:
    match = re.search(r":(\d+)(/|$)", url)
    assert match, url
    return int(match.group(1))


def _listening_sockets() -> dict[int, set[str]]:
    """TCP port -> socket inodes in LISTEN state on this machine, from /proc/net/tcp{,6}."""
    sockets: dict[int, set[str]] = {}
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(name).read_text().splitlines()[1:]
        except FileNotFoundError:
            continue
        for line in lines:
            fields = line.split()
            if fields[3] == "0A":
                port = int(fields[1].rsplit(":", 1)[1], 16)
                sockets.setdefault(port, set()).add(fields[9])
    return sockets


def _socket_owners(inodes: set[str]) -> set[int]:
    """Pids of the processes holding any of the socket `inodes`."""
    targets = {f"socket:[{inode}]" for inode in inodes}
    owners = set()
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            for fd in (proc / "fd").iterdir():
                if os.readlink(fd) in targets:
                    owners.add(int(proc.name))
                    break
        except OSError:
            continue
    return owners


def _can_bind(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
        return True


def _process_gone(pid: int) -> bool:
    """Tell whether `pid` no longer exists (or is only a zombie awaiting its reaper)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return True
    return stat.rsplit(")", 1)[1].split()[0] == "Z"


def _wait_until(predicate, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def _released(port: int, pid: int) -> bool:
    """Tell whether nothing listens on `port`, or only processes other than `pid`.

    Another program may start its own meshcat server on the freed port meanwhile.
    """
    inodes = _listening_sockets().get(port)
    if not inodes:
        return _can_bind(port)
    owners = _socket_owners(inodes)
    return bool(owners) and pid not in owners


def _assert_released(pid: int, ports: list[int]) -> None:
    assert _wait_until(lambda: _process_gone(pid)), f"server process {pid} still alive"
    for port in ports:
        assert _wait_until(lambda port=port: _released(port, pid)), f"port {port} still held"


def test_live_viewer_starts_and_stops_cleanly():
    """A LiveViewer serves on its ports while open and leaves no process or port after."""
    before = signal.getsignal(signal.SIGTERM)
    with LiveViewer() as viewer:
        assert viewer.running and viewer.url.startswith("http://")
        ports = [_port(viewer.url), _port(viewer.zmq_url)]
        assert set(ports) <= set(_listening_sockets())
        assert {viewer.pid} == _socket_owners(set().union(*(_listening_sockets()[p] for p in ports)))
        assert signal.getsignal(signal.SIGTERM) is not before
        kf = _random_keyframes(["robots/r1/leg1"], np.linspace(0, 1, 4))
        viewer.show(_scene_shapes(), {"obstacles/table": np.eye(4)}, kf)
        viewer.show(_scene_shapes())  # a second show replaces the first
        pid = viewer.pid
    assert pid is not None and not viewer.running
    assert signal.getsignal(signal.SIGTERM) is before
    _assert_released(pid, ports)
    viewer.close()  # closing twice is harmless


def test_live_viewer_stops_on_exception():
    """Leaving the with block by an exception stops the server."""
    with pytest.raises(RuntimeError, match="boom"), LiveViewer() as viewer:
        pid, ports = viewer.pid, [_port(viewer.url), _port(viewer.zmq_url)]
        raise RuntimeError("boom")
    assert pid is not None
    _assert_released(pid, ports)


def test_live_viewer_times_out_instead_of_blocking():
    """A server that stops answering makes show() fail after the timeout, not hang."""
    with LiveViewer(timeout=0.5) as viewer:
        assert viewer.pid is not None
        os.kill(viewer.pid, signal.SIGSTOP)
        try:
            start = time.monotonic()
            with pytest.raises(ViewerError, match="did not answer 'delete' within 0.5 s"):
                viewer.show(_scene_shapes())
            assert time.monotonic() - start < 5.0
        finally:
            os.kill(viewer.pid, signal.SIGCONT)
        pid, ports = viewer.pid, [_port(viewer.url), _port(viewer.zmq_url)]
    _assert_released(pid, ports)


def test_live_viewer_reports_a_dead_server():
    """If the server process dies, the next show() says so instead of blocking."""
    with LiveViewer(timeout=2.0) as viewer:
        assert viewer.pid is not None
        os.kill(viewer.pid, signal.SIGKILL)
        assert _wait_until(lambda: not viewer.running)
        with pytest.raises(ViewerError, match="closed or its server has exited"):
            viewer.show(_scene_shapes())


_CHILD = textwrap.dedent(
    """
    import json, sys, time
    from planner.playback import LiveViewer

    with LiveViewer() as viewer:
        print(json.dumps({"pid": viewer.pid, "url": viewer.url, "zmq": viewer.zmq_url}),
              flush=True)
        time.sleep(60)
    """
)


def _child_with_viewer() -> tuple[subprocess.Popen[str], dict]:
    child = subprocess.Popen(
        [sys.executable, "-c", _CHILD],
        stdout=subprocess.PIPE,
        text=True,
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    assert child.stdout is not None
    ready, _, _ = select.select([child.stdout], [], [], 30.0)
    assert ready, "child did not start a LiveViewer within 30 s"
    info = json.loads(child.stdout.readline())
    assert not _process_gone(info["pid"])
    return child, info


@pytest.mark.parametrize(
    ("sig", "returncode"),
    [
        (signal.SIGTERM, 128 + signal.SIGTERM),  # the handler's SystemExit
        (signal.SIGINT, -signal.SIGINT),  # KeyboardInterrupt through the with block
        (signal.SIGKILL, -signal.SIGKILL),  # no Python code runs: the watchdog stops it
    ],
    ids=["SIGTERM", "SIGINT", "SIGKILL"],
)
def test_live_viewer_cleans_up_when_its_process_is_signalled(sig, returncode):
    """SIGTERM, Ctrl-C and even SIGKILL of the owning process leave no server or port."""
    child, info = _child_with_viewer()
    ports = [_port(info["url"]), _port(info["zmq"])]
    try:
        child.send_signal(sig)
        child.wait(timeout=15)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == returncode
    _assert_released(info["pid"], ports)


def test_errors_share_the_planner_base_class():
    """Animation and viewer errors are PlannerErrors, and ValueError / RuntimeError."""
    from planner.exceptions import PlannerError

    assert issubclass(AnimationError, PlannerError) and issubclass(AnimationError, ValueError)
    assert issubclass(ViewerError, PlannerError) and issubclass(ViewerError, RuntimeError)
