"""Cost of collision-world queries: three 8-shape tripods among five obstacles.

Each robot is a base box, a platform box and three telescoping legs (outer and inner
cylinder); adjacent links are allowed pairs, leaving 19 checked pairs inside each robot.
The obstacles are a floor, two boxes, a sphere and a mesh (icosphere, 320 triangles).
Poses are precomputed for a set of seeded random platform placements, so each row times
only the named call. Prints the median over batches of the mean time per call.

Run: ``python benchmarks/collision.py``
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

# this folder holds benchmarks/kinematics.py, which must not shadow the kinematics package
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np  # noqa: E402
import trimesh  # noqa: E402

from planner.geometry import (  # noqa: E402
    CollisionShape,
    CollisionWorld,
    box,
    cylinder,
    mesh_shape,
    segment_transforms,
    sphere,
)

N_STATES = 64
BATCHES = 25
CALLS_PER_BATCH = 64
ROBOTS = ("tripod1", "tripod2", "tripod3")
SPACING = 1.2  # [m] between robot bases along X


def tripod(name: str) -> tuple[list[CollisionShape], list[frozenset[str]]]:
    """Shapes of one tripod and its allowed (adjacent) pairs."""
    shapes = [box(f"{name}/base", (0.5, 0.5, 0.05), name), box(f"{name}/platform", (0.3, 0.3, 0.04), name)]
    allowed = []
    for k in range(1, 4):
        outer, inner = f"{name}/leg{k}_outer", f"{name}/leg{k}_inner"
        shapes += [cylinder(outer, 0.025, 0.3, name), cylinder(inner, 0.018, 0.3, name)]
        allowed += [
            frozenset({f"{name}/base", outer}),
            frozenset({outer, inner}),
            frozenset({inner, f"{name}/platform"}),
        ]
    return shapes, allowed


def tripod_poses(x0: float, platform: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Leg end points and the (8, 4, 4) poses for a platform centre ``platform`` [m]."""
    angles = 2.0 * math.pi * np.arange(3) / 3.0
    feet = np.stack([x0 + 0.2 * np.cos(angles), 0.2 * np.sin(angles), np.full(3, 0.025)], axis=1)
    heads = platform + np.stack([0.12 * np.cos(angles), 0.12 * np.sin(angles), np.zeros(3)], 1)
    axis = (heads - feet) / np.linalg.norm(heads - feet, axis=1, keepdims=True)
    p0 = np.empty((6, 3))
    p1 = np.empty((6, 3))
    p0[0::2], p1[0::2] = feet, feet + 0.3 * axis  # outer tubes from the feet
    p0[1::2], p1[1::2] = heads - 0.3 * axis, heads  # inner rods up to the platform
    Ts = np.tile(np.eye(4), (8, 1, 1))
    Ts[0, :3, 3] = (x0, 0.0, 0.0)
    Ts[1, :3, 3] = platform
    Ts[2:] = segment_transforms(p0, p1)
    return p0, p1, Ts


def median_us(call: Callable[[int], object], n_states: int) -> float:
    """Median over batches of the mean wall time of ``call(i)`` [us]."""
    means = []
    for _ in range(BATCHES):
        start = time.perf_counter()
        for i in range(CALLS_PER_BATCH):
            call(i % n_states)
        means.append((time.perf_counter() - start) / CALLS_PER_BATCH * 1e6)
    return float(np.median(means))


def per_state_us(world: CollisionWorld, poses: list[np.ndarray], indices: list[int], groups: list[str] | None) -> float:
    """Median over states of the mean time of ``world.in_collision(groups)`` [us].

    The first robot is posed before each state's timing, so only the query is timed.
    """
    means = []
    for k in indices:
        world.set_group_poses(ROBOTS[0], poses[k])
        start = time.perf_counter()
        for _ in range(CALLS_PER_BATCH):
            world.in_collision(groups)
        means.append((time.perf_counter() - start) / CALLS_PER_BATCH * 1e6)
    return float(np.median(means))


def main() -> None:
    """Build the scene, time each query and print the table."""
    rng = np.random.default_rng(0)
    shapes: list[CollisionShape] = []
    allowed: list[frozenset[str]] = []
    for name in ROBOTS:
        s, a = tripod(name)
        shapes += s
        allowed += a
    rock = trimesh.creation.icosphere(subdivisions=2, radius=0.15)
    obstacles = [
        (box("floor", (6.0, 2.0, 0.1), "obstacles"), _at(1.2, 0.0, -0.076)),
        (box("crate1", (0.3, 0.3, 0.6), "obstacles"), _at(0.6, 0.7, 0.3)),
        (box("crate2", (0.3, 0.3, 0.6), "obstacles"), _at(1.8, -0.7, 0.3)),
        (sphere("ball", 0.1, "obstacles"), _at(0.6, -0.6, 0.4)),
        (mesh_shape("rock", rock, "obstacles"), _at(1.8, 0.7, 0.2)),
    ]
    world = CollisionWorld(shapes, obstacles, allowed)

    # Seeded platform placements; the first robot's are wide enough to hit things sometimes.
    states: dict[str, list[np.ndarray]] = {name: [] for name in ROBOTS}
    segments: list[tuple[np.ndarray, np.ndarray]] = []
    for i, name in enumerate(ROBOTS):
        x0 = SPACING * i
        for _ in range(N_STATES):
            spread = 0.6 if i == 0 else 0.05
            centre = np.array([x0, 0.0, 0.5]) + rng.uniform(-spread, spread, 3) * (1, 1, 0.3)
            p0, p1, Ts = tripod_poses(x0, centre)
            states[name].append(Ts)
            if i == 0:
                segments.append((p0, p1))
        world.set_group_poses(name, states[name][0])

    free, hit = [], []
    for k in range(N_STATES):
        world.set_group_poses(ROBOTS[0], states[ROBOTS[0]][k])
        (hit if world.in_collision() else free).append(k)

    def pose_first(k: int) -> None:
        world.set_group_poses(ROBOTS[0], states[ROBOTS[0]][k])

    rows: list[tuple[str, float]] = []
    rows.append(("segment_transforms, 6 legs", median_us(lambda k: segment_transforms(*segments[k]), N_STATES)))
    rows.append(("set_group_poses, 8 shapes", median_us(pose_first, N_STATES)))
    for label, indices in (("free", free), ("in collision", hit)):
        for groups, what in ((None, "all 3 robots"), ([ROBOTS[0]], "1 robot")):
            if indices:
                us = per_state_us(world, states[ROBOTS[0]], indices, groups)
                rows.append((f"in_collision, {what}, {label}", us))
    world.set_group_poses(ROBOTS[0], states[ROBOTS[0]][(hit or free)[0]])
    rows.append(("contacts, all 3 robots", median_us(lambda k: world.contacts(), 1)))
    world.set_group_poses(ROBOTS[0], states[ROBOTS[0]][free[0]] if free else states[ROBOTS[0]][0])
    rows.append(("clearance, 1 robot", median_us(lambda k: world.clearance([ROBOTS[0]]), 1)))
    rows.append(("clearance, all 3 robots", median_us(lambda k: world.clearance(), 1)))

    print(f"3 robots x 8 shapes, 5 obstacles; {len(free)} free / {len(hit)} colliding states")
    print(f"{'query':<42} {'median us/call':>14}")
    for label, us in rows:
        print(f"{label:<42} {us:>14.1f}")


def _at(x: float, y: float, z: float) -> np.ndarray:
    """Pure translation, shape (4, 4)."""
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


if __name__ == "__main__":
    main()
