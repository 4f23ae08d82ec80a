"""Prioritized planning: robots planned one after another, earlier ones moving obstacles in time.

The alternative to joint planning (``planning.plan_scene`` in "joint" mode) for larger
teams: instead of one search in the compound operational space of every robot, each
robot with a task is planned alone, in its own operational space plus time, in order
(the scene's robot order, or an explicit ``order``). Both modes produce synchronized
trajectories on one time base, re-validated independently before they are reported.

Space-time of robot k
    The robot's operational coordinates, scaled as in joint mode (lengths divided by
    the robot's characteristic length L, angles in rad), plus a time coordinate
    ``t`` in [0, T_max]. T_max is the sum of the durations of the robots planned
    before (the time each arrives at its goal) plus ``HORIZON`` (3) times robot k's
    own straight-line duration at the common speed ``planning.SPEED`` (at least
    ``MIN_HORIZON``). OMPL sees time multiplied by ``TIME_WEIGHT`` (= SPEED): one
    second weighs like the distance covered in one second at the common speed, so
    the metric of the nearest-neighbour search is balanced between moving and waiting.

Valid states (x, t)
    Robot k is kinematically valid at x (closure solved in its working mode, joints
    within limits, sigma of N, A, B above thresholds: ``RobotChecker.solve``) and none
    of its links touches an obstacle, one of its own non-adjacent links, or another
    robot, where the other robots are posed as follows:
    - robots without a task stay at their assembled reference (they are obstacles);
    - robots planned before k are posed at time t along their trajectories (linear
      interpolation of a dense table of their joint solutions, at most
      ``TABLE_STEP`` apart in the scaled operational space); after the end of its
      trajectory a robot stays at its goal;
    - robots planned after k are at their START pose: they have not moved yet. (They
      will avoid robot k's trajectory when their turn comes; a goal of k that touches
      a later robot's start is therefore reported as such, not searched for.)

Valid motions (x0, t0) -> (x1, t1)
    Time increases strictly (t1 > t0), the speed |x1 - x0|_scaled / (t1 - t0) is at
    most ``V_MAX`` (2 x SPEED), and the motion is certified like in joint mode: the
    segment is sampled (at most ``operational_step`` apart in space, and in time so
    that no earlier robot moves more than that between samples), the joint solution
    is continued from sample to sample and agrees with a fresh solve at the end, the
    signs of det A and det B never change, samples are refined by bisection until no
    point of any link of robot k or of a moving earlier robot moves more than the
    checker's ``sweep_step`` between two of them and their sweeps added stay below the
    clearances at both samples (else the motion is refused after 12 halvings), and
    every sample is checked against the earlier robots posed at the sample's time.

Goal
    (x_goal, T_max): reaching it means arriving and waiting at the goal until T_max,
    the wait being a checked motion like any other (RRTConnect's connection step finds
    it). After T_max every earlier robot has stopped, so waiting longer stays valid.

After the search
    The path is shortened by OMPL's simplifier (with the same validators), then
    retimed locally: a segment slower than SPEED becomes a wait at its start, the same
    motion at SPEED, and a wait at its end, with the earliest departure (of
    ``RETIME_TRIES`` evenly spread) for which the three motions are valid, so a robot
    moves at the common speed as soon as it may instead of creeping. Its duration is
    the time it arrives at its goal for good.

Output
    Every robot (earlier, later, finished and waiting at its goal, or waiting at its
    start before moving) is resampled on ONE common time grid: the union of every
    robot's waypoint times, subdivided so that no robot moves more than
    ``planning.STEP`` (scaled) and no step lasts more than STEP / SPEED. Between grid
    times every robot's operational coordinates are linear in time, exactly what the
    independent re-validation (``revalidate``) interpolates. The steps carry the
    fields of ``planning.trajectory_entries`` (t, x_op, q, sigma, clearance), the
    trajectory is re-validated, and the outcome is a ``planning.PlanOutcome`` with
    ``"mode": "prioritized"``.

Limitations
    Prioritized planning is incomplete: an earlier robot never yields to a later one,
    so an order can fail where another order, or joint planning, succeeds (a goal on
    a later robot's start, a later robot boxed in by an earlier one's trajectory).
    Each robot gets the full time limit. The time-aware metric makes PRM (undirected
    roadmap, edges used backwards in time) unusable; it is refused. Only the "length"
    objective is available.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import state_space
from .exceptions import PlannerError
from .planning import SPEED, STEP, PlanOutcome, _spaces, diagnose_tasks, task_vector, validated_outcome
from .scene import Scene, SceneRobot
from .validity import REFINE, JointSolution, SceneChecker, _sweep, certify_step

HORIZON = 3.0
"""T_max of robot k: durations of the earlier robots + HORIZON x its straight-line duration at SPEED."""
MIN_HORIZON = STEP / SPEED
"""Smallest T_max [s] (a robot whose start is its goal, with nothing planned before it)."""
V_MAX = 2.0 * SPEED
"""Largest speed of a motion in the scaled operational space [L/s or rad/s]."""
TIME_WEIGHT = SPEED
"""OMPL's time coordinate is TIME_WEIGHT x t: one second weighs like SPEED characteristic lengths."""
TABLE_STEP = STEP / 4
"""Spacing of the joint tables that pose earlier robots (scaled operational space)."""


