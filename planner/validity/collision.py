"""How a scene checker asks "does anything touch": the pose buffer, the compiled world, fcl for meshes.

Two implementations answer the same questions on the same pose buffer:

- ``"compiled"`` (the default): :mod:`planner.geometry.broadphase` and
  :mod:`planner.geometry.narrowphase`, every primitive pair decided in one compiled call;
  fcl is asked only about mesh pairs whose bounding boxes come close;
- ``"fcl"``: the enclosure pre-check (:mod:`planner.geometry.enclosures`) and fcl's
  narrow phase on the pairs it cannot clear (with ``precheck=False``: fcl's managers on
  the whole world). It is the previous fast path, kept as the benchmarks' baseline and
  as a second opinion in the tests.

Safety distances: each robot's ``clearance`` holds its shapes at least that far from
everything they are checked against (a pair keeps the larger of its two robots'; obstacles
have none). "Touches" then means "comes closer than the clearance", and the clearance
measured is what is left beyond it. The compiled path does it pair by pair in its narrow
phase (signed distances less the pair's clearance); the fcl path measures the close pairs
with fcl.

After a query that found contact, :meth:`SceneCollision.hit` names the pair (rows of
:attr:`SceneCollision.row_names`) when the query knows it.
"""

from __future__ import annotations

import math
from collections.abc import Collection

import numpy as np

from ..geometry import CollisionWorld, RobotGeometry, obstacle_shape
from ..geometry.broadphase import CompiledWorld, world_clearance, world_touch
from ..geometry.enclosures import capsule_segments, close_pairs, enclosure, obstacle_box
from ..geometry.narrowphase import MESH
from ..scene import Scene, SceneRobot

COLLISION_MODES = ("compiled", "fcl")
"""Accepted values of ``collision``."""
MAX_NARROW_PAIRS = 24
"""fcl path: above this many close pairs, fcl's managers check the whole world instead of pair by pair."""
CLEARANCE_ACCURACY = 1e-6
"""Relative accuracy of the compiled clearance: a lower bound within this fraction of the distance."""


