"""Tests of the compiled narrow phase: exact distances, depths and contact verdicts of primitive pairs.

References: fcl through :class:`CollisionWorld` (the independent implementation; exact for
separated pairs it solves in closed form, GJK/EPA with a looser tolerance otherwise),
configurations with known answers, and a direct numerical optimisation (scipy) over the
shapes' points or support functions.
"""

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from planner.geometry import CollisionWorld, box, capsule, cylinder, sphere
from planner.geometry.narrowphase import EXACT, compiled_shapes, pair_distance, pair_touches

KINDS = ("sphere", "capsule", "cylinder", "box")
FCL_EXACT = {frozenset(p) for p in (("sphere", "sphere"), ("sphere", "capsule"), ("sphere", "cylinder"),
                                    ("sphere", "box"), ("capsule", "capsule"), ("box", "box"))}
"""Pairs of kinds fcl measures exactly when apart (closed forms, GJK on two polytopes)."""


def random_shape(kind, name, rng):
    if kind == "sphere":
        return sphere(name, rng.uniform(0.02, 0.2), name)
    if kind == "capsule":
        return capsule(name, rng.uniform(0.01, 0.1), rng.uniform(0.05, 0.5), name)
    if kind == "cylinder":
        return cylinder(name, rng.uniform(0.01, 0.2), rng.uniform(0.02, 0.5), name)
    return box(name, rng.uniform(0.02, 0.5, 3), name)


def random_pose(rng, spread):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(rng.normal(size=4)).as_matrix()
    T[:3, 3] = rng.uniform(-spread, spread, 3)
    return T


def compiled(a, Ta, b, Tb):
    """The compiled arrays of the pair (a at Ta, b at Tb)."""
    K, Z, O = compiled_shapes([a, b])
    return K, Z, O, np.array([Ta, Tb])


def signed(a, Ta, b, Tb):
    return pair_distance(*compiled(a, Ta, b, Tb), 0, 1, math.inf, True, EXACT)


def touches(a, Ta, b, Tb, margin=0.0):
    return pair_touches(*compiled(a, Ta, b, Tb), 0, 1, margin)


def fcl_pair(a, Ta, b, Tb):
    """fcl's (signed distance, collision verdict) of the pair."""
    world = CollisionWorld([a], [(b, Tb)])
    world.set_group_poses(a.group, Ta[None])
    return world.clearance().distance, world.in_collision()


@pytest.mark.parametrize("ka, kb", list(itertools.combinations_with_replacement(KINDS, 2)))
def test_verdicts_agree_with_fcl_and_exact_distances_to_1e9(ka, kb):
    """On 300 seeded random pairs, verdicts equal fcl's; separated distances equal fcl's to 1e-9 where it is exact."""
    rng = np.random.default_rng(4 * KINDS.index(ka) + KINDS.index(kb))
    apart = 0
    for _ in range(300):
        a, b = random_shape(ka, "a", rng), random_shape(kb, "b", rng)
        Ta, Tb = random_pose(rng, 0.4), random_pose(rng, 0.4)
        d_fcl, hit_fcl = fcl_pair(a, Ta, b, Tb)
        d = signed(a, Ta, b, Tb)
        assert touches(a, Ta, b, Tb) == hit_fcl == (d <= 0.0), (d, d_fcl)
        assert abs(d - signed(b, Tb, a, Ta)) <= 1e-9 * max(abs(d), 1e-3)  # the order of the pair does not matter
        if d_fcl > 0.0 and frozenset((ka, kb)) in FCL_EXACT:
            assert abs(d - d_fcl) <= 1e-9 * max(d_fcl, 1e-3), (d, d_fcl)
            apart += 1
    assert apart > 0 or frozenset((ka, kb)) not in FCL_EXACT


