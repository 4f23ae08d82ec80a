"""Validity of states and motions of the robots of a scene (DESIGN.md, "what valid means").

A state (the operational coordinates of every moving robot) is valid when, for every
robot, the closure equations are solved in its working mode, every joint is inside its
limits, the scaled smallest singular values of N, A and B are above the robot's
thresholds, and no link touches an obstacle, another robot or a non-adjacent link of
its own robot.

A motion between two states is valid when every state checked along it is valid and
nothing happens in between:
- the joint solution is continued from state to state (each Newton solve starts from
  the previous solution) and, at the end, agrees with a fresh solve: no branch jump;
- the orientation signs (det [N K] and det [N M] where square, and the kernels'
  leg-block signs) never change: no singularity crossed between checked states even if
  both sides are above threshold;
- the checked states are dense enough *in the workspace*: between two of them no point
  of any link moves more than ``sweep_step`` (half the smallest link radius by default),
  and less than the clearances at both states added (two robots' sweeps added when both
  move), measured on the link shapes themselves and refined by bisection (at most
  ``max_depth`` halvings, after which the motion is refused), so a link can neither
  jump over an obstacle nor graze one between checked states. The displacement bound
  is taken between the poses of consecutive checked states: poses in between are
  assumed to stay within it, which holds to first order in the step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from kinematics.assembly import solve_closure
from kinematics.chain import Chain, attached_poses
from kinematics.singularity import KINDS
from kinematics.topology import JointKind, SerialLink

from .broadphase import _capsules, close_pairs
from .collision import CollisionWorld
from .revalidate import rest_configuration
from .robot_geometry import RobotGeometry, derive_geometry, obstacle_shape
from .scene import Scene, SceneRobot

REASONS = ("closure", "working_mode", "limits", "singular", "collision")
"""Categories of invalidity, in the order they are checked."""
MAX_NARROW_PAIRS = 24
"""Above this many close pairs, FCL's managers check the whole world instead of pair by pair."""


@dataclass
class JointSolution:
    """One robot's joint solution at given operational coordinates."""

    x: np.ndarray
    """Every variable of X, (n_x,) [robot unit, rad]."""
    converged: bool
    """Closure equations solved (max|F| <= tolerance)."""
    residual: float
    """max|F| [robot unit]."""
    sigma: dict[str, float]
    """Scaled r-th singular values of N, A, B."""
    det_signs: tuple[int, int]
    """Signs of det A and det B (0 where not square)."""
    problem: str | None
    """Why the state is kinematically invalid, or None."""
    category: str | None
    """One of REASONS, or None."""


