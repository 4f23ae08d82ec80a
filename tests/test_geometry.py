"""Tests of planner.geometry: shapes, segment poses and collision-world queries."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import trimesh

from planner.exceptions import (
    CollisionGeometryError,
    CollisionWorldError,
    PlannerError,
    SceneError,
)
from planner.geometry import (
    Clearance,
    CollisionShape,
    CollisionWorld,
    ShapeKind,
    box,
    capsule,
    cylinder,
    load_mesh,
    mesh_shape,
    segment_transform,
    segment_transforms,
    sphere,
)

EXACT_TOL = 1e-9  # [m] pairs fcl solves in closed form (spheres, boxes, mesh triangles)
GJK_TOL = 1e-6  # [m] pairs fcl solves by GJK (cylinder against box)
EPA_TOL = 1e-5  # [m] penetration depths from fcl's signed distance (EPA)
POSE_TOL = 1e-12  # pose round trip through fcl's quaternion storage


def pose(t=(0.0, 0.0, 0.0), R=None) -> np.ndarray:
    """Homogeneous transform from a translation and an optional rotation."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = t
    return T


def rot_y(a: float) -> np.ndarray:
    """Rotation about Y by ``a`` [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """Uniformly random rotation matrix from a normalised Gaussian quaternion."""
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def open_box() -> trimesh.Trimesh:
    """Unit box mesh with its first two triangles (one face) removed."""
    mesh = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    return trimesh.Trimesh(mesh.vertices, mesh.faces[2:], process=False)


# --------------------------------------------------------------------------------------
# Analytic collision and distance cases
# --------------------------------------------------------------------------------------


def test_cylinder_leg_crossing_box_collides_and_clearance_is_the_gap():
    """A vertical leg through a table collides; moved off its edge by d it is free at d."""
    table = (box("table", (1.0, 1.0, 0.2), "obstacles"), pose())
    world = CollisionWorld([cylinder("r/leg", 0.02, 0.6, "r")], [table])
    world.set_group_poses("r", pose((0.3, 0.0, 0.0))[None])
    assert world.in_collision() is True
    assert world.contacts() == [("r/leg", "table")]

    d = 0.0375
    world.set_group_poses("r", pose((0.5 + 0.02 + d, 0.1, 0.05))[None])
    assert world.in_collision() is False
    c = world.clearance()
    assert c.pair == ("r/leg", "table")
    assert c.distance == pytest.approx(d, abs=GJK_TOL)
    assert c.points is not None
    assert c.points[0][0] == pytest.approx(0.5 + d, abs=GJK_TOL)  # on the leg
    assert c.points[1][0] == pytest.approx(0.5, abs=GJK_TOL)  # on the table's side face


def test_platform_boxes_touching_collide_and_a_gap_is_the_clearance():
    """Two robots' platforms collide when stacked face to face and are free at a gap g."""
    world = CollisionWorld([box("r1/platform", (0.4, 0.4, 0.05), "r1"), box("r2/platform", (0.3, 0.3, 0.05), "r2")])
    world.set_group_poses("r2", pose((0.1, 0.05, 0.05))[None])
    assert world.in_collision() is True
    assert world.contacts() == [("r1/platform", "r2/platform")]
    assert world.clearance().distance == pytest.approx(0.0, abs=EXACT_TOL)

    g = 0.0123
    world.set_group_poses("r2", pose((0.1, 0.05, 0.05 + g))[None])
    assert world.in_collision() is False
    assert world.contacts() == []
    c = world.clearance()
    assert c.distance == pytest.approx(g, abs=EXACT_TOL)
    assert c.pair == ("r1/platform", "r2/platform")


def test_sphere_distance_is_centre_distance_minus_radii():
    """For seeded separated spheres, clearance equals |c1 - c2| - r1 - r2."""
    rng = np.random.default_rng(7)
    world = CollisionWorld([sphere("a/s", 0.3, "a"), sphere("b/s", 0.2, "b")])
    for _ in range(50):
        c1, c2 = rng.uniform(-1.0, 1.0, size=(2, 3))
        expected = np.linalg.norm(c1 - c2) - 0.5
        if expected < 1e-3:
            continue
        world.set_group_poses("a", pose(c1)[None])
        world.set_group_poses("b", pose(c2)[None])
        c = world.clearance()
        assert c.distance == pytest.approx(expected, abs=EXACT_TOL)
        assert world.in_collision() is False
        assert c.points is not None
        assert np.linalg.norm(np.subtract(c.points[0], c1)) == pytest.approx(0.3, abs=EXACT_TOL)
        assert np.linalg.norm(np.subtract(c.points[1], c2)) == pytest.approx(0.2, abs=EXACT_TOL)