@dataclass
class TimedPath:
    """One robot's planned motion in time: piecewise linear in (x_op, t), at its goal from ``end`` on."""

    name: str
    """Robot name."""
    times: np.ndarray
    """Waypoint times, (n,) increasing from 0 [s]."""
    x_op: np.ndarray
    """Waypoint operational coordinates, (n, d) [robot unit, rad]."""
    scales: np.ndarray
    """Per coordinate: the characteristic length (lengths) or 1 (angles)."""
    end: float = 0.0
    """Arrival time at the goal, after which the robot does not move [s]."""
    table_t: np.ndarray = field(default_factory=lambda: np.zeros(1))
    """Times of the joint table, (m,) [s]."""
    table_q: np.ndarray = field(default_factory=lambda: np.zeros((1, 0)))
    """Joint solutions (every variable of X) at ``table_t``, (m, n_x)."""
    max_speed: float = 0.0
    """Largest scaled speed along the path."""

    def __post_init__(self) -> None:
        goal = self.x_op[-1]
        i = len(self.x_op) - 1
        while i > 0 and np.array_equal(self.x_op[i - 1], goal):
            i -= 1
        self.end = float(self.times[i])
        d = np.linalg.norm(np.diff(self.x_op, axis=0) / self.scales, axis=1)
        self.max_speed = float(np.max(d / np.diff(self.times))) if len(d) else 0.0

    def x_at(self, t: float) -> np.ndarray:
        """Operational coordinates at time t (start before 0, goal after the end)."""
        if t <= self.times[0]:
            return self.x_op[0].copy()
        if t >= self.times[-1]:
            return self.x_op[-1].copy()
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        f = (t - self.times[i]) / (self.times[i + 1] - self.times[i])
        return self.x_op[i] + f * (self.x_op[i + 1] - self.x_op[i])

    def q_at(self, t: float) -> np.ndarray:
        """Joint values at time t, linearly interpolated in the joint table."""
        tt = self.table_t
        if t <= tt[0]:
            return self.table_q[0]
        if t >= tt[-1]:
            return self.table_q[-1]
        i = int(np.searchsorted(tt, t, side="right")) - 1
        f = (t - tt[i]) / (tt[i + 1] - tt[i])
        return self.table_q[i] + f * (self.table_q[i + 1] - self.table_q[i])