class RobotChecker:
    """Kinematic validity of one scene robot: closure, working mode, limits, singularity.

    Backends (same semantics): "compiled" solves and measures in the robot's numba
    kernels (:mod:`kinematics.kernels`: inverse kinematics leg by leg fused with the
    sigmas of N, A, B and the working-mode signature); "numpy" uses the symbolic
    model's lambdified F and E_k, a Python damped Newton and the reference singularity
    report (the baseline of the planning benchmark).
    """

    def __init__(self, sr: SceneRobot, backend: str = "compiled") -> None:
        if backend not in ("compiled", "numpy"):
            raise ValueError(f"backend must be 'compiled' or 'numpy', got {backend!r}")
        self.backend = backend
        self.scene_robot = sr
        robot = sr.robot
        self.model = robot.model
        self.analysis = robot.analysis
        m = self.model
        self.op = np.array(m.operational, dtype=int)
        self.free = np.array(sorted(set(m.active) | set(m.passive)), dtype=int)
        self.x_ref = self.analysis.x.copy()
        self.length = robot.mechanism.length_scale()
        self.thresholds = dict(sr.thresholds)
        n = m.n_variables
        self.lower = np.full(n, -np.inf)
        self.upper = np.full(n, np.inf)
        self.cones: list[tuple[int, int, float, str]] = []
        for link in robot.mechanism.links:
            if not isinstance(link, SerialLink):
                continue
            lim = link.joint.limits
            for k, comp in enumerate(link.joint.kind.components):
                i = m.variable(f"{link.name}.{comp}").index
                if lim.lower and lim.lower[k] is not None:
                    self.lower[i] = lim.lower[k]
                if lim.upper and lim.upper[k] is not None:
                    self.upper[i] = lim.upper[k]
            cone = sr.cones.get(link.name, lim.cone)
            if cone is not None and link.joint.kind in (JointKind.U, JointKind.S):
                self.cones.append((m.variable(f"{link.name}.rx").index, m.variable(f"{link.name}.ry").index,
                                   math.cos(cone), link.name))
        for label, (lo, hi) in sr.limits.items():
            i = m.variable(label).index
            self.lower[i], self.upper[i] = lo, hi
        self.labels = [v.label for v in m.variables]
        ref = self._measure(self.x_ref)
        self.ref_signs = ref[1]
        self.chain = Chain(m)
        self.cone_rx = np.array([c[0] for c in self.cones], dtype=np.int64)
        self.cone_ry = np.array([c[1] for c in self.cones], dtype=np.int64)
        self.cone_cos = np.array([c[2] for c in self.cones])
        if backend == "compiled":
            from kinematics import kernels as kn

            self.kn = kn
            self.kernels = robot.kernels
            # limits are checked here, with the scene's overrides, not with the robot file's
            self.params = self.kernels.params(thresholds=self.thresholds, check_limits=False, max_iter=30)
            self._x, self._info = self.kernels.new_outputs()

    # -- kinematics ----------------------------------------------------------------------
    def _measure(self, x: np.ndarray) -> tuple[dict[str, float], tuple[int, int]]:
        rep = self.scene_robot.robot.singularity_report(x)
        ms = rep.measures
        return ({k: ms[k].sigma for k in "NAB"}, (ms["A"].det_sign or 0, ms["B"].det_sign or 0))

    def solve(self, x_op: np.ndarray, guess: np.ndarray | None = None) -> JointSolution:
        """Joint solution at operational coordinates ``x_op`` (n_op,), continued from ``guess`` (n_x,)."""
        if self.backend == "numpy":
            return self._solve_numpy(x_op, guess)
        kn, info = self.kn, self._info
        self.kernels.ik(np.ascontiguousarray(x_op, dtype=float), self.x_ref if guess is None else guess,
                        self.params, self._x, info)
        x = self._x.copy()
        if info[kn.I_CONVERGED] < 0.5 or info[kn.I_FALSE_ROOT] >= 0:
            return JointSolution(x, False, float(info[kn.I_RESIDUAL]), {k: 0.0 for k in "NAB"}, (0, 0),
                                 f"closure equations not solved (|F| = {info[kn.I_RESIDUAL]:.2g})", "closure")
        sigma = {"N": float(info[kn.I_SIGMA_N]), "A": float(info[kn.I_SIGMA_A]), "B": float(info[kn.I_SIGMA_B])}
        signs = (int(info[kn.I_DET_A]), int(info[kn.I_DET_B]))
        if info[kn.I_IN_MODE] < 0.5:
            entry = int(info[kn.I_MODE_ENTRY])
            what = self.kernels.signature_labels[entry] if 0 <= entry < len(self.kernels.signature_labels) else "?"
            return JointSolution(x, True, float(info[kn.I_RESIDUAL]), sigma, signs,
                                 f"left the working mode: the sign of {what} differs from the reference's",
                                 "working_mode")
        problem, category = self._problem(x, sigma, signs)
        return JointSolution(x, True, float(info[kn.I_RESIDUAL]), sigma, signs, problem, category)

    def solve_fast(self, x_op: np.ndarray, guess: np.ndarray | None = None) -> np.ndarray | None:
        """The hot path: the joint vector when the state is kinematically valid, else None (compiled backend)."""
        if self.backend == "numpy":
            s = self._solve_numpy(x_op, guess)
            return s.x if s.converged and s.problem is None else None
        status = self.kernels.ik(x_op, self.x_ref if guess is None else guess, self.params, self._x, self._info)
        if status != 0:  # not converged, false root, working mode or singular (limits are ours)
            return None
        x = self._x
        if not _within_limits(x, self.lower, self.upper, self.cone_rx, self.cone_ry, self.cone_cos):
            return None
        return x.copy()

    def solve_step(self, x_op: np.ndarray, guess: np.ndarray) -> tuple[np.ndarray | None, tuple[int, int]]:
        """Motion checks: (joint vector or None when invalid, orientation signs), continued from ``guess``."""
        if self.backend == "numpy":
            s = self._solve_numpy(x_op, guess)
            return (s.x if s.converged and s.problem is None else None), s.det_signs
        kn, info = self.kn, self._info
        status = self.kernels.ik(x_op, guess, self.params, self._x, info)
        signs = (int(info[kn.I_DET_A]), int(info[kn.I_DET_B]))
        if status != 0 or not _within_limits(self._x, self.lower, self.upper, self.cone_rx, self.cone_ry,
                                              self.cone_cos):
            return None, signs
        return self._x.copy(), signs

    def _solve_numpy(self, x_op: np.ndarray, guess: np.ndarray | None) -> JointSolution:
        x0 = (self.x_ref if guess is None else guess).copy()
        x0[self.op] = x_op
        res = solve_closure(self.model.f_numeric, self.model.jacobian_numeric, x0, free=self.free,
                            tol=1e-11, max_iter=30, scale=self.length)
        x = res.x
        if not res.converged:
            return JointSolution(x, False, res.residual, {k: 0.0 for k in "NAB"}, (0, 0),
                                 f"closure equations not solved (max|F| = {res.residual:.2g})", "closure")
        sigma, signs = self._measure(x)
        problem, category = self._problem(x, sigma, signs)
        return JointSolution(x, True, res.residual, sigma, signs, problem, category)

    def _problem(self, x, sigma, signs) -> tuple[str | None, str | None]:
        """The first kinematic problem (the hot path stops there), or (None, None)."""
        for found in self.problems(x, sigma, signs):
            return found
        return None, None

    def problems(self, x, sigma, signs):
        """Every kinematic problem at a solved configuration: yields (message, category)."""
        for k in (0, 1):
            if self.ref_signs[k] and signs[k] and signs[k] != self.ref_signs[k]:
                yield (f"left the working mode: sign of det {'AB'[k]} is {signs[k]:+d}, "
                       f"{self.ref_signs[k]:+d} at the reference"), "working_mode"
        for i in np.nonzero((x < self.lower - 1e-12) | (x > self.upper + 1e-12))[0]:
            yield (f"joint limit: {self.labels[i]} = {x[i]:.6g} outside [{self.lower[i]:.6g}, "
                   f"{self.upper[i]:.6g}]"), "limits"
        for irx, iry, cmin, name in self.cones:
            c = math.cos(x[irx]) * math.cos(x[iry])
            if c < cmin:
                yield (f"cone limit: {name} tilted {math.degrees(math.acos(max(-1, min(1, c)))):.2f} deg "
                       f"> {math.degrees(math.acos(cmin)):.2f} deg"), "limits"
        for k in "NAB":
            if sigma[k] < self.thresholds[k]:
                yield (f"near-singular {k}: sigma = {sigma[k]:.4g} < threshold {self.thresholds[k]:g} "
                       f"({KINDS[k].split(':')[0]})"), "singular"

    def same_branch(self, x1: np.ndarray, x2: np.ndarray) -> bool:
        """Two joint solutions are the same (no branch jump): joint values agree to 1e-6 (scaled)."""
        d = (x1 - x2)[self.free] / self.model.column_scale(self.length)[self.free]
        return bool(np.max(np.abs(d)) < 1e-6) if d.size else True