def _ball_constraints(shape, T, part):
    """scipy constraints: the point x[part] lies in ``shape`` posed at T."""
    R, t, s = T[:3, :3], T[:3, 3], np.array(shape.size)

    def local(x):
        return R.T @ (x[part] - t)

    k = shape.kind.value
    if k == "box":
        return [{"type": "ineq", "fun": lambda x: s / 2 - np.abs(local(x))}]
    if k == "cylinder":
        return [{"type": "ineq", "fun": lambda x: s[0] ** 2 - local(x)[0] ** 2 - local(x)[1] ** 2},
                {"type": "ineq", "fun": lambda x: s[1] / 2 - abs(local(x)[2])}]
    if k == "capsule":
        return [{"type": "ineq", "fun": lambda x: s[0] ** 2 - local(x)[0] ** 2 - local(x)[1] ** 2
                 - max(abs(local(x)[2]) - s[1] / 2, 0.0) ** 2}]
    return [{"type": "ineq", "fun": lambda x: s[0] ** 2 - local(x) @ local(x)}]


def optimised_distance(a, Ta, b, Tb):
    """min |p - q| over p in a, q in b by SLSQP (a convex problem; its own accuracy ~1e-9 m)."""
    constraints = _ball_constraints(a, Ta, slice(0, 3)) + _ball_constraints(b, Tb, slice(3, 6))
    best = math.inf
    ca, cb = Ta[:3, 3], Tb[:3, 3]
    for x0 in (np.r_[ca, cb], np.r_[0.9 * ca + 0.1 * cb, 0.1 * ca + 0.9 * cb]):
        r = minimize(lambda x: (x[:3] - x[3:]) @ (x[:3] - x[3:]), x0,
                     jac=lambda x: np.r_[2 * (x[:3] - x[3:]), -2 * (x[:3] - x[3:])],
                     constraints=constraints, method="SLSQP", options={"maxiter": 1000, "ftol": 1e-18})
        if all(np.all(c["fun"](r.x) >= -1e-10) for c in constraints):
            best = min(best, math.sqrt(max(r.fun, 0.0)))
    return best


@pytest.mark.parametrize("ka, kb", [("capsule", "cylinder"), ("capsule", "box"), ("cylinder", "cylinder"),
                                    ("cylinder", "box")])
def test_separated_distances_without_a_closed_form_match_an_optimisation(ka, kb):
    """For the pairs fcl leaves to GJK, distances of 12 seeded separated pairs equal a direct minimisation to 1e-7."""
    rng = np.random.default_rng(7)
    checked = 0
    while checked < 12:
        a, b = random_shape(ka, "a", rng), random_shape(kb, "b", rng)
        Ta, Tb = random_pose(rng, 0.4), random_pose(rng, 0.4)
        d = signed(a, Ta, b, Tb)
        if d < 1e-3:
            continue
        ref = optimised_distance(a, Ta, b, Tb)
        assert abs(d - ref) <= 1e-7 * ref, (d, ref)
        checked += 1


def _support(shape, T, n):
    """The farthest point of the posed shape in unit direction n (sphere-swept shapes included)."""
    R, t, s = T[:3, :3], T[:3, 3], np.array(shape.size)
    u = R.T @ n
    k = shape.kind.value
    if k == "box":
        p = np.sign(u) * s / 2
    elif k == "cylinder":
        rho = math.hypot(u[0], u[1])
        p = np.array([s[0] * u[0] / rho, s[0] * u[1] / rho, math.copysign(s[1] / 2, u[2])])
    elif k == "capsule":
        p = np.array([0.0, 0.0, math.copysign(s[1] / 2, u[2])]) + s[0] * u
    else:
        p = s[0] * u
    return R @ p + t