def test_penetrating_spheres_give_minus_the_penetration_depth():
    """Overlapping spheres collide; clearance is |c1 - c2| - r1 - r2 < 0 with witnesses."""
    world = CollisionWorld([sphere("a/s", 0.5, "a"), sphere("b/s", 0.3, "b")])
    world.set_group_poses("b", pose((0.6, 0.0, 0.0))[None])
    assert world.in_collision() is True
    c = world.clearance()
    assert c.distance == pytest.approx(-0.2, abs=EXACT_TOL)
    np.testing.assert_allclose(c.points, [(0.5, 0.0, 0.0), (0.3, 0.0, 0.0)], atol=EXACT_TOL)


def test_concentric_spheres_clearance_returns():
    """Concentric spheres (where fcl's signed query never returns) give -(r1 + r2)."""
    code = (
        "from planner.geometry import CollisionWorld, sphere\n"
        "w = CollisionWorld([sphere('a/s', 0.1, 'a'), sphere('b/s', 0.2, 'b')])\n"
        "print(w.clearance().distance)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert float(run.stdout) == pytest.approx(-0.3, abs=EXACT_TOL)


def test_clearance_reports_the_deepest_of_several_penetrations():
    """With two penetrating pairs, clearance is the more negative signed distance."""
    world = CollisionWorld([sphere("a/s1", 0.5, "a"), sphere("a/s2", 0.5, "a"), sphere("b/s1", 0.5, "b")])
    world.set_group_poses("a", np.stack([pose((0.0, 0.0, 0.0)), pose((1.2, 0.0, 0.0))]))
    world.set_group_poses("b", pose((0.5, 0.0, 0.0))[None])  # depths 0.5 (a/s1), 0.3 (a/s2)
    c = world.clearance()
    assert c.pair == ("a/s1", "b/s1")
    assert c.distance == pytest.approx(-0.5, abs=EPA_TOL)
    world.set_group_poses("b", pose((0.7, 0.0, 0.0))[None])  # depths 0.3 (a/s1), 0.5 (a/s2)
    c = world.clearance()
    assert c.pair == ("a/s2", "b/s1")
    assert c.distance == pytest.approx(-0.5, abs=EPA_TOL)


def test_capsule_against_mesh_box_distance():
    """A capsule beside and above a unit mesh box is at the analytic gap from it."""
    cube = mesh_shape("cube", trimesh.creation.box(extents=(1.0, 1.0, 1.0)), "obstacles")
    world = CollisionWorld([capsule("r/link", 0.05, 0.4, "r")], [(cube, pose())])
    for d in (0.001, 0.0123, 0.0375):
        world.set_group_poses("r", pose((0.5 + 0.05 + d, 0.1, 0.1))[None])  # side by side
        assert world.clearance().distance == pytest.approx(d, abs=EXACT_TOL)
        world.set_group_poses("r", pose((0.1, 0.1, 0.5 + 0.2 + 0.05 + d))[None])  # cap down
        assert world.clearance().distance == pytest.approx(d, abs=GJK_TOL)
        assert world.in_collision() is False
    world.set_group_poses("r", pose((0.5, 0.1, 0.1))[None])
    assert world.in_collision() is True
    assert world.contacts() == [("r/link", "cube")]


def test_telescoping_leg_hits_wall_only_beyond_the_analytic_stroke():
    """A tilted telescoping leg reaches a wall at stroke s* = (X - p0_x - r sin t)/cos t - L."""
    theta, radius, length, wall_x = 0.3, 0.02, 0.4, 1.0
    u = np.array([math.cos(theta), 0.0, math.sin(theta)])
    p0 = np.array([0.0, 0.0, 0.2])
    # The end disk's farthest point along +X is r * sin(theta) beyond the axis end point.
    s_star = (wall_x - p0[0] - radius * math.sin(theta)) / math.cos(theta) - length
    world = CollisionWorld(
        [cylinder("leg/outer", 0.03, 0.4, "leg"), cylinder("leg/inner", radius, length, "leg")],
        [(box("wall", (0.2, 2.0, 2.0), "obstacles"), pose((wall_x + 0.1, 0.0, 0.5)))],
        allowed_pairs=[{"leg/outer", "leg/inner"}],
    )

    def extend(s: float) -> None:
        ends = np.array([p0 + 0.4 * u, p0 + (s + length) * u])
        world.set_group_poses("leg", segment_transforms(np.array([p0, p0 + s * u]), ends))

    extend(s_star - 1e-4)
    assert world.in_collision() is False
    extend(s_star + 1e-4)
    assert world.in_collision() is True
    assert world.contacts() == [("leg/inner", "wall")]

    lo, hi = 0.0, 0.8
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        extend(mid)
        lo, hi = (lo, mid) if world.in_collision() else (mid, hi)
    assert lo == pytest.approx(s_star, abs=GJK_TOL)

    for gap in (0.001, 0.01, 0.1):
        extend(s_star - gap)
        c = world.clearance()
        assert c.pair == ("leg/inner", "wall")
        assert c.distance == pytest.approx(gap * math.cos(theta), abs=GJK_TOL)


# --------------------------------------------------------------------------------------
# Pair selection: allowed pairs, groups
# --------------------------------------------------------------------------------------


def test_allowed_pair_is_not_reported_but_a_non_adjacent_pair_of_the_group_is():
    """Overlapping adjacent links are ignored; an overlapping non-adjacent link is reported."""
    shapes = [
        box("r/base", (0.4, 0.4, 0.05), "r"),
        cylinder("r/leg", 0.02, 0.4, "r"),
        cylinder("r/strut", 0.02, 0.4, "r"),
    ]
    world = CollisionWorld(shapes, allowed_pairs=[frozenset({"r/base", "r/leg"})])
    assert world.checked_self_pairs("r") == (("r/base", "r/strut"), ("r/leg", "r/strut"))
    # Leg and strut both pierce the base; they are far from each other.
    world.set_group_poses("r", np.stack([pose(), pose((0.1, 0.0, 0.2)), pose((-0.1, 0, 0.2))]))
    assert world.in_collision() is True
    assert world.contacts() == [("r/base", "r/strut")]
    world.set_group_poses("r", {"r/strut": pose((-0.1, 0.0, 0.3))})  # lifted clear of the base
    assert world.in_collision() is False
    assert world.contacts() == []
    c = world.clearance()
    assert c.pair == ("r/base", "r/strut")
    assert c.distance == pytest.approx(0.3 - 0.2 - 0.025, abs=GJK_TOL)


def test_colliding_groups_are_reported_by_name_and_per_group_queries_select_pairs():
    """Pairs across robots are found by name; a query for a far robot ignores them."""
    world = CollisionWorld(
        [
            box("r1/platform", (0.3, 0.3, 0.05), "r1"),
            cylinder("r1/leg", 0.02, 0.4, "r1"),
            box("r2/platform", (0.3, 0.3, 0.05), "r2"),
            sphere("r3/tool", 0.05, "r3"),
        ],
        [(box("floor", (5.0, 5.0, 0.1), "obstacles"), pose((0.0, 0.0, -1.0)))],
        allowed_pairs=[("r1/platform", "r1/leg")],
    )
    world.set_group_poses("r1", np.stack([pose((0.0, 0.0, 0.5)), pose((0.0, 0.0, 0.3))]))
    world.set_group_poses("r2", pose((0.1, 0.0, 0.1))[None])  # pierced by r1/leg
    world.set_group_poses("r3", pose((2.0, 0.0, 0.0))[None])
    assert world.contacts() == [("r1/leg", "r2/platform")]
    assert world.in_collision(groups=["r1"]) is True
    assert world.in_collision(groups=("r2",)) is True
    assert world.in_collision(groups=["r3"]) is False
    assert world.contacts(groups=["r3"]) == []
    c = world.clearance(groups=["r3"])
    assert c.pair == ("r3/tool", "floor")
    assert c.distance == pytest.approx(1.0 - 0.05 - 0.05, abs=EXACT_TOL)

    world.set_group_poses("r3", pose((0.0, 0.0, -0.97))[None])  # into the floor
    assert world.contacts(groups=["r3"]) == [("r3/tool", "floor")]
    assert world.contacts() == [("r1/leg", "r2/platform"), ("r3/tool", "floor")]
    assert world.contacts(max_pairs=1) in ([("r1/leg", "r2/platform")], [("r3/tool", "floor")])


def test_clearance_with_no_checked_pair_is_infinite():
    """A lone robot whose only pair is allowed has clearance inf and no pair."""
    world = CollisionWorld([sphere("r/a", 0.1, "r"), sphere("r/b", 0.1, "r")], allowed_pairs=[("r/a", "r/b")])
    assert world.clearance() == Clearance(math.inf, None, None)
    assert world.in_collision() is False


# --------------------------------------------------------------------------------------
# Poses
# --------------------------------------------------------------------------------------


def test_segment_transform_maps_local_z_end_points_to_p0_and_p1():
    """For seeded random segments, including ones along +-Z, T (0, 0, -+L/2) gives p0, p1."""
    rng = np.random.default_rng(3)
    p0s = rng.uniform(-1.0, 1.0, size=(40, 3))
    directions = rng.normal(size=(40, 3))
    directions[:6] = [(0, 0, 1), (0, 0, -1), (1e-9, 0, 1), (0, -1e-9, -1), (1, 0, 0), (0, 1, 0)]
    p1s = p0s + rng.uniform(0.05, 2.0, size=(40, 1)) * directions
    for p0, p1 in zip(p0s, p1s, strict=True):
        T = segment_transform(p0, p1)
        half = 0.5 * np.linalg.norm(p1 - p0)
        np.testing.assert_allclose(T @ [0.0, 0.0, -half, 1.0], [*p0, 1.0], atol=1e-12)
        np.testing.assert_allclose(T @ [0.0, 0.0, half, 1.0], [*p1, 1.0], atol=1e-12)
        np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-12)
        assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_array_equal(T[3], [0.0, 0.0, 0.0, 1.0])
    batch = segment_transforms(p0s, p1s)  # more than the small-batch size: numpy path
    small = segment_transforms(p0s[:8], p1s[:8])  # plain-Python path
    single = np.stack([segment_transform(a, b) for a, b in zip(p0s, p1s, strict=True)])
    np.testing.assert_allclose(batch, single, atol=1e-14)
    np.testing.assert_allclose(small, single[:8], atol=1e-14)


