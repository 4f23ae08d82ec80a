"""Tests of the compiled collision world: the pairs it checks and its verdicts, against fcl's world and brute force."""

import itertools
import math

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from planner.geometry import CollisionWorld, box, capsule, cylinder, mesh_shape, sphere
from planner.geometry.broadphase import CompiledWorld


def _pose(rng, centre, spread):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(rng.normal(size=4)).as_matrix()
    spread = np.asarray(spread, dtype=float)
    T[:3, 3] = np.asarray(centre) + rng.uniform(-spread, spread, 3)
    return T


def _robot(name, rng):
    """Six moving shapes of one 'robot' (every kind) and its static base plate; adjacent pairs allowed."""
    shapes = [cylinder(f"{name}/leg{k}", rng.uniform(0.005, 0.015), rng.uniform(0.05, 0.15), name) for k in range(3)]
    shapes += [capsule(f"{name}/arm", 0.01, 0.1, name), sphere(f"{name}/head", 0.03, name),
               box(f"{name}/tool", (0.03, 0.04, 0.05), name), cylinder(f"{name}/base", 0.2, 0.02, name)]
    allowed = [frozenset((f"{name}/leg{k}", f"{name}/base")) for k in range(3)] + [
        frozenset((f"{name}/arm", f"{name}/head"))]
    return shapes, allowed


class _Scene:
    """Robots (groups) among static obstacles, in a compiled world and in fcl's world."""

    def __init__(self, rng, n_robots=3, n_obstacles=10, spacing=0.45):
        self.rng = rng
        self.shapes, self.allowed, self.centres = [], [], []
        for r in range(n_robots):
            s, a = _robot(f"r{r}", rng)
            self.shapes += s
            self.allowed += a
            self.centres.append(np.array([spacing * r, 0.0, 0.3]))
        kinds = (lambda k: box(f"ob{k}", rng.uniform(0.03, 0.15, 3), "obstacles"),
                 lambda k: cylinder(f"ob{k}", rng.uniform(0.01, 0.05), rng.uniform(0.1, 0.3), "obstacles"),
                 lambda k: sphere(f"ob{k}", rng.uniform(0.03, 0.1), "obstacles"),
                 lambda k: capsule(f"ob{k}", rng.uniform(0.02, 0.05), rng.uniform(0.1, 0.4), "obstacles"))
        width = spacing * n_robots
        # obstacles stay clear of the base plates (z = 0) and crowd the robots' region (z around 0.3)
        self.obstacles = [(kinds[k % 4](k), _pose(rng, (rng.uniform(-0.2, width), 0.0, 0.45), (0.1, 0.4, 0.1)))
                          for k in range(n_obstacles)]
        self.fcl = CollisionWorld(self.shapes, self.obstacles, self.allowed)
        self.groups = [f"r{r}" for r in range(n_robots)]
        self.compiled = self._compiled()

    def _compiled(self):
        names = [s.name for s in self.shapes] + [s.name for s, _ in self.obstacles]
        index = {n: i for i, n in enumerate(names)}
        moving = [not n.endswith("/base") for n in names[:len(self.shapes)]]
        group = [int(n[1:n.index("/")]) if m else -1 for n, m in zip(names, moving, strict=False)]
        group += [-1] * len(self.obstacles)
        owner = [int(n[1:n.index("/")]) for n in names[:len(self.shapes)]] + [-1] * len(self.obstacles)
        pairs = [[] for _ in self.groups]
        blocked = set(self.allowed)
        for a, b in itertools.combinations(self.shapes, 2):
            if a.group == b.group and frozenset((a.name, b.name)) not in blocked:
                pairs[int(a.group[1:])].append((index[a.name], index[b.name]))
        world = CompiledWorld(self.shapes + [s for s, _ in self.obstacles], group, owner, pairs)
        for k, (_, T) in enumerate(self.obstacles):
            world.P[len(self.shapes) + k] = T
        for r, centre in enumerate(self.centres):
            world.P[7 * r + 6] = _pose(self.rng, centre - (0, 0, 0.3), 0.0)  # the base plates, static
        world.freeze_static()
        return world

    def place(self, spread):
        """Random poses of every moving shape around its robot's centre, in both worlds."""
        for r, centre in enumerate(self.centres):
            rows = slice(7 * r, 7 * r + 6)
            self.compiled.P[rows] = [_pose(self.rng, centre, spread) for _ in range(6)]
            self.fcl.set_group_poses(self.groups[r], self.compiled.P[7 * r: 7 * r + 7])


@pytest.mark.parametrize("spread", [0.15, 0.3])
def test_verdicts_equal_fcl_world_on_random_scenes(spread):
    """On 300 seeded random placements of 3 robots among 10 obstacles, the compiled verdict is fcl's world's."""
    scene = _Scene(np.random.default_rng(1))
    hits = 0
    for _ in range(300):
        scene.place(spread)
        expected = scene.fcl.in_collision(groups=scene.groups)
        assert (scene.compiled.touch() == 1) == expected
        hits += expected
    assert 0 < hits < 300  # both kinds of states were met


def test_each_group_is_checked_alone_as_fcl_checks_groups():
    """With one group active, the verdict is fcl's for that group's pairs (its own, the static shapes, the others)."""
    scene = _Scene(np.random.default_rng(2))
    for _ in range(150):
        scene.place(0.2)
        for g, name in enumerate(scene.groups):
            scene.compiled.set_active([g])
            assert (scene.compiled.touch() == 1) == scene.fcl.in_collision(groups=[name])
    scene.compiled.set_active(None)