def optimised_depth(a, Ta, b, Tb):
    """Penetration depth: min over unit n of h_a(n) + h_b(-n) (4000 directions, then Nelder-Mead from the best 6)."""
    i = np.arange(4000) + 0.5
    phi, theta = np.arccos(1 - 2 * i / 4000), np.pi * (1 + 5 ** 0.5) * i
    directions = np.c_[np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)]

    def overlap(n):
        n = n / np.linalg.norm(n)
        return (_support(a, Ta, n) - _support(b, Tb, -n)) @ n

    values = np.array([overlap(n) for n in directions])
    return min(minimize(overlap, directions[k], method="Nelder-Mead",
                        options={"xatol": 1e-12, "fatol": 1e-15, "maxiter": 4000}).fun for k in np.argsort(values)[:6])


@pytest.mark.parametrize("ka, kb", [("capsule", "capsule"), ("capsule", "cylinder"), ("capsule", "box"),
                                    ("cylinder", "cylinder"), ("cylinder", "box"), ("box", "box")])
def test_penetration_depths_match_an_optimisation(ka, kb):
    """Minus the distance of 6 seeded overlapping pairs equals the smallest separating translation to 1e-8."""
    rng = np.random.default_rng(11)
    checked = 0
    while checked < 6:
        a, b = random_shape(ka, "a", rng), random_shape(kb, "b", rng)
        Ta, Tb = random_pose(rng, 0.1), random_pose(rng, 0.1)
        d = signed(a, Ta, b, Tb)
        if d >= -1e-3:
            continue
        ref = optimised_depth(a, Ta, b, Tb)
        assert abs(-d - ref) <= 1e-8 * ref, (d, ref)
        checked += 1