def test_set_group_poses_round_trips_rotations_through_fcl():
    """Seeded random rotations and half turns about each axis come back from fcl unchanged."""
    rng = np.random.default_rng(11)
    half_turns = [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1, 1])]
    rotations = [random_rotation(rng) for _ in range(13)] + half_turns
    names = [f"r/s{i}" for i in range(len(rotations))]
    world = CollisionWorld([sphere(n, 0.01, "r") for n in names])
    Ts = np.stack([pose(rng.normal(size=3), R) for R in rotations])
    world.set_group_poses("r", Ts)
    for name, T in zip(names, Ts, strict=True):
        np.testing.assert_allclose(world.shape_pose(name), T, atol=POSE_TOL)
    drifted = Ts[0].copy()
    drifted[:3, :3] *= 1.0 + 1e-9  # numerical drift is normalised away
    world.set_group_poses("r", {names[0]: drifted})
    np.testing.assert_allclose(world.shape_pose(names[0]), Ts[0], atol=1e-8)


def test_in_collision_returns_a_plain_bool_for_both_answers():
    """in_collision returns exactly True or False (OMPL rejects numpy booleans)."""
    world = CollisionWorld([sphere("a/s", 0.5, "a"), sphere("b/s", 0.5, "b")])
    assert type(world.in_collision()) is bool and world.in_collision()
    world.set_group_poses("b", pose((2.0, 0.0, 0.0))[None])
    assert type(world.in_collision()) is bool and not world.in_collision()


