"""Space-time for prioritized planning: timed paths of the robots planned before, and validity among them.

The rules (valid states (x, t), valid motions, the speed limit) are stated in
:mod:`planner.planning.prioritized`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..scene import SceneRobot
from ..validity import (
    RAKE,
    REFINE,
    JointSolution,
    Rejections,
    SceneChecker,
    bisect_walk,
    certify_step,
    rake_order,
    sweep_bound,
)
from .tasks import SPEED

V_MAX = 2.0 * SPEED
"""Largest speed of a motion in the scaled operational space [L/s or rad/s]."""
TIME_WEIGHT = SPEED
"""OMPL's time coordinate is TIME_WEIGHT x t: one second weighs like SPEED characteristic lengths."""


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
        self.rejections = Rejections()
        """What the search of this robot refused, by reason (its robot checker counts here from now on)."""
        self.rc.rejections = self.rejections
        # the largest clearance robot k's pairs may be held to (conservative for the motion bound)
        self.need = max([checker.clearance_of[robot.name]]
                        + [c for n, c in checker.clearance_of.items() if n != robot.name])

    # -- helpers ------------------------------------------------------------------------------
    def split(self, y: np.ndarray) -> tuple[np.ndarray, float]:
        """OMPL vector -> (operational coordinates [robot unit, rad], time [s])."""
        return np.asarray(y[:-1], dtype=float) * self.scales, float(y[-1]) / TIME_WEIGHT

    def earlier_poses(self, t: float, only_moving: bool = False) -> dict[str, np.ndarray]:
        """Shape poses of the earlier robots at time t (only those still moving at t if ``only_moving``)."""
        return {p.name: self.checker.shape_poses(p.name, p.q_at(t))
                for p in self.earlier if not only_moving or t < p.end}

    def pose_earlier(self, t: float, known: dict[str, np.ndarray] | None = None) -> None:
        """Pose every earlier robot at time t in the checker's pose buffer (skipping unchanged ones).

        ``known``: poses at t already computed for some of them.
        """
        for p in self.earlier:
            last = self._posed_at.get(p.name)
            if last is not None and (last == t or (last >= p.end and t >= p.end)):
                continue
            poses = known.get(p.name) if known else None
            self.checker.place(p.name, poses if poses is not None else self.checker.shape_poses(p.name, p.q_at(t)))
            self._posed_at[p.name] = t

    def collides(self, t: float, poses: np.ndarray) -> bool:
        """Whether robot k, posed at ``poses``, touches anything (or comes within a clearance) at time t."""
        self.pose_earlier(t)
        self.checker.place(self.name, poses)
        return self.checker.collides(self.groups)

    def clearance(self, t: float, poses: np.ndarray, known: dict[str, np.ndarray] | None = None) -> float:
        """Lower bound of robot k's clearance to everything (0: contact), with the earlier robots at time t.

        Capped at the checker's ``clearance_cap``: farther shapes cannot matter to a motion step.
        With safety distances: what is left beyond each pair's clearance. ``known`` as for
        :meth:`pose_earlier`.
        """
        self.pose_earlier(t, known)
        self.checker.place(self.name, poses)
        return self.checker.clearance_bound(self.groups)

    def count_collision(self, x: np.ndarray) -> None:
        """Count a state refused by :meth:`collides` (the buffer posed as it left it), with the pair."""
        c = self.checker
        hit = c.collision.hit()
        if c.static_violation is not None or c.static_contacts:
            hit = c._static_pair()
        c.count_collision(x, hit, self.groups, self.rejections)

    def contacts(self, t: float, x: np.ndarray) -> list[str]:
        """Every reason why robot k is invalid at (x, t), for people."""
        s = self.rc.solve(x)
        if not s.converged:
            return [str(s.problem)]
        reasons = [m for m, _ in self.rc.problems(s.x, s.sigma, s.det_signs)]
        self.pose_earlier(t)
        self.checker.place(self.name, self.checker.shape_poses(self.name, s.x))
        reasons += [f"collision: {a} touches {b}" for a, b in self.checker.collision.contacts(self.groups, 10)]
        violation = self.checker.clearance_violation(self.name) if self.need > 0.0 and not reasons else None
        if violation is not None:
            (a, b), d, need = violation
            unit = self.checker.scene.length_unit
            reasons.append(f"clearance: {a} - {b} {d:.4g} {unit} apart, closer than the clearance {need:g} {unit}")
        return reasons

    # -- states -------------------------------------------------------------------------------
    def is_valid(self, y: np.ndarray) -> bool:
        """Validity of the state y (OMPL's validity callback); exact bool."""
        self.n_checks += 1
        x, t = self.split(y)
        q = self.rc.solve_fast(np.ascontiguousarray(x))  # counts its refusals in self.rejections
        if q is None:
            return False
        if self.collides(t, self.checker.shape_poses(self.name, q)):
            self.count_collision(x)
            return False
        return True

    # -- motions ------------------------------------------------------------------------------
    def check_motion(self, y0: np.ndarray, y1: np.ndarray) -> bool:
        """Certified validity of the motion y0 -> y1 (module docstring); exact bool."""
        return self.motion_problem(y0, y1) is None

    def motion_problem(self, y0: np.ndarray, y1: np.ndarray, *, max_depth: int = 12) -> str | None:
        """None when the motion y0 -> y1 is valid, else what is wrong and where (fraction of the motion)."""
        self.n_motion_checks += 1
        problem, reason = self._motion_problem(y0, y1, max_depth)
        if problem is not None:
            self.rejections.motion(reason)
        return problem

    def _motion_problem(self, y0: np.ndarray, y1: np.ndarray, max_depth: int) -> tuple[str | None, str]:
        """(what is wrong with the motion y0 -> y1 or None, its MOTION_REASONS entry)."""
        x0, t0 = self.split(y0)
        x1, t1 = self.split(y1)
        if not t1 > t0:
            return f"time does not increase ({t0:.6g} s -> {t1:.6g} s)", "time"
        dist = float(np.linalg.norm((x1 - x0) / self.scales))
        if dist > V_MAX * (t1 - t0) * (1 + 1e-9):
            return f"too fast: {dist / (t1 - t0):.4g} > {V_MAX:g} (scaled units per second)", "speed"
        start = self.rc.solve(x0)
        if start.problem or not start.converged:
            return f"at 0: {start.problem}", "state"
        step = self.checker.operational_step()
        overlap = max(0.0, min(t1, self.moving_until) - t0)
        n = max(1, math.ceil(dist / step), math.ceil(overlap * self.earlier_speed / step))
        problem = self._rake(x0, x1, t0, t1, n, start)
        if problem[0] is not None:
            return problem
        walk = _SpaceTimeWalk(self, x0, x1, t0, t1, start, still=dist == 0.0, max_depth=max_depth)
        if walk.d <= 0.0:
            return "at 0: collision", "clearance" if self.need > 0.0 else "collision"
        problem = bisect_walk(n, walk.step)
        if problem is not None:
            return problem, walk.reason
        if not walk.still:
            fresh = self.rc.solve(x1)
            if not fresh.converged or not self.rc.same_branch(fresh.x, walk.prev_x):
                return "the solution continued along the motion differs from a fresh solve at its end", "branch_jump"
        return None, ""

    def _rake(self, x0: np.ndarray, x1: np.ndarray, t0: float, t1: float, n: int,
              start: JointSolution) -> tuple[str | None, str]:
        """Why a state k/n of the motion (coarse to fine, as the scene checker rakes) certainly fails, or None,
        with its MOTION_REASONS entry.

        Solved afresh from the start's solution; a state of the working mode that collides
        or breaks a limit or margin is one the walk would refuse too.
        """
        for k in rake_order(n, RAKE):
            f = k / n
            x, t = np.ascontiguousarray(x0 + f * (x1 - x0)), t0 + f * (t1 - t0)
            q, certain = self.rc.solve_verdict(x, start.x)
            if q is None:
                if certain:
                    return f"at {f:.4f} of the motion (t = {t:.4g} s): {self.rc.solve(x, start.x).problem}", "state"
                continue
            if self.collides(t, self.checker.shape_poses(self.name, q)):
                hit = self.checker.collision.hit()
                touching = hit is None or self.need == 0.0 or self.checker.collision.touching(hit)
                return f"at {f:.4f} of the motion (t = {t:.4g} s): collision", "collision" if touching else "clearance"
        return None, ""


