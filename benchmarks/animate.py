"""Time and size of recording a 10 s, 3-robot, 42-shape, 30 fps animation as HTML.

Run as ``python benchmarks/animate.py [--repeats N]``; prints the median of N repeats.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

# this folder holds benchmarks/kinematics.py, which must not shadow the kinematics package
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np  # noqa: E402
import umsgpack  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from planner.playback import Keyframes, VisualShape, record, record_scene, write_html  # noqa: E402

DURATION = 10.0  # [s]
FPS = 30.0  # [1/s]
KEYFRAME_RATE = 50.0  # [1/s] samples of the planned trajectory
N_ROBOTS = 3


def build_scene() -> tuple[list[VisualShape], dict[str, np.ndarray], np.ndarray, dict]:
    """Three tripods of 14 shapes each: base, platform, 3 legs of 2 cylinders + 2 joints."""
    shapes: list[VisualShape] = []
    moving: list[str] = []
    static: dict[str, np.ndarray] = {}
    for r in range(N_ROBOTS):
        robot = f"robots/tripod{r}"
        shapes.append(VisualShape.box(f"{robot}/base", (0.4, 0.4, 0.05)))
        T = np.eye(4)
        T[0, 3] = 1.2 * r
        static[f"{robot}/base"] = T
        shapes.append(VisualShape.box(f"{robot}/platform", (0.2, 0.2, 0.03), (0.2, 0.5, 0.9, 1)))
        moving.append(f"{robot}/platform")
        for leg in range(3):
            for part in ("inner", "outer"):
                path = f"{robot}/leg{leg}_{part}"
                shapes.append(VisualShape.cylinder(path, 0.015, 0.3, (0.9, 0.6, 0.1, 1)))
                moving.append(path)
            for joint in ("lower", "upper"):
                path = f"{robot}/leg{leg}_{joint}_joint"
                shapes.append(VisualShape.sphere(path, 0.025, (0.1, 0.8, 0.2, 1)))
                moving.append(path)
    rng = np.random.default_rng(0)
    times = np.arange(int(DURATION * KEYFRAME_RATE) + 1) / KEYFRAME_RATE
    poses = {}
    for path in moving:
        rotvec = np.cumsum(rng.normal(0, 0.02, (len(times), 3)), axis=0)
        Ts = np.tile(np.eye(4), (len(times), 1, 1))
        Ts[:, :3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
        Ts[:, :3, 3] = np.cumsum(rng.normal(0, 0.002, (len(times), 3)), axis=0)
        poses[path] = Ts
    return shapes, static, times, poses


def _median_time(fn: Callable[[], object], repeats: int) -> tuple[float, object]:
    samples, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples), result


def _meshcat_per_frame_api(shapes, static, keyframes: Keyframes) -> int:
    """Reference: the same animation through meshcat.animation.Animation, frame by frame."""
    import meshcat
    from meshcat.animation import Animation

    class _Null:
        def send(self, command: object) -> None:
            pass

    vis = meshcat.Visualizer(window=_Null())
    grid = np.arange(int(DURATION * FPS) + 1) / FPS
    sampled = keyframes.at(keyframes.times[0] + grid)
    animation = Animation(default_framerate=FPS)
    for i in range(len(grid)):
        with animation.at_frame(vis, i) as frame:
            for path, Ts in sampled.items():
                frame[path].set_transform(Ts[i])
    return len(umsgpack.packb(animation.lower()))


def main(repeats: int = 7) -> None:
    """Print the table."""
    shapes, static, times, poses = build_scene()
    n_frames = int(DURATION * FPS) + 1
    t_keyframes, keyframes = _median_time(lambda: Keyframes(times, poses), repeats)
    assert isinstance(keyframes, Keyframes)
    t_record, recording = _median_time(lambda: record(shapes, static, keyframes, FPS), repeats)
    t_html, html = _median_time(lambda: recording.html(), repeats)  # type: ignore[attr-defined]
    t_total, _ = _median_time(lambda: record_scene(shapes, static, keyframes, FPS), repeats)
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "scene.html"
        t_write, _ = _median_time(lambda: write_html(target, html), repeats)  # type: ignore[arg-type]
        size = target.stat().st_size
    t_reference, _ = _median_time(lambda: _meshcat_per_frame_api(shapes, static, keyframes), 1)

    print(
        f"scene: {N_ROBOTS} robots, {len(shapes)} shapes ({len(poses)} moving),"
        f" {DURATION:g} s, {len(times)} keyframes, resampled to {n_frames} frames at {FPS:g} fps"
    )
    print(f"median of {repeats} repeats\n")
    rows = [
        ("Keyframes(...) (validation, slerp setup)", t_keyframes),
        ("record(...) (resample + commands)", t_record),
        ("Recording.html()", t_html),
        ("record_scene(...) total", t_total),
        ("write_html(...) (fsync + rename)", t_write),
        ("reference: meshcat Animation.at_frame loop (1 run)", t_reference),
    ]
    width = max(len(name) for name, _ in rows)
    print(f"{'step':<{width}}  {'time [ms]':>10}")
    print(f"{'-' * width}  {'-' * 10}")
    for name, seconds in rows:
        print(f"{name:<{width}}  {1000 * seconds:>10.1f}")
    print(f"\nHTML file size: {size / 1e6:.2f} MB ({size} bytes)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="repeats per measurement")
    main(parser.parse_args().repeats)