# --------------------------------------------------------------------------------------
# Shapes and meshes
# --------------------------------------------------------------------------------------


def test_factories_build_validated_shapes():
    """Factories set kind, float sizes and group; meshes are copied and scaled."""
    assert box("b", [0.1, 0.2, 0.3], "g") == CollisionShape("b", ShapeKind.BOX, (0.1, 0.2, 0.3), "g")
    assert cylinder("c", 1, 2, "g").size == (1.0, 2.0)
    assert capsule("k", 0.1, 0.5, "g").kind is ShapeKind.CAPSULE
    assert sphere("s", 0.25, "g").size == (0.25,)
    source = trimesh.creation.box(extents=(1000.0, 2000.0, 3000.0))
    shape = mesh_shape("m", source, "g", scale=0.001)
    assert shape.kind is ShapeKind.MESH and shape.size == ()
    np.testing.assert_allclose(shape.mesh.extents, [1.0, 2.0, 3.0])
    np.testing.assert_allclose(source.extents, [1000.0, 2000.0, 3000.0])  # not modified


@pytest.mark.parametrize("suffix", [".stl", ".obj", ".ply"])
def test_load_mesh_reads_each_accepted_format_scaled(tmp_path, suffix):
    """A box exported in millimetres loads as a closed mesh in metres and collides."""
    path = tmp_path / f"part{suffix.upper()}"
    trimesh.creation.box(extents=(100.0, 200.0, 300.0)).export(path, file_type=suffix[1:])
    mesh = load_mesh(path, scale=0.001)
    np.testing.assert_allclose(mesh.extents, [0.1, 0.2, 0.3], atol=1e-6)
    assert mesh.metadata["file_path"] == str(path)
    world = CollisionWorld([sphere("r/s", 0.01, "r")], [(mesh_shape("part", mesh, "obs"), pose())])
    world.set_group_poses("r", pose((0.05 + 0.01 + 0.02, 0.0, 0.0))[None])
    assert world.clearance().distance == pytest.approx(0.02, abs=1e-6)