class SpaceTimeChecker:
    """Validity of states (x, t) and motions of one robot among the robots planned before it.

    Vectors are OMPL's: the scaled operational coordinates, then TIME_WEIGHT x t.
    """

    def __init__(self, checker: SceneChecker, robot: SceneRobot, earlier: Sequence[TimedPath],
                 scales: np.ndarray, geometry_radii: dict[str, np.ndarray]) -> None:
        self.checker = checker
        self.robot = robot
        self.name = robot.name
        self.rc = checker.checkers[robot.name]
        self.earlier = list(earlier)
        self.scales = scales
        self.radii = geometry_radii
        self.groups = [robot.name]
        self.ends = {p.name: p.end for p in self.earlier}
        self.moving_until = max((p.end for p in self.earlier), default=0.0)
        self.earlier_speed = max((p.max_speed for p in self.earlier), default=0.0)
        self._posed_at: dict[str, float] = {}
        self.n_checks = 0
        self.n_motion_checks = 0

    # -- helpers ------------------------------------------------------------------------------
    def split(self, y: np.ndarray) -> tuple[np.ndarray, float]:
        """OMPL vector -> (operational coordinates [robot unit, rad], time [s])."""
        return np.asarray(y[:-1], dtype=float) * self.scales, float(y[-1]) / TIME_WEIGHT

    def earlier_poses(self, t: float, only_moving: bool = False) -> dict[str, np.ndarray]:
        """Shape poses of the earlier robots at time t (only those still moving at t if ``only_moving``)."""
        return {p.name: self.checker.shape_poses(p.name, p.q_at(t))
                for p in self.earlier if not only_moving or t < p.end}

    def pose_earlier(self, t: float) -> None:
        """Pose every earlier robot at time t in the checker's collision world (skipping unchanged ones)."""
        for p in self.earlier:
            last = self._posed_at.get(p.name)
            if last is not None and (last == t or (last >= p.end and t >= p.end)):
                continue
            self.checker.world.set_group_poses(p.name, self.checker.shape_poses(p.name, p.q_at(t)))
            self._posed_at[p.name] = t

    def collides(self, t: float, poses: np.ndarray) -> bool:
        """Whether robot k, posed at ``poses``, touches anything with the earlier robots at time t."""
        self.pose_earlier(t)
        self.checker.world.set_group_poses(self.name, poses)
        return self.checker.world.in_collision(self.groups)

    def clearance(self, t: float, poses: np.ndarray) -> float:
        """Robot k's clearance (<= 0: contact) to everything, with the earlier robots at time t."""
        self.pose_earlier(t)
        self.checker.world.set_group_poses(self.name, poses)
        return self.checker.world.clearance(self.groups).distance

    def contacts(self, t: float, x: np.ndarray) -> list[str]:
        """Every reason why robot k is invalid at (x, t), for people."""
        s = self.rc.solve(x)
        if not s.converged:
            return [str(s.problem)]
        reasons = [m for m, _ in self.rc.problems(s.x, s.sigma, s.det_signs)]
        self.pose_earlier(t)
        self.checker.world.set_group_poses(self.name, self.checker.shape_poses(self.name, s.x))
        reasons += [f"collision: {a} touches {b}" for a, b in self.checker.world.contacts(self.groups, max_pairs=10)]
        return reasons

    # -- states -------------------------------------------------------------------------------
    def is_valid(self, y: np.ndarray) -> bool:
        """Validity of the state y (OMPL's validity callback); exact bool."""
        self.n_checks += 1
        x, t = self.split(y)
        s = self.rc.solve(x)
        if s.problem or not s.converged:
            return False
        return not self.collides(t, self.checker.shape_poses(self.name, s.x))

    # -- motions ------------------------------------------------------------------------------
    def check_motion(self, y0: np.ndarray, y1: np.ndarray) -> bool:
        """Certified validity of the motion y0 -> y1 (module docstring); exact bool."""
        return self.motion_problem(y0, y1) is None

    def motion_problem(self, y0: np.ndarray, y1: np.ndarray, *, max_depth: int = 12) -> str | None:
        """None when the motion y0 -> y1 is valid, else what is wrong and where (fraction of the motion)."""
        self.n_motion_checks += 1
        x0, t0 = self.split(y0)
        x1, t1 = self.split(y1)
        if not t1 > t0:
            return f"time does not increase ({t0:.6g} s -> {t1:.6g} s)"
        dist = float(np.linalg.norm((x1 - x0) / self.scales))
        if dist > V_MAX * (t1 - t0) * (1 + 1e-9):
            return f"too fast: {dist / (t1 - t0):.4g} > {V_MAX:g} (scaled units per second)"
        still = dist == 0.0
        start = self.rc.solve(x0)
        if start.problem or not start.converged:
            return f"at 0: {start.problem}"
        step = self.checker.operational_step()
        overlap = max(0.0, min(t1, self.moving_until) - t0)
        n = max(1, math.ceil(dist / step), math.ceil(overlap * self.earlier_speed / step))
        prev_f, prev = 0.0, start
        prev_k = self.checker.shape_poses(self.name, start.x)
        prev_e = self.earlier_poses(t0, only_moving=True)
        prev_d = self.clearance(t0, prev_k)
        if prev_d <= 0.0:
            return "at 0: collision"
        stack = [k / n for k in range(n, 0, -1)]
        depth = {f: 0 for f in stack}
        while stack:
            f = stack[-1]
            t = t0 + f * (t1 - t0)
            if still:
                s, poses_k = start, prev_k
            else:
                s = self.rc.solve(x0 + f * (x1 - x0), prev.x)
                if s.problem or not s.converged:
                    return f"at {f:.4f} of the motion (t = {t:.4g} s): {s.problem}"
                if any(a and b and a != b for a, b in zip(prev.det_signs, s.det_signs, strict=True)):
                    return f"at {f:.4f} of the motion: det A or det B changes sign: a singularity is crossed"
                poses_k = self.checker.shape_poses(self.name, s.x)
            poses_e = {p.name: self.checker.shape_poses(p.name, p.q_at(t)) for p in self.earlier if p.name in prev_e}
            own = 0.0 if still else _sweep(prev_k, poses_k, self.radii[self.name])
            others = max([_sweep(prev_e[name], P, self.radii[name]) for name, P in poses_e.items()], default=0.0)
            if max(own, others) > self.checker.sweep_step and depth[f] < max_depth:
                mid = 0.5 * (prev_f + f)
                depth[mid] = depth[f] + 1
                stack.append(mid)
                continue
            d = self.clearance(t, poses_k)
            if d <= 0.0:
                pair = self.checker.world.contacts(self.groups, max_pairs=1)
                what = f"collision {pair[0][0]} - {pair[0][1]}" if pair else "collision"
                return f"at {f:.4f} of the motion (t = {t:.4g} s): {what}"
            verdict = certify_step(own + others, prev_d, d, depth[f], max_depth)
            if verdict is REFINE:
                mid = 0.5 * (prev_f + f)
                depth[mid] = depth[f] + 1
                stack.append(mid)
                continue
            if verdict is not None:
                return f"at {f:.4f} of the motion (t = {t:.4g} s): {verdict}"
            stack.pop()
            prev_f, prev, prev_k, prev_d = f, s, poses_k, d
            prev_e = {name: P for name, P in poses_e.items() if t < self.ends[name]}
        if not still:
            fresh = self.rc.solve(x1)
            if not fresh.converged or not self.rc.same_branch(fresh.x, prev.x):
                return "the solution continued along the motion differs from a fresh solve at its end"
        return None