class _SpaceTimeWalk:
    """The last accepted state of a walk along (x0, t0) -> (x1, t1), and its step check (see :func:`bisect_walk`)."""

    def __init__(self, st: SpaceTimeChecker, x0: np.ndarray, x1: np.ndarray, t0: float, t1: float,
                 start: JointSolution, *, still: bool, max_depth: int) -> None:
        self.st, self.x0, self.x1, self.t0, self.t1 = st, x0, x1, t0, t1
        self.start, self.still, self.max_depth = start, still, max_depth
        self.prev_x, self.prev_signs = start.x, start.det_signs
        self.prev_k = st.checker.shape_poses(st.name, start.x)
        self.prev_e = st.earlier_poses(t0, only_moving=True)
        self.d = st.clearance(t0, self.prev_k)
        self.reason = "state"

    def step(self, f: float, depth: int) -> str | None:
        """Check the state at fraction ``f`` of the motion against the last accepted one."""
        st = self.st
        t = self.t0 + f * (self.t1 - self.t0)
        if self.still:
            q, signs, poses_k = self.start.x, self.start.det_signs, self.prev_k
        else:
            x = np.ascontiguousarray(self.x0 + f * (self.x1 - self.x0))
            q, signs = st.rc.solve_step(x, self.prev_x)
            if q is None:  # ask the full solver what is wrong, for the message
                self.reason = "state"
                return f"at {f:.4f} of the motion (t = {t:.4g} s): {st.rc.solve(x, self.prev_x).problem}"
            if any(a and b and a != b for a, b in zip(self.prev_signs, signs, strict=True)):
                self.reason = "singularity_crossed"
                return f"at {f:.4f} of the motion: det A or det B changes sign: a singularity is crossed"
            poses_k = st.checker.shape_poses(st.name, q)
        poses_e = {p.name: st.checker.shape_poses(p.name, p.q_at(t)) for p in st.earlier if p.name in self.prev_e}
        own = 0.0 if self.still else sweep_bound(self.prev_k, poses_k, st.radii[st.name])
        others = max([sweep_bound(self.prev_e[name], P, st.radii[name]) for name, P in poses_e.items()], default=0.0)
        if max(own, others) > st.checker.sweep_step and depth < self.max_depth:
            return REFINE
        d = st.clearance(t, poses_k, poses_e)
        if d <= 0.0:
            pair = st.checker.collision.contacts(st.groups, max_pairs=1)
            self.reason = "collision" if pair or st.need == 0.0 else "clearance"
            if not pair:
                near = st.checker.world.clearance(st.groups).pair
                pair = [near] if near else []
            if pair:
                st.rejections.pair(*pair[0], motion=True)
            what = f"{'collision' if self.reason == 'collision' else 'closer than the clearance:'} " \
                   f"{pair[0][0]} - {pair[0][1]}" if pair else "collision"
            return f"at {f:.4f} of the motion (t = {t:.4g} s): {what}"
        verdict = certify_step(own + others, self.d, d, depth, self.max_depth)
        if verdict is REFINE:
            return REFINE
        if verdict is not None:
            self.reason = "not_certified"
            return f"at {f:.4f} of the motion (t = {t:.4g} s): {verdict}"
        self.prev_x, self.prev_signs, self.prev_k, self.d = q, signs, poses_k, d
        self.prev_e = {name: P for name, P in poses_e.items() if t < st.ends[name]}
        return None