def test_error_classes_form_the_planner_hierarchy():
    """CollisionGeometryError is a SceneError is a PlannerError; SceneError names file and key."""
    assert issubclass(CollisionGeometryError, SceneError)
    assert issubclass(SceneError, PlannerError)
    assert issubclass(CollisionWorldError, PlannerError)
    assert str(SceneError("bad", file="s.toml", key="robots[0]")) == "s.toml: robots[0]: bad"
    assert str(SceneError("bad")) == "bad"


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: box("b", (0.1, -0.2, 0.3), "g"), r"box 'b'.*y=-0\.2"),
        (lambda: box("b", (0.1, 0.2), "g"), r"box 'b': size must be 3 positive"),
        (lambda: cylinder("c", math.nan, 0.1, "g"), r"cylinder 'c'.*radius=nan"),
        (lambda: capsule("k", 0.1, 0.0, "g"), r"capsule 'k'.*length=0\.0"),
        (lambda: sphere("s", math.inf, "g"), r"sphere 's'.*radius=inf"),
        (lambda: sphere("", 0.1, "g"), r"name must be a non-empty string, got ''"),
        (lambda: sphere("s", 0.1, ""), r"group must be a non-empty string"),
        (lambda: mesh_shape("m", trimesh.Trimesh(), "g"), r"mesh 'm' is empty"),
        (lambda: mesh_shape("m", open_box(), "g"), r"is_watertight is False: 4 boundary edges"),
        (lambda: mesh_shape("m", trimesh.creation.box(), "g", scale=-1), r"scale.*got -1"),
        (lambda: mesh_shape("m", "cube.stl", "g"), r"must be a trimesh.Trimesh, got str"),
    ],
)
def test_invalid_shapes_raise_naming_the_value(make, match):
    """Each invalid shape raises CollisionGeometryError naming the offending value."""
    with pytest.raises(CollisionGeometryError, match=match):
        make()


def test_inconsistent_winding_raises():
    """A closed mesh with one flipped triangle is rejected citing is_winding_consistent."""
    mesh = trimesh.creation.box()
    faces = mesh.faces.copy()
    faces[0] = faces[0][::-1]
    flipped = trimesh.Trimesh(mesh.vertices, faces, process=False)
    with pytest.raises(CollisionGeometryError, match=r"is_winding_consistent is False"):
        mesh_shape("m", flipped, "g")


def test_mesh_file_errors_name_the_file(tmp_path):
    """Missing, wrongly named, empty, unparsable and open mesh files raise naming the file."""
    with pytest.raises(CollisionGeometryError, match=r"nowhere\.stl: mesh file not found"):
        load_mesh(tmp_path / "nowhere.stl")
    step = tmp_path / "leg.step"
    step.write_text("ISO-10303-21;")
    with pytest.raises(CollisionGeometryError, match=r"'\.step'; accepted: \.stl, \.obj, \.ply"):
        load_mesh(step)
    empty = tmp_path / "empty.stl"
    empty.write_bytes(b"")
    with pytest.raises(CollisionGeometryError, match=r"empty\.stl: mesh is empty"):
        load_mesh(empty)
    garbage = tmp_path / "garbage.ply"
    garbage.write_text("not a ply file\n")
    with pytest.raises(CollisionGeometryError, match=r"garbage\.ply: cannot read mesh") as err:
        load_mesh(garbage)
    assert err.value.__cause__ is not None  # the parser's error is chained, not shown raw
    holed = tmp_path / "holed.stl"
    open_box().export(holed)
    with pytest.raises(CollisionGeometryError, match=r"holed\.stl\).*is_watertight is False"):
        mesh_shape("m", load_mesh(holed), "g")
    with pytest.raises(CollisionGeometryError, match=r"not a regular file"):
        load_mesh(tmp_path)


