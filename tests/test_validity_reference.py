"""The planner's fast checks against references computed another way: kinematic verdicts, motions, collisions."""

import math
from pathlib import Path

import numpy as np
import pytest
from scene_text import tripod_robot

from kinematics import JointKind, SerialLink, solve_closure
from planner import SceneChecker, load_scene, task_vector
from planner.validity import RobotChecker

SCENES = Path(__file__).resolve().parent.parent / "scenes"

OPEN_CONES = ('limits = { "leg1_p.z" = [25, 50], "leg2_p.z" = [25, 50], "leg3_p.z" = [25, 50], '
              '"leg1_s.cone" = 180, "leg2_s.cone" = 180, "leg3_s.cone" = 180 }')
"""Strokes [25, 50], no cone: below the base plane (z < 0) the legs are in their limits, the robot out of its mode."""


@pytest.fixture(scope="module")
def tripod(tmp_path_factory):
    """A 3-SPS tripod with strokes [25, 50], no cone limit and thresholds 0.05."""
    text = 'name = "tripod"\nlength_unit = "m"\n' + tripod_robot(
        "t", '"platform.x" = 14, "platform.y" = 25, "platform.z" = 30',
        '"platform.x" = 14, "platform.y" = 25, "platform.z" = 31').replace(
        'limits = { "leg1_p.z" = [25, 50], "leg2_p.z" = [25, 50], "leg3_p.z" = [25, 50] }', OPEN_CONES)
    path = tmp_path_factory.mktemp("tripod") / "tripod.toml"
    path.write_text(text)
    return load_scene(path)


def reference_problems(sr, x_op: np.ndarray, guess: np.ndarray) -> tuple[set[str], np.ndarray]:
    """What is wrong at x_op by the symbolic model and reference measures: a subset of {limits, singular, working_mode}.

    The closure is solved by the model's Newton from ``guess`` (so both sides judge the same
    assembly branch); limits are read from the robot file and the scene, sigmas and det signs
    from ``Robot.singularity_report``, the working mode from the signs at the reference.
    """
    m, mech = sr.robot.model, sr.robot.mechanism
    x0 = guess.copy()
    x0[list(m.operational)] = x_op
    res = solve_closure(m.f_numeric, m.jacobian_numeric, x0, free=sorted(set(m.active) | set(m.passive)),
                        tol=1e-12, max_iter=100, scale=mech.length_scale())
    assert res.converged, f"the reference Newton does not close the loops at {x_op}"
    x, problems = res.x, set()
    for ln in mech.links:
        if not isinstance(ln, SerialLink):
            continue
        lim = ln.joint.limits
        for k, comp in enumerate(ln.joint.kind.components):
            label = f"{ln.name}.{comp}"
            lo, hi = sr.limits.get(label, ((lim.lower or [None] * 3)[k], (lim.upper or [None] * 3)[k]))
            v = x[m.variable(label).index]
            if (lo is not None and v < lo) or (hi is not None and v > hi):
                problems.add("limits")
        cone = sr.cones.get(ln.name, lim.cone)
        if cone is not None and ln.joint.kind in (JointKind.U, JointKind.S):
            rx, ry = (x[m.variable(f"{ln.name}.{c}").index] for c in ("rx", "ry"))
            if math.cos(rx) * math.cos(ry) < math.cos(cone):
                problems.add("limits")
    ms = sr.robot.singularity_report(x).measures
    if any(ms[k].sigma < sr.thresholds[k] for k in "NAB"):
        problems.add("singular")
    ref = sr.robot.singularity_report(sr.robot.analysis.x).measures
    if (ms["A"].det_sign, ms["B"].det_sign) != (ref["A"].det_sign, ref["B"].det_sign):
        problems.add("working_mode")
    return problems, x


def test_fast_path_agrees_with_the_reference_on_invalid_states(tripod):
    """The compiled fast path (solve_fast) accepts exactly the states the reference finds valid: singular, out-of-limit
    and out-of-mode states are refused by both, and at least 10 states of each kind alone are compared."""
    sr = tripod.robots[0]
    checker = RobotChecker(sr)
    rng = np.random.default_rng(0)
    kinds: dict[tuple[str, ...], int] = {}
    disagreements = []
    for _ in range(2000):
        x_op = np.array([rng.uniform(4, 25), rng.uniform(14, 36),
                         rng.uniform(-40, 50) if rng.random() < 0.5 else rng.uniform(-12, 12)])
        solved = checker.solve(x_op)  # the diagnosis path: the joint values even when invalid
        problems, x = reference_problems(sr, x_op, solved.x)
        assert checker.same_branch(solved.x, x)
        fast_valid = checker.solve_fast(x_op) is not None
        if fast_valid != (not problems):
            disagreements.append((x_op.tolist(), sorted(problems), fast_valid))
        key = tuple(sorted(problems))
        kinds[key] = kinds.get(key, 0) + 1
    assert not disagreements, disagreements[:5]
    for alone in [(), ("singular",), ("limits",), ("working_mode",)]:
        assert kinds.get(alone, 0) >= 10, (alone, kinds)