class SceneCollision:
    """The collision side of a :class:`planner.validity.SceneChecker`: shapes posed in a buffer, queries on them.

    Rows of the pose buffer: every robot's shapes in scene order (:attr:`rows`), then the
    obstacles. The shapes of robots in ``moving`` (but their base plates) move; every other
    shape is static and must be posed before :meth:`freeze`.

    Args:
        scene: The scene.
        geometry: Each robot's shapes.
        moving: The robots that move, in group order.
        collision: One of :data:`COLLISION_MODES`.
        precheck: fcl path only: run the enclosure pre-check before fcl.
        clearance_of: Robot name -> its safety distance [scene unit] (default: none).
    """

    def __init__(self, scene: Scene, geometry: dict[str, RobotGeometry], moving: list[SceneRobot],
                 collision: str = "compiled", precheck: bool = True,
                 clearance_of: dict[str, float] | None = None) -> None:
        if collision not in COLLISION_MODES:
            raise ValueError(f"collision must be one of {list(COLLISION_MODES)}, got {collision!r}")
        self.mode, self.precheck = collision, precheck
        self.clearance_of = dict(clearance_of or {})
        self.max_clearance = max(self.clearance_of.values(), default=0.0)
        self.shapes = [s.shape for g in geometry.values() for s in g.shapes]
        self.obstacles = [(obstacle_shape(o), np.asarray(o.T_world_obstacle, dtype=float)) for o in scene.obstacles]
        allowed = [p for g in geometry.values() for p in g.allowed_pairs]
        self.world = CollisionWorld(self.shapes, self.obstacles, allowed)
        """The fcl world (meshes, reports, the fcl path)."""
        self.moving_names = [r.name for r in moving]
        self.group_of = {name: g for g, name in enumerate(self.moving_names)}
        self.rows: dict[str, slice] = {}
        start = 0
        for name, g in geometry.items():
            self.rows[name] = slice(start, start + len(g.shapes))
            start += len(g.shapes)
        self.row_names = [s.name for s in self.shapes] + [s.name for s, _ in self.obstacles]
        """Name of each row: the robots' shapes, then the obstacles."""
        self.required = np.array([self.clearance_of.get(name, 0.0) for name, rows in self.rows.items()
                                  for _ in range(rows.stop - rows.start)] + [0.0] * len(self.obstacles))
        """Per row, its safety distance [scene unit] (its robot's; 0 for obstacles)."""
        self.mover = [None] * len(self.row_names)
        """Per row, the moving robot a refused state is counted under (None: a static shape)."""
        self._hit: tuple[int, int] | None = None
        self.static_violation: tuple[tuple[str, str], float, float] | None = None
        """A pair of shapes that never move nearer than its clearance, (pair, distance, clearance), or None."""
        self.static_contacts: list[tuple[str, str]] = []
        """Touching pairs no motion changes (a moving robot's base plate and an obstacle or a resting robot)."""
        self.n_fcl = 0
        """Queries that asked fcl (mesh pairs, or the fcl path's close pairs)."""
        base = {r.name: r.robot.mechanism.base for r in scene.robots}
        owner = [(robot, ls.link) for robot, g in geometry.items() for ls in g.shapes]
        self.moves = np.array([robot in self.group_of and link != base[robot] for robot, link in owner], dtype=bool)
        for row, ((robot, _), m) in enumerate(zip(owner, self.moves, strict=True)):
            self.mover[row] = robot if m else None
        self._active: tuple[str, ...] | None = None
        if collision == "compiled":
            self.compiled: CompiledWorld | None = self._compiled_world(geometry, allowed)
            self._F, self._I = self.compiled.F, self.compiled.I
            self.P = self.compiled.P[:len(self.shapes)]
            for k, (_, T) in enumerate(self.obstacles):
                self.compiled.P[len(self.shapes) + k] = T
        else:
            self.compiled = None
            self.P = np.zeros((len(self.shapes), 4, 4))
        """World poses of the robots' shapes, (n_shapes, 4, 4): write them here."""

    def _compiled_world(self, geometry: dict[str, RobotGeometry], allowed: list[frozenset[str]]) -> CompiledWorld:
        """The compiled world over the robots' shapes and the obstacles."""
        index = {name: i for i, name in enumerate(self.row_names)}
        robot_index = {name: k for k, name in enumerate(geometry)}
        group, owner = [], []
        for robot, g in geometry.items():
            for k in range(len(g.shapes)):
                row = self.rows[robot].start + k
                group.append(self.group_of[robot] if self.moves[row] else -1)
                owner.append(robot_index[robot])
        group += [-1] * len(self.obstacles)
        owner += [-1] * len(self.obstacles)
        self_pairs: list[list[tuple[int, int]]] = [[] for _ in self.moving_names]
        blocked = set(allowed)
        for robot, g in geometry.items():
            if robot not in self.group_of:
                continue
            names = [ls.shape.name for ls in g.shapes]
            for a, na in enumerate(names):
                for nb in names[a + 1:]:
                    i, j = index[na], index[nb]
                    if (self.moves[i] or self.moves[j]) and frozenset((na, nb)) not in blocked:
                        self_pairs[self.group_of[robot]].append((i, j))
        return CompiledWorld(self.shapes + [s for s, _ in self.obstacles], group, owner, self_pairs,
                             required=self.required)

    def freeze(self) -> None:
        """Take the static shapes' poses as final (call once every robot is posed)."""
        if self.compiled is not None:
            self.compiled.freeze_static()
            for group, i, j in self.compiled.static_mesh_pairs:  # once: a base plate near a mesh obstacle
                d = self.world.pairs_min_distance([(i, j)], self.row_names, self.compiled.P)
                self.compiled.lower_static_gap(group, d - self.compiled.need(i, j))
        else:
            self._enclosures = _Enclosures(self)
        self.sync_fcl()
        self.static_violation = self._static_clearance()
        self.static_contacts = self._static_contacts()

    def _static_clearance(self) -> tuple[tuple[str, str], float, float] | None:
        """The first pair of static shapes closer than its clearance (the queries never look at them)."""
        if self.max_clearance <= 0.0:
            return None
        static = [i for i in range(len(self.row_names)) if i >= len(self.shapes) or not self.moves[i]]
        obstacle = len(self.shapes)
        names, allowed = self.row_names, self.world.allowed_pairs
        poses = self.row_poses()
        for a, i in enumerate(static):
            for j in static[a + 1:]:
                need = max(self.required[i], self.required[j])
                if need <= 0.0 or (i >= obstacle and j >= obstacle) or frozenset((names[i], names[j])) in allowed:
                    continue
                d = self.world.pairs_min_distance([(i, j)], names, poses)
                if d < need:
                    return (names[i], names[j]), d, float(need)
        return None

    def _static_contacts(self) -> list[tuple[str, str]]:
        """Touching pairs of the moving robots that involve no moving link (found once, as fcl sees them)."""
        if not self.moving_names:
            return []
        moving = {name for name, m in zip(self.row_names, self.moves, strict=False) if m}
        pairs = self.world.contacts(groups=self.moving_names, max_pairs=100_000)
        return [p for p in pairs if p[0] not in moving and p[1] not in moving]

    def activate_all(self) -> None:
        """Check every pair again (a compiled query that follows needs no group choice)."""
        if self.compiled is not None and self._active is not None:
            self._activate(None)

    def _activate(self, groups: Collection[str] | None) -> None:
        key = None if groups is None else tuple(groups)
        if key != self._active:
            self.compiled.set_active(None if key is None else [self.group_of[g] for g in key])
            self._active = key

    # -- queries ------------------------------------------------------------------------------
    def touches(self, groups: Collection[str] | None = None) -> bool:
        """Whether a checked pair (of ``groups``: moving robot names; ``None``: all) touches or comes closer than
        its clearance; the pair is then left for :meth:`hit`."""
        self._hit = None
        if self.compiled is None:
            return self._enclosures.touches(groups)
        if groups is not None or self._active is not None:
            self._activate(groups)
        return self.settle(world_touch(self._F, self._I, 0.0))

    def settle(self, verdict: int) -> bool:
        """Whether the compiled world's ``verdict`` (:func:`~planner.geometry.broadphase.world_touch`'s, for the
        poses in the buffer) means contact: 1 does; mesh pairs it left (-k) are asked of fcl."""
        self._hit = None
        if verdict >= 0:
            if verdict == 1:
                self._hit = self.compiled.hit()
            return verdict == 1
        self.n_fcl += 1
        for i, j in self.compiled.mesh_pairs().tolist():
            if self.fcl_gap(i, j) <= 0.0:
                self._hit = (i, j)
                return True
        return False

    def fcl_gap(self, i: int, j: int) -> float:
        """fcl's distance of rows i and j at the compiled world's poses less their clearance (<= 0: too close)."""
        d = self.world.pairs_min_distance([(i, j)], self.row_names, self.compiled.P)
        return d if d <= 0.0 else d - self.compiled.need(i, j)

    def clearance(self, cap: float, groups: Collection[str] | None = None) -> float:
        """Lower bound of the distance the checked pairs keep beyond their clearances, capped at ``cap`` [m]; 0 on
        contact or within a clearance."""
        if self.compiled is None:
            return self._enclosures.clearance(cap, groups)
        if groups is not None or self._active is not None:
            self._activate(groups)
        d = world_clearance(self._F, self._I, cap, CLEARANCE_ACCURACY)
        if d > 0.0 and self.compiled.mesh_count():
            self.n_fcl += 1
            d = min([d] + [self.fcl_gap(i, j) for i, j in self.compiled.mesh_pairs().tolist()])
        return max(0.0, min(d, cap))

    def hit(self) -> tuple[int, int] | None:
        """The pair (rows of :attr:`row_names`) the last refusing query found, or None when it does not know it."""
        return self._hit

    def touching(self, pair: tuple[int, int]) -> bool:
        """Whether the two rows, as posed in the buffer, touch (not only come closer than their clearance)."""
        i, j = pair
        if self.compiled is not None and MESH not in (self.compiled.kind(i), self.compiled.kind(j)):
            return self.compiled.distance(i, j) <= 0.0
        return self.world.pairs_min_distance([pair], self.row_names, self.row_poses()) <= 0.0

    def row_poses(self) -> np.ndarray:
        """Every row's pose, (n_rows, 4, 4): the buffer's, then the obstacles'."""
        if self.compiled is not None:
            return self.compiled.P
        return np.concatenate([self.P, np.array([T for _, T in self.obstacles]).reshape(-1, 4, 4)])

    def sync_fcl(self, names: Collection[str] | None = None) -> None:
        """Copy the buffer's poses of robots ``names`` (default: the moving ones) into the fcl world."""
        for name in self.moving_names if names is None else names:
            self.world.set_group_poses(name, self.P[self.rows[name]])

    def contacts(self, groups: Collection[str] | None = None, max_pairs: int = 1) -> list[tuple[str, str]]:
        """fcl's colliding pairs (by name) at the buffer's poses, for messages."""
        self.sync_fcl()
        return self.world.contacts(groups=list(groups) if groups is not None else self.moving_names,
                                   max_pairs=max_pairs)