def test_degenerate_segments_raise():
    """Zero-length and non-finite segments raise naming the points or indices."""
    with pytest.raises(CollisionGeometryError, match=r"p0=\[1\.0, 2\.0, 3\.0\].*zero length"):
        segment_transform([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])
    with pytest.raises(CollisionGeometryError, match=r"p1 must be 3 finite numbers.*nan"):
        segment_transform([0.0, 0.0, 0.0], [0.0, math.nan, 1.0])
    p0s = np.zeros((20, 3))
    p1s = np.ones((20, 3))
    p1s[[4, 17]] = 0.0
    for n in (8, 20):  # plain-Python and numpy paths
        with pytest.raises(CollisionGeometryError, match=r"segments \[4(, 17)?\] have zero"):
            segment_transforms(p0s[:n], p1s[:n])
    p1s[[4, 17]] = math.inf
    with pytest.raises(CollisionGeometryError, match=r"segments \[4, 17\] contain NaN or inf"):
        segment_transforms(p0s, p1s)
    with pytest.raises(CollisionGeometryError, match=r"shape \(n, 3\), got \(3,\) and \(3,\)"):
        segment_transforms(np.zeros(3), np.ones(3))


# --------------------------------------------------------------------------------------
# World construction and query errors
# --------------------------------------------------------------------------------------


def test_world_construction_errors_name_the_culprit():
    """Duplicate names, bad allowed pairs and obstacle groups raise CollisionWorldError."""
    a, b, c = sphere("r/a", 0.1, "r"), sphere("r/b", 0.1, "r"), sphere("q/c", 0.1, "q")
    with pytest.raises(CollisionWorldError, match=r"'r/a' is used twice"):
        CollisionWorld([a, a])
    with pytest.raises(CollisionWorldError, match=r"spans groups 'q' and 'r'"):
        CollisionWorld([a, c], allowed_pairs=[("r/a", "q/c")])
    with pytest.raises(CollisionWorldError, match=r"'r/x' does not exist. Available: \['r/a'"):
        CollisionWorld([a, b], allowed_pairs=[("r/a", "r/x")])
    with pytest.raises(CollisionWorldError, match=r"two distinct shapes"):
        CollisionWorld([a, b], allowed_pairs=[("r/a", "r/a")])
    with pytest.raises(CollisionWorldError, match=r"'obs' is an obstacle"):
        CollisionWorld([a], [(sphere("obs", 0.1, "o"), pose())], allowed_pairs=[("r/a", "obs")])
    with pytest.raises(CollisionWorldError, match=r"group 'r', which is also a robot group"):
        CollisionWorld([a], [(sphere("r/wall", 0.1, "r"), pose())])
    with pytest.raises(CollisionWorldError, match=r"pose of 'w' must have shape \(4, 4\)"):
        CollisionWorld([a], [(sphere("w", 0.1, "o"), np.eye(3))])


def test_bad_poses_and_names_raise_naming_them():
    """Unknown groups, wrong pose shapes, NaN and non-rotation poses raise clearly."""
    world = CollisionWorld([sphere("r/a", 0.1, "r"), sphere("r/b", 0.1, "r")])
    with pytest.raises(CollisionWorldError, match=r"group 'x' does not exist. Available: \['r'\]"):
        world.set_group_poses("x", np.stack([pose(), pose()]))
    with pytest.raises(CollisionWorldError, match=r"must have shape \(2, 4, 4\).*got \(1, 4, 4\)"):
        world.set_group_poses("r", pose()[None])
    bad = np.stack([pose(), pose((0.0, math.nan, 0.0))])
    with pytest.raises(CollisionWorldError, match=r"pose of 'r/b': translation must be finite"):
        world.set_group_poses("r", bad)
    scaled = np.stack([pose(R=2.0 * np.eye(3)), pose()])
    with pytest.raises(CollisionWorldError, match=r"pose of 'r/a'.*not a rotation matrix"):
        world.set_group_poses("r", scaled)
    with pytest.raises(CollisionWorldError, match=r"'r/z' is not in robot group 'r'"):
        world.set_group_poses("r", {"r/z": pose()})
    with pytest.raises(CollisionWorldError, match=r"got the string 'r'; write groups=\['r'\]"):
        world.in_collision(groups="r")
    with pytest.raises(CollisionWorldError, match=r"groups is empty"):
        world.contacts(groups=[])
    with pytest.raises(CollisionWorldError, match=r"max_pairs must be an integer >= 1, got 0"):
        world.contacts(max_pairs=0)