def test_motion_across_a_singularity_is_refused(tmp_path):
    """With thresholds 0, a straight motion from above the base plane to below it (through the type II
    singularity at z = 0) is refused at the crossing, though both states of the segment solve."""
    text = 'name = "cross"\nlength_unit = "m"\n' + tripod_robot(
        "t", '"platform.x" = 50, "platform.y" = 25, "platform.z" = 8',
        '"platform.x" = 50, "platform.y" = 25, "platform.z" = 30').replace(
        'limits = { "leg1_p.z" = [25, 50], "leg2_p.z" = [25, 50], "leg3_p.z" = [25, 50] }',
        OPEN_CONES.replace("[25, 50]", "[1, 90]")).replace(
        "thresholds = { N = 0.05, A = 0.05, B = 0.05 }", "thresholds = { N = 0.0, A = 0.0, B = 0.0 }").replace(
        '"platform.z" = [15, 45]', '"platform.z" = [-45, 45]').replace(
        '"platform.x" = [-5, 40]', '"platform.x" = [-5, 70]')
    (tmp_path / "cross.toml").write_text(text)
    checker = SceneChecker(load_scene(tmp_path / "cross.toml"))
    # beside the base plate (its legs almost level), so that nothing touches while crossing the base plane
    above, below = np.array([50.0, 25.0, 8.0]), np.array([50.0, 25.0, -8.0])
    assert checker.is_valid(above)
    assert checker.checkers["t"].solve(below).converged
    problem = checker.motion_problem(above, below)
    assert problem is not None
    where = float(problem.split("at ")[1].split(" ")[0])
    assert 0.5 < where <= 0.6, problem  # the first checked state past the middle of the segment, where z = 0
    assert "working mode" in problem or "changes sign" in problem, problem


# -- the broad phase against brute-force FCL -------------------------------------------------------