def test_clearance_is_the_smallest_exact_pair_distance():
    """The clearance query's value is the minimum of the exact distances over the checked pairs (brute force)."""
    scene = _Scene(np.random.default_rng(3))
    world = scene.compiled
    names = world.names
    index = {n: i for i, n in enumerate(names)}
    checked = [(index[a], index[b]) for a, b in itertools.chain.from_iterable(
        scene.fcl.checked_self_pairs(g) for g in scene.groups)]
    moving = [i for i, g in enumerate(world.group) if g >= 0]
    static = [i for i, g in enumerate(world.group) if g < 0]
    checked += [(i, j) for i in moving for j in static
                if not (j < len(scene.shapes) and scene.shapes[j].group == scene.shapes[i].group)]
    checked += [(i, j) for i, j in itertools.combinations(moving, 2) if world.group[i] != world.group[j]]
    met = {"apart": 0, "contact": 0}
    for _ in range(60):
        scene.place(0.15)
        exact = min(world.distance(i, j) for i, j in checked)
        d = world.clearance(math.inf, rel=1e-12)
        if exact > 0:
            assert d == pytest.approx(exact, rel=1e-9)
            met["apart"] += 1
        else:
            assert d <= 0.0
            met["contact"] += 1
    assert met["apart"] and met["contact"], met


def test_many_static_shapes_in_the_hierarchy():
    """Among 300 static boxes, one moving capsule's verdict equals the brute-force loop over all boxes."""
    rng = np.random.default_rng(4)
    boxes = [box(f"b{k}", rng.uniform(0.01, 0.05, 3), "obstacles") for k in range(300)]
    probe = capsule("probe", 0.02, 0.1, "probe")
    world = CompiledWorld([probe, *boxes], [0] + [-1] * 300, [0] + [-1] * 300, [[]])
    world.P[1:] = [_pose(rng, (0, 0, 0), 1.0) for _ in boxes]
    world.freeze_static()
    hits = 0
    for _ in range(400):
        world.P[0] = _pose(rng, (0, 0, 0), 1.0)
        brute = any(world.distance(0, k) <= 0.0 for k in range(1, 301))
        assert (world.touch() == 1) == brute
        hits += brute
    assert 0 < hits < 400


def test_mesh_pairs_are_handed_back_for_fcl():
    """A moving shape near a mesh obstacle is not decided: the pair comes back for fcl; far from it, nothing does."""
    rock = mesh_shape("rock", trimesh.creation.icosphere(subdivisions=1, radius=0.1), "obstacles")
    ball = sphere("ball", 0.05, "ball")
    world = CompiledWorld([ball, rock], [0, -1], [0, -1], [[]])
    world.freeze_static()
    world.P[0, :3, 3] = (0.0, 0.0, 0.16)  # 1 cm above the icosphere's bounding box
    assert world.touch() == 0
    world.P[0, :3, 3] = (0.0, 0.0, 0.149)
    assert world.touch() == -1
    assert world.mesh_pairs().tolist() == [[0, 1]]


def test_a_base_plate_on_an_obstacle_counts_for_its_robot_only():
    """A static base plate touching an obstacle is a contact of its robot's group (as in fcl's world), not of others."""
    scene = _Scene(np.random.default_rng(5))
    plate = scene.compiled.P[6].copy()  # r0's base plate
    obstacle = next(k for k, (s, _) in enumerate(scene.obstacles) if s.kind.value == "box")
    shape, T = scene.obstacles[obstacle]
    T = T.copy()
    T[:3, 3] = plate[:3, 3]  # the box sits on the plate
    scene.obstacles[obstacle] = (shape, T)
    scene.fcl = CollisionWorld(scene.shapes, scene.obstacles, scene.allowed)
    scene.compiled = scene._compiled()
    for r, name in enumerate(scene.groups):  # the moving shapes far from everything and from each other
        for k in range(6):
            scene.compiled.P[7 * r + k] = _pose(scene.rng, (r, k, 3.0), 0.0)
        scene.fcl.set_group_poses(name, scene.compiled.P[7 * r: 7 * r + 7])
    assert scene.fcl.in_collision(groups=["r0"]) and scene.compiled.touch() == 1
    scene.compiled.set_active([1])
    assert not scene.fcl.in_collision(groups=["r1"]) and scene.compiled.touch() == 0


def test_a_compiled_caller_poses_and_queries_the_world_through_its_two_arrays():
    """A compiled function given only F and I moves a shape through world_poses and gets world_touch's verdict."""
    import numba

    from planner.geometry.broadphase import world_poses, world_touch

    @numba.njit
    def touch_at(F, I, row, x, y, z):
        P = world_poses(F, I)
        P[row, 0, 3], P[row, 1, 3], P[row, 2, 3] = x, y, z
        return world_touch(F, I, 0.0)

    ball, wall = sphere("ball", 0.05, "ball"), box("wall", (0.1, 1.0, 1.0), "obstacles")
    world = CompiledWorld([ball, wall], [0, -1], [0, -1], [[]])
    world.freeze_static()
    assert touch_at(world.F, world.I, 0, 0.2, 0.0, 0.0) == 0
    assert world.P[0, 0, 3] == 0.2  # the caller wrote into the world's own pose buffer
    assert touch_at(world.F, world.I, 0, 0.099, 0.0, 0.0) == 1  # 1 mm into the wall's face at x = 0.05