@numba.njit(cache=True)
def _within_limits(x, lo, hi, cone_rx, cone_ry, cone_cos):
    for i in range(x.shape[0]):
        if x[i] < lo[i] - 1e-12 or x[i] > hi[i] + 1e-12:
            return False
    for j in range(cone_rx.shape[0]):
        if math.cos(x[cone_rx[j]]) * math.cos(x[cone_ry[j]]) < cone_cos[j]:
            return False
    return True


class SceneChecker:
    """State and motion validity for the robots of a scene that move; the others are posed once.

    Collisions: a compiled pre-check (:mod:`planner.broadphase`) encloses every shape in a
    capsule and every obstacle in a box and certifies most free states without FCL;
    FCL decides whenever an enclosure comes within ``margin`` of another.
    """

    def __init__(self, scene: Scene, moving: list[str] | None = None, *, sweep_step: float | None = None,
                 backend: str = "compiled", precheck: bool = True) -> None:
        self.scene = scene
        self.backend = backend
        self.precheck = precheck
        self.moving = [r for r in scene.robots if (r.name in moving if moving is not None else r.task is not None)]
        self._moving_names = [r.name for r in self.moving]
        self.checkers = {r.name: RobotChecker(r, backend) for r in scene.robots}
        self.geometry: dict[str, RobotGeometry] = {r.name: derive_geometry(r) for r in scene.robots}
        shapes = [s.shape for g in self.geometry.values() for s in g.shapes]
        obstacles = [(obstacle_shape(o), o.T_world_obstacle) for o in scene.obstacles]
        allowed = [p for g in self.geometry.values() for p in g.allowed_pairs]
        self.world = CollisionWorld(shapes, obstacles, allowed)
        radii = [min(sh.shape.size[0] for sh in g.shapes if sh.shape.kind.name in ("CYLINDER", "CAPSULE", "SPHERE"))
                 for g in self.geometry.values()]
        self.sweep_step = sweep_step if sweep_step is not None else 0.5 * min(radii)
        self.clearance_cap = 2.0 * self.sweep_step
        self._setup_posing()
        for r in scene.robots:  # the robots that do not move stay at their rest configuration
            self.pose_robot(r.name, self.checkers[r.name].x_ref if r in self.moving else rest_configuration(r))
        self._setup_precheck(shapes, obstacles)
        self.dims = [len(r.robot.model.operational) for r in self.moving]
        self.offsets = np.cumsum([0, *self.dims])
        self.n_checks = 0
        self.n_motion_checks = 0
        self.n_fcl = 0

    def _setup_posing(self) -> None:
        """Arrays for posing each robot's shapes with one compiled call."""
        self._pose_args = {}
        start = 0
        self._rows = {}
        for r in self.scene.robots:
            g = self.geometry[r.name]
            chain = self.checkers[r.name].chain
            link = np.array([chain.index[s.link] for s in g.shapes], dtype=np.int64)
            local = np.ascontiguousarray(np.array([s.T_link_shape for s in g.shapes]))
            self._pose_args[r.name] = (np.ascontiguousarray(r.T_world_base), float(r.scale), link, local)
            self._rows[r.name] = slice(start, start + len(g.shapes))
            start += len(g.shapes)
        self._P = np.zeros((start, 4, 4))

    def _setup_precheck(self, shapes, obstacles) -> None:
        """Enclosures for the pre-check: capsules for moving links, boxes for everything static.

        Static: obstacles, every base plate, every shape of a robot without a task.
        """
        from .broadphase import enclosure, obstacle_box

        moving_robots = {r.name for r in self.moving}
        owner = {ls.shape.name: (r.name, ls.link) for r in self.scene.robots for ls in self.geometry[r.name].shapes}
        base = {r.name: r.robot.mechanism.base for r in self.scene.robots}
        index = {s.name: i for i, s in enumerate(shapes)}

        def is_moving(name: str) -> bool:
            robot, link = owner[name]
            return robot in moving_robots and link != base[robot]

        mov = [s for s in shapes if is_moving(s.name)]
        enc = [enclosure(s) for s in shapes]
        self._half = np.array([e.half for e in enc])
        self._rad = np.array([e.radius for e in enc])
        self._A = np.zeros((len(shapes), 3))
        self._B = np.zeros((len(shapes), 3))
        allowed = self.world.allowed_pairs
        pairs = [(index[a.name], index[b.name]) for i, a in enumerate(mov) for b in mov[i + 1:]
                 if frozenset((a.name, b.name)) not in allowed]
        self._pairs = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        boxes, box_names = [], []
        for sh, T in obstacles:
            boxes.append(obstacle_box(sh, np.asarray(T, dtype=float)))
            box_names.append(sh.name)
        for sh in shapes:
            if not is_moving(sh.name):
                boxes.append(obstacle_box(sh, self._P[index[sh.name]]))
                box_names.append(sh.name)
        self._box_R = np.array([b[0] for b in boxes]).reshape(-1, 3, 3)
        self._box_c = np.array([b[1] for b in boxes]).reshape(-1, 3)
        self._box_h = np.array([b[2] for b in boxes]).reshape(-1, 3)
        self._shape_box = np.array([(index[a.name], k) for a in mov for k, bn in enumerate(box_names)
                                    if frozenset((a.name, bn)) not in allowed], dtype=np.int64).reshape(-1, 2)
        self.margin = 1e-9
        # narrow phase: names and poses numbered like broadphase.close_pairs (shapes, then boxes)
        self._narrow_names = [s.name for s in shapes] + box_names
        n = len(shapes)
        P_all = np.tile(np.eye(4), (n + len(boxes), 1, 1))
        P_all[:n] = self._P
        for k, bn in enumerate(box_names):
            if bn in index:
                P_all[n + k] = self._P[index[bn]]
        self._P_all = P_all
        self._P = P_all[:n]  # a view: posing writes into P_all
        self._close = np.zeros((MAX_NARROW_PAIRS, 2), dtype=np.int64)
        robot_of = {r.name: g for g, r in enumerate(self.moving)}
        self._group = np.array([robot_of[owner[sh.name][0]] if is_moving(sh.name) else -1 for sh in shapes],
                               dtype=np.int64)
        self._box_rad = np.linalg.norm(self._box_h, axis=1) if len(boxes) else np.zeros(0)
        self._balls = np.zeros((max(len(self.moving), 1), 4))

    # -- helpers ------------------------------------------------------------------------------
    def split(self, x: np.ndarray) -> list[np.ndarray]:
        """The flat coordinate vector cut into one operational vector per moving robot."""
        return [x[self.offsets[i]:self.offsets[i + 1]] for i in range(len(self.moving))]

    def shape_poses(self, name: str, x: np.ndarray) -> np.ndarray:
        """World poses of robot ``name``'s shapes at joint vector ``x``, (n_shapes, 4, 4) (a fresh array)."""
        T_wb, scale, link, local = self._pose_args[name]
        out = np.empty((len(link), 4, 4))
        attached_poses(self.checkers[name].chain.poses_into(np.ascontiguousarray(x, dtype=float)),
                       T_wb, scale, link, local, out)
        return out

    def _pose_rows(self, name: str, x: np.ndarray) -> np.ndarray:
        """Pose robot ``name``'s shapes into the scene-wide pose buffer (no FCL); returns its rows."""
        T_wb, scale, link, local = self._pose_args[name]
        rows = self._P[self._rows[name]]
        attached_poses(self.checkers[name].chain.poses_into(x), T_wb, scale, link, local, rows)
        return rows

    def pose_robot(self, name: str, x: np.ndarray) -> np.ndarray:
        """Pose robot ``name``'s shapes in the buffer and in the collision world; returns the poses."""
        rows = self._pose_rows(name, np.ascontiguousarray(x, dtype=float))
        self.world.set_group_poses(name, rows)
        return rows

    def collides(self) -> bool:
        """Collision verdict for the poses in the buffer: compiled broad phase, FCL narrow phase on close pairs."""
        if self.precheck:
            _capsules(self._P, self._half, self._A, self._B)
            n = close_pairs(self._A, self._B, self._rad, self._pairs, self._box_R, self._box_c, self._box_h,
                            self._shape_box, self.margin, len(self._half), self._close, self._group, self._box_rad,
                            self._balls)
            if n == 0:
                return False
            if n <= MAX_NARROW_PAIRS:
                self.n_fcl += 1
                return self.world.pairs_in_collision(self._close[:n].tolist(), self._narrow_names, self._P_all)
        self.n_fcl += 1
        for r in self.moving:
            self.world.set_group_poses(r.name, self._P[self._rows[r.name]])
        return self.world.in_collision(groups=self._moving_names)

    def clearance_bound(self) -> float:
        """Lower bound of the moving shapes' clearance for the poses in the buffer, capped at ``clearance_cap``.

        Pairs whose enclosures are farther apart than the cap count as the cap; FCL measures
        the others exactly. 0 means contact.
        """
        _capsules(self._P, self._half, self._A, self._B)
        n = close_pairs(self._A, self._B, self._rad, self._pairs, self._box_R, self._box_c, self._box_h,
                        self._shape_box, self.clearance_cap, len(self._half), self._close, self._group,
                        self._box_rad, self._balls)
        if n == 0:
            return self.clearance_cap
        self.n_fcl += 1
        if n <= MAX_NARROW_PAIRS:
            d = self.world.pairs_min_distance(self._close[:n].tolist(), self._narrow_names, self._P_all)
        else:
            for r in self.moving:
                self.world.set_group_poses(r.name, self._P[self._rows[r.name]])
            d = self.world.clearance(groups=self._moving_names).distance
        return max(0.0, min(d, self.clearance_cap))

    def solve_all(self, x: np.ndarray, guesses: list[np.ndarray] | None = None) -> list[JointSolution]:
        parts = self.split(x)
        return [self.checkers[r.name].solve(p, None if guesses is None else guesses[i])
                for i, (r, p) in enumerate(zip(self.moving, parts, strict=True))]

    # -- states -------------------------------------------------------------------------------
    def is_valid(self, x: np.ndarray) -> bool:
        """Validity of one state (the OMPL state validity callback); exact bool."""
        self.n_checks += 1
        x = np.asarray(x, dtype=float)
        for i, r in enumerate(self.moving):
            q = self.checkers[r.name].solve_fast(np.ascontiguousarray(x[self.offsets[i]:self.offsets[i + 1]]))
            if q is None:
                return False
            self._pose_rows(r.name, q)
        return not self.collides()

    def diagnose(self, x: np.ndarray) -> list[dict]:
        """Why each moving robot is valid or not at state ``x``: one dict per robot, every reason listed."""
        sols = self.solve_all(np.asarray(x, dtype=float))
        for r, s in zip(self.moving, sols, strict=True):
            if s.converged:
                self.pose_robot(r.name, s.x)
        solved = all(s.converged for s in sols)
        contacts = self.world.contacts(groups=self._moving_names, max_pairs=20) if solved else []
        out = []
        for r, s in zip(self.moving, sols, strict=True):
            checker = self.checkers[r.name]
            mine = [c for c in contacts if any(n.startswith(f"{r.name}/") for n in c)]
            kin = list(checker.problems(s.x, s.sigma, s.det_signs)) if s.converged else [(s.problem, s.category)]
            if s.converged and s.category == "working_mode" and not any(c == "working_mode" for _, c in kin):
                kin.insert(0, (s.problem, s.category))
            reasons = [m for m, _ in kin] + [f"collision: {a} touches {b}" for a, b in mine]
            clearance = self.world.clearance(groups=[r.name])
            out.append({
                "name": r.name, "valid": not reasons, "reasons": reasons,
                "categories": sorted({c for _, c in kin} | ({"collision"} if mine else set())),
                "converged": s.converged, "residual": s.residual, "sigma": s.sigma,
                "clearance": clearance.distance, "closest_pair": list(clearance.pair or ()),
            })
        return out

    # -- motions ------------------------------------------------------------------------------
    def check_motion(self, a: np.ndarray, b: np.ndarray, *, step: float | None = None) -> bool:
        """Certified validity of the straight segment a -> b (see the module docstring); exact bool."""
        return self.motion_problem(a, b, step=step) is None

    def motion_problem(self, a: np.ndarray, b: np.ndarray, *, step: float | None = None,
                       max_depth: int = 12) -> str | None:
        """None when the segment a -> b is valid, else what is wrong and where (fraction of the segment)."""
        self.n_motion_checks += 1
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        start = self.solve_all(a)
        for s in start:
            if s.problem or not s.converged:
                return f"at 0: {s.problem}"
        names = self._moving_names
        prev_x = [s.x for s in start]
        prev_signs = [s.det_signs for s in start]
        prev_poses = [self.shape_poses(n, x) for n, x in zip(names, prev_x, strict=True)]
        for nm, P in zip(names, prev_poses, strict=True):
            self._P[self._rows[nm]] = P
        prev_d = self.clearance_bound()
        if prev_d <= 0.0:
            return "at 0: collision"
        n = max(1, math.ceil(self.segment_length(a, b) / (step or self.operational_step())))
        prev_t = 0.0
        stack = [k / n for k in range(n, 0, -1)]
        depth = {t: 0 for t in stack}
        while stack:
            t = stack[-1]
            x = a + t * (b - a)
            xs, signs = [], []
            for i, name in enumerate(names):
                checker = self.checkers[name]
                part = np.ascontiguousarray(x[self.offsets[i]:self.offsets[i + 1]])
                q, sg = checker.solve_step(part, prev_x[i])
                if q is None:  # ask the full solver what is wrong, for the message
                    return f"at {t:.4f} of the segment: {name}: {checker.solve(part, prev_x[i]).problem}"
                if any(p and c and p != c for p, c in zip(prev_signs[i], sg, strict=True)):
                    return f"at {t:.4f} of the segment: {name}: det A or det B changes sign: a singularity is crossed"
                xs.append(q)
                signs.append(sg)
            poses = [self.shape_poses(nm, q) for nm, q in zip(names, xs, strict=True)]
            sweeps = sorted((_sweep(p0, p1, self.geometry[nm].bounding_radii)
                             for p0, p1, nm in zip(prev_poses, poses, names, strict=True)), reverse=True)
            # two robots may move towards each other: their relative motion is bounded by both sweeps
            sweep = sweeps[0] + (sweeps[1] if len(sweeps) > 1 else 0.0)
            if sweeps[0] > self.sweep_step and depth[t] < max_depth:
                mid = 0.5 * (prev_t + t)
                depth[mid] = depth[t] + 1
                stack.append(mid)
                continue
            for nm, P in zip(names, poses, strict=True):
                self._P[self._rows[nm]] = P
            d = self.clearance_bound()
            if d <= 0.0:
                for nm, P in zip(names, poses, strict=True):
                    self.world.set_group_poses(nm, P)
                pair = self.world.contacts(groups=names, max_pairs=1)
                return f"at {t:.4f} of the segment: collision {pair[0][0]} - {pair[0][1]}" if pair else \
                    f"at {t:.4f} of the segment: collision"
            verdict = certify_step(sweep, prev_d, d, depth[t], max_depth)
            if verdict is REFINE:
                mid = 0.5 * (prev_t + t)
                depth[mid] = depth[t] + 1
                stack.append(mid)
                continue
            if verdict is not None:
                return f"at {t:.4f} of the segment: {verdict}"
            stack.pop()
            prev_t, prev_x, prev_signs, prev_poses, prev_d = t, xs, signs, poses, d
        fresh = self.solve_all(b)
        for nm, s, q in zip(names, fresh, prev_x, strict=True):
            if not s.converged or not self.checkers[nm].same_branch(s.x, q):
                return f"{nm}: the solution continued along the segment differs from a fresh solve at its end"
        return None

    def operational_step(self) -> float:
        """Initial spacing of checked states in the (scaled) operational space; bisection refines it."""
        return 0.05

    def segment_length(self, a: np.ndarray, b: np.ndarray) -> float:
        """Length of a -> b with lengths divided by each robot's characteristic length (angles in rad)."""
        d = 0.0
        for i, r in enumerate(self.moving):
            m = r.robot.model
            L = r.robot.mechanism.length_scale()
            scale = np.array([L if m.variables[j].is_length else 1.0 for j in m.operational])
            seg = (b - a)[self.offsets[i]:self.offsets[i + 1]] / scale
            d = max(d, float(np.linalg.norm(seg)))
        return d