def _sample_states(checker: SceneChecker, rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """States between and around the tasks' starts and goals: most solve, some collide.

    Each robot's part is drawn again (up to 20 times) until it solves, so that scenes of
    many robots (tripod-octet) give states where every robot solves; with more than two
    robots the spread shrinks, so that some states are free of every contact too.
    """
    spread = 0.25 * min(1.0, 2.0 / len(checker.moving))
    out = []
    for _ in range(n):
        parts = []
        f = rng.uniform(0, 1)
        for r in checker.moving:
            start, goal = task_vector(r, "start"), task_vector(r, "goal")
            lo = np.array([r.bounds[lab][0] for lab in r.operational_labels])
            hi = np.array([r.bounds[lab][1] for lab in r.operational_labels])
            for _ in range(20):
                x = np.clip(start + f * (goal - start) + rng.normal(size=start.size) * spread * (hi - lo), lo, hi)
                if checker.checkers[r.name].solve_fast(np.ascontiguousarray(x)) is not None:
                    break
            parts.append(x)
        out.append(np.concatenate(parts))
    return out


def _agreement(scene, rng, n) -> tuple[int, int, list]:
    """(free, colliding, disagreements) over n states solved in both: the broad-phase checker against FCL alone."""
    fast = SceneChecker(scene)
    brute = SceneChecker(scene, precheck=False)
    free = colliding = 0
    disagreements = []
    for x in _sample_states(fast, rng, n):
        kinematic = all(fast.checkers[r.name].solve_fast(np.ascontiguousarray(p)) is not None
                        for r, p in zip(fast.moving, fast.split(x), strict=True))
        if not kinematic:
            continue
        a, b = fast.is_valid(x), brute.is_valid(x)
        free += b
        colliding += not b
        if a != b:
            disagreements.append((x.tolist(), a, b))
    return free, colliding, disagreements


@pytest.mark.parametrize("name", sorted(p.name for p in SCENES.glob("*.toml")))
def test_broad_phase_agrees_with_brute_force_fcl_on_shipped_scenes(name):
    """On every shipped scene, the checker with the compiled broad phase and with FCL alone give the same verdict."""
    free, colliding, disagreements = _agreement(load_scene(SCENES / name), np.random.default_rng(1), 400)
    assert not disagreements, disagreements[:3]
    assert free >= 20 and colliding >= 20, (free, colliding)


def _crowded_scene(rng: np.random.Generator, path: Path):
    """Two tripods among 40 random boxes, balls, cylinders and capsules scattered over and around them."""
    text = 'name = "crowded"\nlength_unit = "m"\n' + tripod_robot(
        "a", '"platform.x" = 14.4, "platform.y" = 25, "platform.z" = 25',
        '"platform.x" = 20, "platform.y" = 20, "platform.z" = 40') + tripod_robot(
        "b", '"platform.x" = 14.4, "platform.y" = 25, "platform.z" = 25',
        '"platform.x" = 10, "platform.y" = 30, "platform.z" = 40', "base = { translation = [0.8, 0.1, 0.0] }")
    for i in range(40):
        shape = rng.choice(["box", "sphere", "cylinder", "capsule"])
        size = {"box": rng.uniform(0.005, 0.06, 3), "sphere": rng.uniform(0.005, 0.03, 1),
                "cylinder": rng.uniform(0.004, 0.04, 2), "capsule": rng.uniform(0.004, 0.04, 2)}[shape]
        t = [rng.uniform(-0.1, 1.0), rng.uniform(-0.1, 0.7), rng.uniform(0.12, 0.55)]
        r = rng.uniform(-180, 180, 3)
        text += (f'[[obstacles]]\nname = "o{i}"\nshape = "{shape}"\nsize = {[float(s) for s in size]}\n'
                 f'pose = {{ translation = {t}, rotation = {[float(a) for a in r]} }}\n')
    path.write_text(text)
    return load_scene(path)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_broad_phase_agrees_with_brute_force_fcl_in_crowded_scenes(seed, tmp_path):
    """Among 40 random obstacles of every primitive kind, the broad phase never culls a pair FCL finds in contact."""
    rng = np.random.default_rng(seed)
    scene = _crowded_scene(rng, tmp_path / "crowded.toml")
    free, colliding, disagreements = _agreement(scene, rng, 600)
    assert not disagreements, disagreements[:3]
    assert free >= 10 and colliding >= 10, (free, colliding)


def _far_end(checker: SceneChecker, name: str, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The point of robot ``name``'s moving links farthest from their centre, and the outward direction there.

    The centre is the mean of the links' centres. Each link is a capsule, cylinder or sphere
    about a segment along its local z; its farthest point lies on the cap (capsule, sphere)
    or the rim (cylinder) at the end of the segment farther from the centre.
    """
    geometry = checker.geometry[name]
    base = checker.scene.robot(name).robot.mechanism.base
    poses = checker.shape_poses(name, q)
    links = [(ls.shape, T) for ls, T in zip(geometry.shapes, poses, strict=True) if ls.link != base]
    centre = np.mean([T[:3, 3] for _, T in links], axis=0)
    best, best_d = None, -1.0
    for shape, T in links:
        r = shape.size[0]
        half = 0.5 * shape.size[1] if shape.kind.name in ("CAPSULE", "CYLINDER") else 0.0
        axis = T[:3, 2]
        for end in (T[:3, 3] - half * axis, T[:3, 3] + half * axis):
            out = end - centre
            if shape.kind.name == "CYLINDER":  # the rim point on the side away from the centre
                radial = out - (out @ axis) * axis
                p = end + r * radial / np.linalg.norm(radial)
            else:
                p = end + r * out / np.linalg.norm(out)
            if np.linalg.norm(p - centre) > best_d:
                best, best_d = p, float(np.linalg.norm(p - centre))
    return best, (best - centre) / best_d


def test_broad_phase_sees_contacts_at_the_robots_extremities(tmp_path):
    """A 1 mm ball placed 0.2 mm into (or off) the robot's outermost link surface is in collision (or not) for the
    broad-phase checker exactly as for FCL alone: the enclosures never cull a contact at the robot's edge."""
    rng = np.random.default_rng(3)
    text = 'name = "edge"\nlength_unit = "m"\n' + tripod_robot(
        "t", '"platform.x" = 14.4, "platform.y" = 25, "platform.z" = 25',
        '"platform.x" = 20, "platform.y" = 20, "platform.z" = 40')
    path = tmp_path / "edge.toml"
    path.write_text(text)
    probe = SceneChecker(load_scene(path))
    rc = probe.checkers["t"]
    seen = {True: 0, False: 0, "static": 0}
    for _ in range(40):
        x_op = np.array([rng.uniform(5, 25), rng.uniform(15, 35), rng.uniform(20, 42)])
        q = rc.solve_fast(x_op)
        if q is None:
            continue
        point, u = _far_end(probe, "t", q)
        for gap in (-2e-4, 2e-4):  # a small ball: its enclosing box adds little to the robot's clearance
            centre = point + (0.001 + gap) * u
            path.write_text(text + f'[[obstacles]]\nname = "ball"\nshape = "sphere"\nsize = [0.001]\n'
                                   f'pose = {{ translation = {centre.tolist()} }}\n')
            scene = load_scene(path)
            checker = SceneChecker(scene)
            fast, brute = checker.is_valid(x_op), SceneChecker(scene, precheck=False).is_valid(x_op)
            assert fast == brute, (x_op.tolist(), gap, fast, brute)
            seen["static" if checker.static_contacts else brute] += 1
    assert seen[True] >= 10 and seen[False] >= 10, seen  # contacts of moving links, and near misses