class _Enclosures:
    """The fcl path: enclosures of the moving shapes (capsules) and of everything static (boxes), then fcl."""

    def __init__(self, sc: SceneCollision) -> None:
        self.sc = sc
        shapes, obstacles, moves = sc.shapes, sc.obstacles, sc.moves
        index = {s.name: i for i, s in enumerate(shapes)}
        mov = [s for s, m in zip(shapes, moves, strict=True) if m]
        enc = [enclosure(s) for s in shapes]
        self.half = np.array([e.half for e in enc])
        self.rad = np.array([e.radius for e in enc])
        self.A = np.zeros((len(shapes), 3))
        self.B = np.zeros((len(shapes), 3))
        allowed = sc.world.allowed_pairs
        pairs = [(index[a.name], index[b.name]) for i, a in enumerate(mov) for b in mov[i + 1:]
                 if frozenset((a.name, b.name)) not in allowed]
        self.pairs = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        boxes = [obstacle_box(sh, T) for sh, T in obstacles]
        box_names = [sh.name for sh, _ in obstacles]
        for sh, m in zip(shapes, moves, strict=True):
            if not m:
                boxes.append(obstacle_box(sh, sc.P[index[sh.name]]))
                box_names.append(sh.name)
        self.box_R = np.array([b[0] for b in boxes]).reshape(-1, 3, 3)
        self.box_c = np.array([b[1] for b in boxes]).reshape(-1, 3)
        self.box_h = np.array([b[2] for b in boxes]).reshape(-1, 3)
        self.shape_box = np.array([(index[a.name], k) for a in mov for k, bn in enumerate(box_names)
                                   if frozenset((a.name, bn)) not in allowed], dtype=np.int64).reshape(-1, 2)
        self.margin = max(1e-9, sc.max_clearance)
        # narrow phase: names and poses numbered like enclosures.close_pairs (shapes, then boxes)
        self.names = [s.name for s in shapes] + box_names
        rows = {name: i for i, name in enumerate(sc.row_names)}
        self.to_row = [rows[name] for name in self.names]
        """Row (of the scene collision) of each narrow-phase entry."""
        self.required = [float(sc.required[r]) for r in self.to_row]
        n = len(shapes)
        P_all = np.tile(np.eye(4), (n + len(boxes), 1, 1))
        P_all[:n] = sc.P
        for k, bn in enumerate(box_names):
            if bn in index:
                P_all[n + k] = sc.P[index[bn]]
        self.P_all = P_all
        sc.P = P_all[:n]  # a view: posing writes into P_all
        self.close = np.zeros((MAX_NARROW_PAIRS, 2), dtype=np.int64)
        owner = [name for name, rows in sc.rows.items() for _ in range(rows.stop - rows.start)]
        self.group = np.array([sc.group_of[o] if m else -1 for o, m in zip(owner, moves, strict=True)],
                              dtype=np.int64)
        self.box_rad = np.linalg.norm(self.box_h, axis=1) if len(boxes) else np.zeros(0)
        self.balls = np.zeros((max(len(sc.moving_names), 1), 4))

    def _close_pairs(self, margin: float) -> int:
        capsule_segments(self.sc.P, self.half, self.A, self.B)
        return close_pairs(self.A, self.B, self.rad, self.pairs, self.box_R, self.box_c, self.box_h,
                           self.shape_box, margin, len(self.half), self.close, self.group, self.box_rad, self.balls)

    def gap(self, i: int, j: int) -> float:
        """fcl's distance of narrow-phase entries i and j less their clearance (<= 0: too close)."""
        d = self.sc.world.pairs_min_distance([(i, j)], self.names, self.P_all)
        return d if d <= 0.0 else d - max(self.required[i], self.required[j])

    def touches(self, groups: Collection[str] | None) -> bool:
        sc = self.sc
        if groups is None and sc.precheck:
            n = self._close_pairs(self.margin)
            if n == 0:
                return False
            if n <= MAX_NARROW_PAIRS:
                sc.n_fcl += 1
                pairs = self.close[:n].tolist()
                if sc.max_clearance > 0.0:
                    hit = next(((i, j) for i, j in pairs if self.gap(i, j) <= 0.0), None)
                else:
                    hit = sc.world.colliding_pair(pairs, self.names, self.P_all)
                if hit is not None:
                    sc._hit = (self.to_row[hit[0]], self.to_row[hit[1]])
                return hit is not None
        sc.n_fcl += 1
        sc.sync_fcl()
        names = list(groups) if groups is not None else sc.moving_names
        if sc.max_clearance > 0.0:  # conservative: the largest clearance for every pair
            return sc.world.clearance(groups=names).distance < sc.max_clearance
        return sc.world.in_collision(groups=names)

    def clearance(self, cap: float, groups: Collection[str] | None) -> float:
        sc = self.sc
        if groups is None:
            n = self._close_pairs(cap + sc.max_clearance)
            if n == 0:
                return cap
            sc.n_fcl += 1
            if n <= MAX_NARROW_PAIRS:
                return max(0.0, min(min(self.gap(i, j) for i, j in self.close[:n].tolist()), cap))
        sc.sync_fcl()
        d = sc.world.clearance(groups=list(groups) if groups is not None else sc.moving_names).distance
        d -= sc.max_clearance
        return max(0.0, min(d, cap)) if math.isfinite(d) else cap