REFINE = "refine"
"""What :func:`certify_step` answers when the step must be halved."""


def certify_step(sweep: float, d0: float, d1: float, depth: int, max_depth: int) -> str | None:
    """Whether shapes moving at most ``sweep`` between two states with clearances d0, d1 can touch in between.

    Returns None (they cannot: accept), :data:`REFINE` (halve the step) or, once
    ``max_depth`` halvings did not settle it, why the motion cannot be certified.
    """
    if sweep < d0 + d1:
        return None
    if depth < max_depth:
        return REFINE
    return (f"cannot certify the motion: the links move {sweep:.3g} between checked states after "
            f"{max_depth} halvings, with clearances {d0:.3g} and {d1:.3g}")


@numba.njit(cache=True)
def _sweep(P0: np.ndarray, P1: np.ndarray, radii: np.ndarray) -> float:
    """Upper bound of how far any point of any shape moved between poses P0 and P1 [scene unit].

    A point at distance <= rho from a shape's centre moves by at most
    |dt| + rho * |dR|_2, and |dR|_2 <= |dR|_F.
    """
    worst = 0.0
    for i in range(P0.shape[0]):
        dt = 0.0
        dr = 0.0
        for a in range(3):
            dt += (P1[i, a, 3] - P0[i, a, 3]) ** 2
            for b in range(3):
                dr += (P1[i, a, b] - P0[i, a, b]) ** 2
        worst = max(worst, math.sqrt(dt) + radii[i] * math.sqrt(dr))
    return worst
