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

import numpy as np

from kinematics import attached_poses

from ..geometry import Clearance, CollisionWorld, RobotGeometry, derive_geometry, obstacle_shape
from ..geometry.broadphase import capsule_segments, close_pairs, enclosure, obstacle_box
from ..scene import Scene, rest_configuration
from .motion import REFINE, bisect_walk, certify_step, sweep_bound
from .rejections import Rejections
from .robot_checker import JointSolution, RobotChecker

MAX_NARROW_PAIRS = 24
"""Above this many close pairs, FCL's managers check the whole world instead of pair by pair."""


class SceneChecker:
    """State and motion validity for the robots of a scene that move; the others are posed once.

    Collisions: a compiled pre-check (:mod:`planner.geometry.broadphase`) encloses every shape in a
    capsule and every obstacle in a box and certifies most free states without FCL;
    FCL decides whenever an enclosure comes within ``margin`` of another.

    Clearance: a robot with a ``clearance`` (safety distance) c is valid only where its
    shapes stay at least c away from everything they are checked against; a pair of two
    robots keeps the larger of their clearances. With every clearance 0 (the default)
    "too close" is "touching".

    Rejections: every state :meth:`is_valid` refuses and every motion :meth:`motion_problem`
    refuses is counted by reason in :attr:`rejections` (:mod:`planner.validity.rejections`).
    """

    def __init__(self, scene: Scene, moving: list[str] | None = None, *, sweep_step: float | None = None,
                 backend: str = "compiled", precheck: bool = True) -> None:
        self.scene = scene
        self.backend = backend
        self.precheck = precheck
        self.moving = [r for r in scene.robots if (r.name in moving if moving is not None else r.task is not None)]
        self._moving_names = [r.name for r in self.moving]
        self.checkers = {r.name: RobotChecker(r, backend) for r in scene.robots}
        self.rejections = Rejections()
        """What this checker refused, by reason (shared with its robot checkers)."""
        for rc in self.checkers.values():
            rc.rejections = self.rejections
        self.clearance_of = {r.name: r.clearance for r in scene.robots}
        """Robot name -> its safety distance [scene unit]."""
        self.max_clearance = max(self.clearance_of.values(), default=0.0)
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
        self.static_contacts = self._static_contacts()
        self.dims = [len(r.robot.model.operational) for r in self.moving]
        self.offsets = np.cumsum([0, *self.dims])
        self.offsets_of = {r.name: (int(self.offsets[i]), int(self.offsets[i + 1])) for i, r in enumerate(self.moving)}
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
        self.margin = max(1e-9, self.max_clearance)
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
        # the safety distance of each narrow-phase entry: its robot's, 0 for obstacles
        self._required = [self.clearance_of[owner[nm][0]] if nm in owner else 0.0 for nm in self._narrow_names]
        self._hit: tuple[int, int] | None = None
        # per narrow-phase entry: the moving robot a refused state is counted under (None: static)
        self._blame = [owner[nm][0] if nm in owner and is_moving(nm) else None for nm in self._narrow_names]
        self.rejections.names = self._narrow_names
        self.static_violation = self._static_clearance(len(shapes), obstacles, allowed)
        """A pair of shapes that never move (base plates, robots at rest, obstacles) nearer than its
        clearance, (pair, distance, clearance), or None: when set, no state is valid."""

    def _static_clearance(self, n_shapes: int, obstacles, allowed) -> tuple[tuple[str, str], float, float] | None:
        """The first pair of static shapes closer than its clearance (the broad phase never looks at them)."""
        if self.max_clearance <= 0.0:
            return None
        obstacle_names = {sh.name for sh, _ in obstacles}
        static = list(range(n_shapes, len(self._narrow_names)))
        names, req = self._narrow_names, self._required
        for a, i in enumerate(static):
            for j in static[a + 1:]:
                need = max(req[i], req[j])
                pair = (names[i], names[j])
                if need <= 0.0 or (pair[0] in obstacle_names and pair[1] in obstacle_names) \
                        or frozenset(pair) in allowed:
                    continue
                d = self.world.pairs_min_distance([(i, j)], names, self._P_all)
                if d < need:
                    return pair, d, need
        return None

    def _static_contacts(self) -> list[tuple[str, str]]:
        """Touching pairs that no motion changes: a moving robot's base plate and an obstacle or a resting robot.

        The pre-check encloses only moving links, so it never looks at these pairs; FCL sees
        them at every state. Found once here, they make every state invalid, as FCL would.
        """
        moving_links = {ls.shape.name for r in self.moving for ls in self.geometry[r.name].shapes
                        if ls.link != r.robot.mechanism.base}
        if not self.moving:
            return []
        pairs = self.world.contacts(groups=self._moving_names, max_pairs=100_000)
        return [p for p in pairs if p[0] not in moving_links and p[1] not in moving_links]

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
        """Collision verdict for the poses in the buffer: compiled broad phase, FCL narrow phase on close pairs.

        "Collision" includes coming closer than the clearance. The pair found is left in
        ``_hit`` (narrow-phase indices; None when the whole-world fallback answered).
        """
        if self.static_contacts:
            self._hit = None
            return True
        if self.precheck:
            capsule_segments(self._P, self._half, self._A, self._B)
            n = close_pairs(self._A, self._B, self._rad, self._pairs, self._box_R, self._box_c, self._box_h,
                            self._shape_box, self.margin, len(self._half), self._close, self._group, self._box_rad,
                            self._balls)
            if n == 0:
                return False
            if n <= MAX_NARROW_PAIRS:
                self.n_fcl += 1
                if self.max_clearance > 0.0:
                    return self._too_close(n)
                hit = self.world.colliding_pair(self._close[:n].tolist(), self._narrow_names, self._P_all)
                if hit is None:
                    return False
                self._hit = hit
                return True
        self.n_fcl += 1
        for r in self.moving:
            self.world.set_group_poses(r.name, self._P[self._rows[r.name]])
        self._hit = None
        if self.max_clearance > 0.0:  # conservative: the largest clearance for every pair
            return self.world.clearance(groups=self._moving_names).distance < self.max_clearance
        return self.world.in_collision(groups=self._moving_names)

    def _too_close(self, n: int) -> bool:
        """Whether one of the ``n`` close pairs is nearer than its clearance (its two robots' larger one)."""
        names, P, req = self._narrow_names, self._P_all, self._required
        for i, j in self._close[:n].tolist():
            need = max(req[i], req[j])
            d = self.world.pairs_min_distance([(i, j)], names, P)
            if d <= 0.0 or d < need:
                self._hit = (i, j)
                return True
        return False

    def clearance_bound(self) -> float:
        """Lower bound of the moving shapes' clearance for the poses in the buffer, capped at ``clearance_cap``.

        Pairs whose enclosures are farther apart than the cap count as the cap; FCL measures
        the others exactly. 0 means contact. With safety distances, what is bounded is the
        distance left beyond each pair's clearance (0: at or within it).
        """
        capsule_segments(self._P, self._half, self._A, self._B)
        n = close_pairs(self._A, self._B, self._rad, self._pairs, self._box_R, self._box_c, self._box_h,
                        self._shape_box, self.clearance_cap + self.max_clearance, len(self._half), self._close,
                        self._group, self._box_rad, self._balls)
        if n == 0:
            return self.clearance_cap
        self.n_fcl += 1
        if n <= MAX_NARROW_PAIRS:
            if self.max_clearance > 0.0:  # the margin left beyond each pair's clearance
                names, P, req = self._narrow_names, self._P_all, self._required
                d = min(self.world.pairs_min_distance([(i, j)], names, P) - max(req[i], req[j])
                        for i, j in self._close[:n].tolist())
            else:
                d = self.world.pairs_min_distance(self._close[:n].tolist(), self._narrow_names, self._P_all)
        else:
            for r in self.moving:
                self.world.set_group_poses(r.name, self._P[self._rows[r.name]])
            d = self.world.clearance(groups=self._moving_names).distance - self.max_clearance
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
        if self.static_violation is not None:
            a, b = self.static_violation[0]
            self._hit = (self._narrow_names.index(a), self._narrow_names.index(b))
            self._count_collision(x)
            return False
        for i, r in enumerate(self.moving):
            q = self.checkers[r.name].solve_fast(np.ascontiguousarray(x[self.offsets[i]:self.offsets[i + 1]]))
            if q is None:
                return False
            self._pose_rows(r.name, q)
        if self.collides():
            self._count_collision(x)
            return False
        return True

    def _count_collision(self, x: np.ndarray) -> None:
        """Count a state refused by the collision check, under the moving robot of the pair found, and the pair."""
        hit = self._hit
        if hit is None:  # the whole-world fallback: ask FCL which pair (rare)
            pairs = self.world.contacts(groups=self._moving_names, max_pairs=1)
            names = self._narrow_names
            hit = (names.index(pairs[0][0]), names.index(pairs[0][1])) if pairs else None
        reason = "collision"
        if hit is not None and self.max_clearance > 0.0 and not self._touching(hit):
            reason = "clearance"
        blame = self._blame
        robot = (hit is not None and (blame[hit[0]] or blame[hit[1]])) or self._moving_names[0]
        key = (robot, reason)
        states = self.rejections.states
        states[key] += 1
        if states[key] == 1:
            a, b = self.offsets_of[robot]
            self.rejections.examples[key] = np.array(x[a:b], dtype=float)
        if hit is not None:
            self.rejections.index_pairs[hit] += 1

    def _touching(self, pair: tuple[int, int]) -> bool:
        """Whether the two shapes (narrow-phase indices), as posed in the buffer, touch (not only come close)."""
        return self.world.pairs_min_distance([pair], self._narrow_names, self._P_all) <= 0.0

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
            categories = {c for _, c in kin} | ({"collision"} if mine else set())
            clearance = self.world.clearance(groups=[r.name])
            need = self.required_clearance(clearance.pair)
            near = clearance if clearance.pair and clearance.distance < need else None
            fixed = self.static_violation
            if near is None and fixed is not None and not mine:  # a pair that never moves, of any robot
                near, need_near = Clearance(fixed[1], fixed[0], None), fixed[2]
            else:
                need_near = need
            if solved and not mine and near is not None:
                a, b = near.pair
                unit = self.scene.length_unit
                reasons.append(f"clearance: {a} - {b} {near.distance:.4g} {unit} apart, closer than the "
                               f"clearance {need_near:g} {unit}")
                categories.add("clearance")
            out.append({
                "name": r.name, "valid": not reasons, "reasons": reasons, "categories": sorted(categories),
                "converged": s.converged, "residual": s.residual, "sigma": s.sigma, "thresholds": dict(r.thresholds),
                "clearance": clearance.distance, "closest_pair": list(clearance.pair or ()),
                "required_clearance": need,
            })
        return out

    def clearance_violation(self, name: str) -> tuple[tuple[str, str], float, float] | None:
        """For the poses held by the collision world: a pair of robot ``name`` closer than its clearance.

        Returns (pair, distance, clearance) or None. Pairs of ``name`` with a robot of
        larger clearance are held to that robot's (the larger of the two).
        """
        for group, need in self.clearance_of.items():
            if need <= 0.0 or (group != name and need <= self.clearance_of[name]):
                continue
            near = self.world.clearance(groups=[group])
            if near.pair is not None and near.distance < need:
                return near.pair, near.distance, need
        return None

    def required_clearance(self, pair: tuple[str, str] | None) -> float:
        """The safety distance of a pair of shapes: the larger of their robots' (obstacles have none)."""
        if not pair:
            return 0.0
        return max(self.clearance_of.get(nm.split("/", 1)[0], 0.0) if "/" in nm else 0.0 for nm in pair)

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
                self.rejections.motion("state")
                return f"at 0: {s.problem}"
        walk = _SegmentWalk(self, a, b, start, max_depth)
        if walk.d <= 0.0:
            self.rejections.motion("clearance" if self.max_clearance > 0.0 else "collision")
            return "at 0: collision" if self.max_clearance == 0.0 else "at 0: closer than the clearance"
        n = max(1, math.ceil(self.segment_length(a, b) / (step or self.operational_step())))
        problem = bisect_walk(n, walk.step)
        if problem is not None:
            self.rejections.motion(walk.reason)
            return problem
        fresh = self.solve_all(b)
        for nm, s, q in zip(self._moving_names, fresh, walk.x, strict=True):
            if not s.converged or not self.checkers[nm].same_branch(s.x, q):
                self.rejections.motion("branch_jump")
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