def _translation(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _turned(T, axis, degrees):
    out = T.copy()
    axis = np.asarray(axis, dtype=float)
    out[:3, :3] = Rotation.from_rotvec(np.radians(degrees) * axis / np.linalg.norm(axis)).as_matrix()
    return out


def test_known_configurations():
    """Distances and depths of configurations with known answers (flat faces, rims, edges) are exact."""
    cube = box("cube", (0.2, 0.2, 0.2), "c")  # half size 0.1
    post = cylinder("post", 0.05, 0.4, "p")  # radius 0.05, half length 0.2
    rod = capsule("rod", 0.02, 0.3, "r")
    cases = [
        (post, _translation(0, 0, 0.1 + 0.2 + 0.03), cube, np.eye(4), 0.03),  # standing on the top face
        (post, _turned(_translation(0, 0, 0.1 + 0.05 + 0.01), (1, 0, 0), 90), cube, np.eye(4), 0.01),  # lying
        (post, _translation(0.1 + 0.05 - 0.02, 0, 0), cube, np.eye(4), -0.02),  # side pushed 2 cm into a face
        (post, _turned(_translation(0.05 + 0.1 + 0.2, 0, 0), (0, 1, 0), 90), post, np.eye(4), 0.1),  # end to side
        (rod, _translation(0.0, 0.0, 0.1 + 0.15 + 0.02 + 0.004), cube, np.eye(4), 0.004),  # capsule end cap
        (cube, _turned(_translation(0.1 + 0.1 * math.sqrt(2) + 0.05, 0, 0), (0, 0, 1), 45), cube, np.eye(4), 0.05),
        (cube, _translation(0.15, 0.0, 0.0), cube, np.eye(4), -0.05),  # two cubes overlapping by 5 cm
        (sphere("s", 0.05, "s"), _translation(0.05, 0.0, 0.0), cube, np.eye(4), -0.1),  # centre 5 cm inside
    ]
    for a, Ta, b, Tb, expected in cases:
        assert signed(a, Ta, b, Tb) == pytest.approx(expected, abs=1e-12), (a.name, b.name, expected)


def test_touching_counts_and_the_margin_is_inclusive():
    """Shapes 1e-7 m apart do not touch, 1e-7 m into each other do; a margin of 2e-7 m makes the first touch."""
    cube = box("cube", (0.2, 0.2, 0.2), "c")
    post = cylinder("post", 0.05, 0.4, "p")
    above = _turned(_translation(0.03, 0.01, 0.1 + 0.05 + 1e-7), (1, 1, 0), 90)
    below = _turned(_translation(0.03, 0.01, 0.1 + 0.05 - 1e-7), (1, 1, 0), 90)
    assert not touches(post, above, cube, np.eye(4))
    assert touches(post, below, cube, np.eye(4))
    assert touches(post, above, cube, np.eye(4), margin=2e-7)
    # inclusive: two balls exactly 0.5 apart touch with a margin of 0.5, not with one just below
    ball_a, ball_b = sphere("a", 0.25, "a"), sphere("b", 0.25, "b")
    assert touches(ball_a, _translation(1.0, 0.0, 0.0), ball_b, np.eye(4), margin=0.5)
    assert not touches(ball_a, _translation(1.0, 0.0, 0.0), ball_b, np.eye(4), margin=0.4999)


@pytest.mark.parametrize("ka, kb", [("capsule", "box"), ("cylinder", "box"), ("cylinder", "cylinder"),
                                    ("capsule", "cylinder"), ("box", "box")])
def test_verdicts_within_a_millimetre_of_contact_agree_with_fcl(ka, kb):
    """Pairs moved to within 1 mm of contact (50 seeded per kind pair, both sides) get fcl's verdict."""
    rng = np.random.default_rng(3)
    checked = 0
    while checked < 50:
        a, b = random_shape(ka, "a", rng), random_shape(kb, "b", rng)
        Ta, Tb = random_pose(rng, 0.3), random_pose(rng, 0.3)
        direction = Ta[:3, 3] - Tb[:3, 3]
        lo, hi = 0.0, 2.0  # a translated by s * direction: contact between lo (overlap) and hi (apart)
        moved = Ta.copy()
        moved[:3, 3] = Tb[:3, 3] + hi * direction
        if signed(a, moved, b, Tb) <= 0.0:
            continue
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            moved[:3, 3] = Tb[:3, 3] + mid * direction
            lo, hi = (mid, hi) if signed(a, moved, b, Tb) <= 0.0 else (lo, mid)
        offset = rng.uniform(-1e-3, 1e-3)
        moved[:3, 3] = Tb[:3, 3] + hi * direction + offset * direction / np.linalg.norm(direction)
        d = signed(a, moved, b, Tb)
        if abs(d) < 1e-6:  # closer than fcl's own GJK tolerance: no reference to compare with
            continue
        assert touches(a, moved, b, Tb) == fcl_pair(a, moved, b, Tb)[1], (d, offset)
        checked += 1


def test_a_thin_disc_by_a_face_is_never_missed_and_seen_apart_from_a_micrometre():
    """A tilted thin disc (a platform) whose rim enters a box face by 1e-9 .. 1e-6 m touches; 1 um away it does not."""
    rng = np.random.default_rng(9)
    disc = cylinder("disc", 0.33, 0.006, "d")
    plate = box("plate", (0.5, 2.0, 2.0), "p")  # its face x = 0.25 is larger than the disc
    for _ in range(100):
        tilt = Rotation.from_rotvec(rng.normal(size=3) * 0.3).as_matrix()
        common = Rotation.from_quat(rng.normal(size=4)).as_matrix()
        axis_x = tilt[0, 2]  # the disc's axis along the face normal
        lowest = -(0.33 * math.sqrt(1.0 - axis_x ** 2) + 0.003 * abs(axis_x))  # its rim's farthest point along -x
        for offset, expected in ((1e-6, True), (1e-7, True), (1e-9, True), (-1e-6, False), (-1e-5, False)):
            T_disc, T_plate = np.eye(4), np.eye(4)
            T_disc[:3, :3] = common @ tilt
            T_disc[:3, 3] = common @ np.array([0.25 - lowest - offset, 0.0, 0.0])
            T_plate[:3, :3] = common
            assert touches(disc, T_disc, plate, T_plate) == expected, (offset, signed(disc, T_disc, plate, T_plate))