def _joint_table(checker: SceneChecker, path: TimedPath) -> None:
    """Fill ``path``'s joint table by continuation along it, samples at most TABLE_STEP apart."""
    rc = checker.checkers[path.name]
    ts, qs = [], []
    prev: JointSolution | None = None
    for i in range(len(path.times)):
        if i == 0:
            fracs = [0.0]
        else:
            d = float(np.linalg.norm((path.x_op[i] - path.x_op[i - 1]) / path.scales))
            n = max(1, math.ceil(d / TABLE_STEP))
            fracs = [j / n for j in range(1, n + 1)]
        for f in fracs:
            if i == 0:
                x, t = path.x_op[0], path.times[0]
            else:
                x = path.x_op[i - 1] + f * (path.x_op[i] - path.x_op[i - 1])
                t = path.times[i - 1] + f * (path.times[i] - path.times[i - 1])
            s = rc.solve(x, None if prev is None else prev.x)
            if not s.converged or s.problem:
                raise PlannerError(f"robot {path.name!r}: its certified path has an invalid state at t = {t:.4g} s: "
                                   f"{s.problem}")
            ts.append(float(t))
            qs.append(s.x.copy())
            prev = s
    path.table_t = np.array(ts)
    path.table_q = np.array(qs)


RETIME_TRIES = 8
"""How many departure times the retiming tries per segment."""