class _SegmentWalk:
    """The last accepted state of a walk along a -> b (joints, signs, shape poses, clearance) and its step check."""

    def __init__(self, checker: SceneChecker, a: np.ndarray, b: np.ndarray, start: list[JointSolution],
                 max_depth: int) -> None:
        self.checker, self.a, self.b, self.max_depth = checker, a, b, max_depth
        self.names = checker._moving_names
        self.x = [s.x for s in start]
        self.signs = [s.det_signs for s in start]
        self.poses = [checker.shape_poses(n, x) for n, x in zip(self.names, self.x, strict=True)]
        self.d = self.clearance(self.poses)
        self.reason = "state"
        """Why the walk stopped (a :data:`~planner.validity.rejections.MOTION_REASONS` entry)."""

    def clearance(self, poses: list[np.ndarray]) -> float:
        """Clearance bound with the moving robots' shapes at ``poses`` (written into the checker's buffer)."""
        c = self.checker
        for nm, P in zip(self.names, poses, strict=True):
            c._P[c._rows[nm]] = P
        return c.clearance_bound()

    def step(self, t: float, depth: int) -> str | None:
        """Check the state at fraction ``t`` against the last accepted one (see :func:`bisect_walk`)."""
        c, names = self.checker, self.names
        x = self.a + t * (self.b - self.a)
        xs, signs = [], []
        for i, name in enumerate(names):
            rc = c.checkers[name]
            part = np.ascontiguousarray(x[c.offsets[i]:c.offsets[i + 1]])
            q, sg = rc.solve_step(part, self.x[i])
            if q is None:  # ask the full solver what is wrong, for the message
                self.reason = "state"
                return f"at {t:.4f} of the segment: {name}: {rc.solve(part, self.x[i]).problem}"
            if any(p and s and p != s for p, s in zip(self.signs[i], sg, strict=True)):
                self.reason = "singularity_crossed"
                return f"at {t:.4f} of the segment: {name}: det A or det B changes sign: a singularity is crossed"
            xs.append(q)
            signs.append(sg)
        poses = [c.shape_poses(nm, q) for nm, q in zip(names, xs, strict=True)]
        sweeps = sorted((sweep_bound(p0, p1, c.geometry[nm].bounding_radii)
                         for p0, p1, nm in zip(self.poses, poses, names, strict=True)), reverse=True)
        # two robots may move towards each other: their relative motion is bounded by both sweeps
        sweep = sweeps[0] + (sweeps[1] if len(sweeps) > 1 else 0.0)
        if sweeps[0] > c.sweep_step and depth < self.max_depth:
            return REFINE
        d = self.clearance(poses)
        if d <= 0.0:
            return f"at {t:.4f} of the segment: {self.blocked(poses)}"
        verdict = certify_step(sweep, self.d, d, depth, self.max_depth)
        if verdict is REFINE:
            return REFINE
        if verdict is not None:
            self.reason = "not_certified"
            return f"at {t:.4f} of the segment: {verdict}"
        self.x, self.signs, self.poses, self.d = xs, signs, poses, d
        return None

    def blocked(self, poses: list[np.ndarray]) -> str:
        """What touches (or comes within the clearance) at ``poses``, counted by pair; the words for the message."""
        c = self.checker
        for nm, P in zip(self.names, poses, strict=True):
            c.world.set_group_poses(nm, P)
        pairs = c.world.contacts(groups=self.names, max_pairs=1)
        self.reason = "collision"
        if not pairs:
            near = c.world.clearance(groups=self.names)
            if near.pair is None:
                return "collision"
            pairs = [near.pair]
            if near.distance > 0.0:
                self.reason = "clearance"
        c.rejections.pair(*pairs[0], motion=True)
        return f"{'collision' if self.reason == 'collision' else 'closer than the clearance:'} " \
               f"{pairs[0][0]} - {pairs[0][1]}"
