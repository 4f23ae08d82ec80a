"""How a scene checker asks "does anything touch": the pose buffer, the compiled world, fcl for meshes.

Two implementations answer the same questions on the same pose buffer:

- ``"compiled"`` (the default): :mod:`planner.geometry.broadphase` and
  :mod:`planner.geometry.narrowphase`, every primitive pair decided in one compiled call;
  fcl is asked only about mesh pairs whose bounding boxes come close;
- ``"fcl"``: the enclosure pre-check (:mod:`planner.geometry.enclosures`) and fcl's
  narrow phase on the pairs it cannot clear (with ``precheck=False``: fcl's managers on
  the whole world). It is the previous fast path, kept as the benchmarks' baseline and
  as a second opinion in the tests.
"""

from __future__ import annotations

import math
from collections.abc import Collection

import numpy as np

from ..geometry import CollisionWorld, RobotGeometry, obstacle_shape
from ..geometry.broadphase import CompiledWorld, world_clearance, world_touch
from ..geometry.enclosures import capsule_segments, close_pairs, enclosure, obstacle_box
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
    """

    def __init__(self, scene: Scene, geometry: dict[str, RobotGeometry], moving: list[SceneRobot],
                 collision: str = "compiled", precheck: bool = True) -> None:
        if collision not in COLLISION_MODES:
            raise ValueError(f"collision must be one of {list(COLLISION_MODES)}, got {collision!r}")
        self.mode, self.precheck = collision, precheck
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
        self.n_fcl = 0
        """Queries that asked fcl (mesh pairs, or the fcl path's close pairs)."""
        base = {r.name: r.robot.mechanism.base for r in scene.robots}
        owner = [(robot, ls.link) for robot, g in geometry.items() for ls in g.shapes]
        self.moves = np.array([robot in self.group_of and link != base[robot] for robot, link in owner], dtype=bool)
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
        return CompiledWorld(self.shapes + [s for s, _ in self.obstacles], group, owner, self_pairs)

    def freeze(self) -> None:
        """Take the static shapes' poses as final (call once every robot is posed)."""
        if self.compiled is not None:
            self.compiled.freeze_static()
            for group, i, j in self.compiled.static_mesh_pairs:  # once: a base plate near a mesh obstacle
                self.compiled.lower_static_gap(group, self.world.pairs_min_distance([(i, j)], self.row_names,
                                                                                    self.compiled.P))
        else:
            self._enclosures = _Enclosures(self)

    def _activate(self, groups: Collection[str] | None) -> None:
        key = None if groups is None else tuple(groups)
        if key != self._active:
            self.compiled.set_active(None if key is None else [self.group_of[g] for g in key])
            self._active = key

    # -- queries ------------------------------------------------------------------------------
    def touches(self, groups: Collection[str] | None = None, margin: float = 0.0) -> bool:
        """Whether a checked pair (of ``groups``: moving robot names; ``None``: all) is within ``margin`` [m]."""
        if self.compiled is None:
            return self._enclosures.touches(groups)
        if groups is not None or self._active is not None:
            self._activate(groups)
        verdict = world_touch(self._F, self._I, margin)
        if verdict >= 0:
            return verdict == 1
        self.n_fcl += 1
        if margin > 0.0:
            return self.world.pairs_min_distance(self.compiled.mesh_pairs().tolist(), self.row_names,
                                                 self.compiled.P) <= margin
        return self.world.pairs_in_collision(self.compiled.mesh_pairs().tolist(), self.row_names, self.compiled.P)

    def clearance(self, cap: float, groups: Collection[str] | None = None) -> float:
        """Lower bound of the checked pairs' smallest distance, capped at ``cap`` [m]; 0 on contact."""
        if self.compiled is None:
            return self._enclosures.clearance(cap, groups)
        if groups is not None or self._active is not None:
            self._activate(groups)
        d = world_clearance(self._F, self._I, cap, CLEARANCE_ACCURACY)
        if d > 0.0 and self.compiled.mesh_count():
            self.n_fcl += 1
            d = min(d, self.world.pairs_min_distance(self.compiled.mesh_pairs().tolist(), self.row_names,
                                                     self.compiled.P))
        return max(0.0, min(d, cap))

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
        self.margin = 1e-9
        # narrow phase: names and poses numbered like enclosures.close_pairs (shapes, then boxes)
        self.names = [s.name for s in shapes] + box_names
        n = len(shapes)
        P_all = np.tile(np.eye(4), (n + len(boxes), 1, 1))
        P_all[:n] = sc.P
        for k, bn in enumerate(box_names):
            if bn in index:
                P_all[n + k] = sc.P[index[bn]]
        self.P_all = P_all
        sc.P = P_all[:n]  # a view: posing writes into P_all
        self.close = np.zeros((MAX_NARROW_PAIRS, 2), dtype=np.int64)
        robot_of = {name: g for g, name in enumerate(sc.moving_names)}
        owner = [name for name, rows in sc.rows.items() for _ in range(rows.stop - rows.start)]
        self.group = np.array([robot_of[o] if m else -1 for o, m in zip(owner, moves, strict=True)], dtype=np.int64)
        self.box_rad = np.linalg.norm(self.box_h, axis=1) if len(boxes) else np.zeros(0)
        self.balls = np.zeros((max(len(sc.moving_names), 1), 4))

    def _close_pairs(self, margin: float) -> int:
        capsule_segments(self.sc.P, self.half, self.A, self.B)
        return close_pairs(self.A, self.B, self.rad, self.pairs, self.box_R, self.box_c, self.box_h,
                           self.shape_box, margin, len(self.half), self.close, self.group, self.box_rad, self.balls)

    def touches(self, groups: Collection[str] | None) -> bool:
        sc = self.sc
        if groups is None and sc.precheck:
            n = self._close_pairs(self.margin)
            if n == 0:
                return False
            if n <= MAX_NARROW_PAIRS:
                sc.n_fcl += 1
                return sc.world.pairs_in_collision(self.close[:n].tolist(), self.names, self.P_all)
        sc.n_fcl += 1
        sc.sync_fcl()
        return sc.world.in_collision(groups=list(groups) if groups is not None else sc.moving_names)

    def clearance(self, cap: float, groups: Collection[str] | None) -> float:
        sc = self.sc
        if groups is None:
            n = self._close_pairs(cap)
            if n == 0:
                return cap
            sc.n_fcl += 1
            if n <= MAX_NARROW_PAIRS:
                return max(0.0, min(sc.world.pairs_min_distance(self.close[:n].tolist(), self.names, self.P_all),
                                    cap))
        sc.sync_fcl()
        d = sc.world.clearance(groups=list(groups) if groups is not None else sc.moving_names).distance
        return max(0.0, min(d, cap)) if math.isfinite(d) else cap