def _retime(st: SpaceTimeChecker, ys: np.ndarray) -> np.ndarray:
    """Wait, hurry, wait: each segment slower than SPEED becomes the same motion at SPEED, started as early as valid.

    A segment a -> b of duration span whose motion takes ``fast`` at SPEED is replaced by
    a wait at a until t_d, the motion at SPEED, and a wait at b, for the earliest of
    RETIME_TRIES departure times t_d evenly spread over [t_a, t_b - fast] for which the
    three motions are valid; it is kept when none is.
    """
    out = [ys[0]]
    for a, b in zip(ys[:-1], ys[1:], strict=True):
        dist = float(np.linalg.norm(b[:-1] - a[:-1]))
        ta, tb = a[-1] / TIME_WEIGHT, b[-1] / TIME_WEIGHT
        fast = dist / SPEED
        if dist > 0 and tb - ta > fast * (1 + 1e-6):
            for j in range(RETIME_TRIES):
                td = ta + (tb - fast - ta) * j / RETIME_TRIES
                depart, arrive = a.copy(), b.copy()
                depart[-1], arrive[-1] = td * TIME_WEIGHT, (td + fast) * TIME_WEIGHT
                pieces = [p for p in (a, depart, arrive, b) if p is a or p[-1] > a[-1]]
                pieces = [p for i, p in enumerate(pieces) if i == 0 or p[-1] > pieces[i - 1][-1]]
                if all(st.check_motion(p, q) for p, q in zip(pieces[:-1], pieces[1:], strict=True)):
                    out += pieces[1:-1]
                    break
        out.append(b)
    return np.array(out)


def plan_prioritized(
    scene: Scene,
    *,
    order: Sequence[str] | None = None,
    planner: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    simplify: bool | None = None,
    objective: str | None = None,
    factor: int = 10,
    progress: Callable[[str, float, int], None] | None = None,
    verbose: bool = False,
) -> PlanOutcome:
    """Plan the tasks of ``scene`` one robot after another in space-time; re-validate before returning.

    Args:
        scene: the scene.
        order: names of the robots with a task, in planning order (default: scene order);
            every robot with a task must appear once.
        planner, time_limit, seed, simplify: override the scene's ``[planning]``
            settings; the time limit applies to each robot's search.
        objective: "length" only (the margin objective is a joint-mode feature).
        factor: resolution factor of the independent re-validation.
        progress: ``progress(stage, elapsed_s, count)``.
        verbose: show OMPL's console output.
    """
    settings = scene.planning
    planner = planner or settings.planner
    time_limit = settings.time if time_limit is None else time_limit
    seed = settings.seed if seed is None else seed
    simplify = settings.simplify if simplify is None else simplify
    objective = objective or settings.objective
    if objective != "length":
        raise PlannerError(f"objective {objective!r} is not available in prioritized mode; accepted: length")
    if str(planner).lower() == "prm":
        raise PlannerError("PRM cannot plan in space-time: its roadmap edges are undirected and would be "
                           "followed backwards in time; choose RRTConnect, RRT, RRTstar, BITstar or KPIECE1")
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    checker = SceneChecker(scene)
    timings["setup_s"] = time.perf_counter() - t0
    tasked = checker.moving
    if not tasked:
        return PlanOutcome(False, f"scene {scene.name!r} has no task: nothing to plan", checker=checker)
    if order is None:
        robots = list(tasked)
    else:
        names = [r.name for r in tasked]
        if sorted(order) != sorted(names):
            raise PlannerError(f"order {list(order)} must name every robot with a task exactly once: {names}")
        robots = [scene.robot(n) for n in order]

    # every robot is at its start at t = 0 and at its goal at the end: both sets must be valid together
    start_all = np.concatenate([task_vector(r, "start") for r in tasked])
    goal_all = np.concatenate([task_vector(r, "goal") for r in tasked])
    diagnosis, message = diagnose_tasks(checker, start_all, goal_all)
    if diagnosis:
        return PlanOutcome(False, message, diagnosis, checker=checker, timings=timings)

    from .robot_geometry import derive_geometry

    radii = {r.name: derive_geometry(r).bounding_radii for r in scene.robots}
    starts = {r.name: checker.checkers[r.name].solve(task_vector(r, "start")).x for r in robots}
    paths: list[TimedPath] = []
    per_robot: list[dict] = []
    result = None
    n_checks = n_motion = 0
    planning_s = simplify_s = 0.0
    t_search = time.perf_counter()
    for k, sr in enumerate(robots):
        label = f"robot {sr.name!r} ({k + 1} of {len(robots)} in the planning order {[r.name for r in robots]})"
        for later in robots[k + 1:]:  # not moved yet: at their start
            checker.pose_robot(later.name, starts[later.name])
        spaces, scales = _spaces([sr])
        space = spaces[0]
        xs, xg = task_vector(sr, "start"), task_vector(sr, "goal")
        straight = float(np.linalg.norm((xg - xs) / scales)) / SPEED
        t_max = max(sum(p.end for p in paths) + HORIZON * straight, MIN_HORIZON)
        tname = "t" if "t" not in [c.name for c in space.coordinates] else "time"
        space = state_space.RobotSpace(space.robot, (*space.coordinates,
                                                     state_space.Coordinate(tname, 0.0, t_max * TIME_WEIGHT)),
                                       space.rotation)
        st = SpaceTimeChecker(checker, sr, paths, scales, radii)
        for what, x, t in (("start", xs, 0.0), ("goal", xg, t_max)):
            if not st.is_valid(np.r_[x / scales, t * TIME_WEIGHT]):
                reasons = st.contacts(t, x)
                later = [r.name for r in robots[k + 1:]]
                note = (f" (robots {later} are at their start: they have not moved yet)"
                        if later and any(f"{n}/" in r for r in reasons for n in later) else "")
                msg = (f"{label} could not be planned: its {what} at t = {t:.4g} s is invalid: "
                       f"{'; '.join(reasons) or 'invalid'}{note}")
                return PlanOutcome(False, msg, checker=checker, timings=timings)

        def ompl_progress(elapsed: float, n: int, base=n_checks) -> None:
            if progress:
                progress("planning", time.perf_counter() - t_search, base + n)

        result = state_space.plan(
            [space], st.is_valid, st.check_motion, np.r_[xs / scales, 0.0], np.r_[xg / scales, t_max * TIME_WEIGHT],
            planner=planner, time_limit=time_limit, seed=seed, simplify=simplify, progress=ompl_progress,
            verbose=verbose,
        )
        planning_s += result.planning_time
        simplify_s += result.simplify_time
        if not result.found:
            n_checks += st.n_checks
            n_motion += st.n_motion_checks
            timings.update(planning_s=planning_s, simplify_s=simplify_s, total_s=time.perf_counter() - t0)
            return PlanOutcome(False, f"{label} could not be planned: {result.message}", result=result,
                               checker=checker, timings=timings)
        ys = np.array(result.path, dtype=float)
        if not np.allclose(ys[-1], np.r_[xg / scales, t_max * TIME_WEIGHT], rtol=0, atol=1e-9):
            return PlanOutcome(False, f"{label} could not be planned: the path does not end at the goal "
                               f"({result.message})", result=result, checker=checker, timings=timings)
        t1 = time.perf_counter()
        ys = _retime(st, ys)
        retime_s = time.perf_counter() - t1
        n_checks += st.n_checks
        n_motion += st.n_motion_checks
        x_op = ys[:, :-1] * scales
        x_op[np.all(ys[:, :-1] == ys[0, :-1], axis=1)] = xs  # the exact start and goal, also in the waits
        x_op[np.all(ys[:, :-1] == ys[-1, :-1], axis=1)] = xg
        times = ys[:, -1] / TIME_WEIGHT
        times[0] = 0.0
        path = TimedPath(sr.name, times, x_op, scales)
        _joint_table(checker, path)
        paths.append(path)
        per_robot.append({"name": sr.name, "t_max_s": t_max, "end_s": path.end, "waypoints": len(path.times),
                          "planning_s": result.planning_time, "simplify_s": result.simplify_time,
                          "retime_s": retime_s, "validity_checks": st.n_checks,
                          "motion_checks": st.n_motion_checks, "vertices": result.stats.vertices,
                          "message": result.message})
    timings["planning_s"] = planning_s
    timings["simplify_s"] = simplify_s
    timings["search_total_s"] = time.perf_counter() - t_search

    entries = _entries(checker, tasked, {p.name: p for p in paths})
    stats = {"validity_checks": n_checks, "motion_checks": n_motion,
             "vertices": sum(p["vertices"] or 0 for p in per_robot),
             "ompl_status": result.stats.ompl_status, "robots": per_robot}
    message = "; ".join(f"{p['name']}: {p['message']}, arrives at {p['end_s']:.3g} s" for p in per_robot)
    return validated_outcome(scene, entries, result, checker, timings, t0, progress, factor,
                             header={"planner": result.planner, "seed": seed, "mode": "prioritized",
                                     "objective": objective, "order": [r.name for r in robots]},
                             stats=stats, message=message)


def common_times(paths: Sequence[TimedPath]) -> np.ndarray:
    """The common time grid: every waypoint time up to the last arrival, subdivided (module docstring)."""
    t_end = max(p.end for p in paths)
    knots = np.unique(np.concatenate([[0.0, t_end], *[p.times[p.times < t_end] for p in paths]]))
    grid = [0.0]
    for a, b in zip(knots[:-1], knots[1:], strict=True):
        move = max(float(np.linalg.norm((p.x_at(b) - p.x_at(a)) / p.scales)) for p in paths)
        n = max(1, math.ceil(move / STEP), math.ceil((b - a) / (STEP / SPEED)))
        grid += [a + (b - a) * j / n for j in range(1, n + 1)]
    grid[-1] = float(t_end)
    return np.array(grid)


def _entries(checker: SceneChecker, tasked: Sequence[SceneRobot], paths: dict[str, TimedPath]) -> list[dict]:
    """Trajectory entries of every robot with a task on the common grid, fields as ``planning.trajectory_entries``."""
    times = common_times(list(paths.values()))
    per_robot: dict[str, list[dict]] = {r.name: [] for r in tasked}
    prev: dict[str, np.ndarray | None] = {r.name: None for r in tasked}
    for t in times:
        sols = {}
        for r in tasked:
            x = paths[r.name].x_at(float(t))
            s = checker.checkers[r.name].solve(x, prev[r.name])
            sols[r.name] = (x, s)
            prev[r.name] = s.x
            checker.pose_robot(r.name, s.x)
        clearance = checker.world.clearance().distance
        for r in tasked:
            x, s = sols[r.name]
            m = r.robot.model
            per_robot[r.name].append({
                "t": float(t),
                "x_op": [float(v) for v in x],
                "q": {v.name: float(s.x[v.index]) for v in m.variables},
                "sigma": {key: float(s.sigma[key]) for key in "NAB"},
                "clearance": float(clearance),
            })
    entries = []
    for r in tasked:
        m = r.robot.model
        entries.append({
            "name": r.name, "model": r.model,
            "base_pose": r.T_world_base.tolist(), "scale": r.scale,
            "color": list(r.color),
            "operational": list(r.operational_labels),
            "variables": [{"name": v.name, "label": v.label, "kind": v.kind.value} for v in m.variables],
            "thresholds": dict(r.thresholds),
            "steps": per_robot[r.name],
        })
    return entries
