"""Independent re-validation of a planned trajectory, state by state, at a finer resolution.

This is the check every reported path passes before it is shown or written, and what
``parakin validate`` runs on a file. It shares nothing with the planner's hot path
(:mod:`planner.validity`, the compiled kernels) but the kinematic model and the collision
shapes: closure by the symbolic model's Newton (``kinematics.solve_closure``),
singularity measures by the reference implementation (``Robot.singularity_report``),
joint limits re-read from the robot file and the scene, collisions in a fresh
collision world.

Between two consecutive steps of the trajectory, ``factor`` - 1 states are inserted by
linear interpolation of the operational coordinates, and the joint solution is
continued through them. A trajectory passes when at every state: max|F| <= 1e-9 (robot
unit), every joint is within its limits, each sigma of N, A, B is at or above the
robot's threshold, the orientation signs (det [N K], det [N M]) are those of the
robot's working mode, no shape of a moving robot touches anything it may not, no robot
with a safety distance (``clearance``) comes closer than it to anything it may not touch
(a pair of robots: the larger of their two); and at every step of the file the continued
solution equals the stored joint values (same assembly branch).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from kinematics import JointKind, SerialLink, solve_closure

from ..geometry import CollisionWorld, RobotGeometry, derive_geometry, obstacle_shape
from ..scene import Scene, SceneRobot, rest_configuration

RESIDUAL_TOL = 1e-9
"""Largest accepted max|F| [robot length unit]."""


@dataclass
class ValidationReport:
    """Outcome of a re-validation."""

    ok: bool = True
    factor: int = 10
    checked_states: int = 0
    problems: list[str] = field(default_factory=list)
    min_sigma: dict[str, dict[str, float]] = field(default_factory=dict)
    min_clearance: float = math.inf
    max_residual: float = 0.0

    def add(self, problem: str, limit: int = 50) -> None:
        self.ok = False
        if len(self.problems) < limit:
            self.problems.append(problem)

    def as_dict(self) -> dict:
        return {
            "ok": self.ok, "factor": self.factor, "checked_states": self.checked_states,
            "problems": self.problems, "min_sigma": self.min_sigma,
            "min_clearance": self.min_clearance if math.isfinite(self.min_clearance) else None,
            "max_residual": self.max_residual,
        }


def _limit_table(sr: SceneRobot) -> tuple[np.ndarray, np.ndarray, list[tuple[int, int, float, str]]]:
    m = sr.robot.model
    lo = np.full(m.n_variables, -np.inf)
    hi = np.full(m.n_variables, np.inf)
    cones = []
    for link in sr.robot.mechanism.links:
        if isinstance(link, SerialLink):
            comps = link.joint.kind.components
            idx = [m.variable(f"{link.name}.{c}").index for c in comps]
            lo[idx] = [-np.inf if v is None else v for v in (link.joint.limits.lower or (None,) * len(comps))]
            hi[idx] = [np.inf if v is None else v for v in (link.joint.limits.upper or (None,) * len(comps))]
            cone = sr.cones.get(link.name, link.joint.limits.cone)
            if cone is not None and link.joint.kind in (JointKind.U, JointKind.S):
                cones.append((idx[0], idx[1], cone, link.name))
    for label, (a, b) in sr.limits.items():
        lo[m.variable(label).index], hi[m.variable(label).index] = a, b
    return lo, hi, cones


def revalidate(
    scene: Scene,
    robots: list[dict],
    *,
    factor: int = 10,
    progress: Callable[[int, int], None] | None = None,
) -> ValidationReport:
    """Re-check trajectories ``robots`` (the "robots" entries of a trajectory file) in ``scene``.

    Every robot of the scene without an entry stays where :func:`rest_configuration` puts it.
    """
    rep = ValidationReport(factor=factor)
    entries = {r["name"]: r for r in robots}
    for name in entries:
        if name not in [r.name for r in scene.robots]:
            rep.add(f"robot {name!r} of the trajectory is not in the scene")
            return rep
    geoms = {r.name: derive_geometry(r) for r in scene.robots}
    world = CollisionWorld(
        [s.shape for g in geoms.values() for s in g.shapes],
        [(obstacle_shape(o), o.T_world_obstacle) for o in scene.obstacles],
        [p for g in geoms.values() for p in g.allowed_pairs],
    )
    moving: list[SceneRobot] = []
    for sr in scene.robots:
        if sr.name in entries:
            moving.append(sr)
        else:
            link_poses = sr.robot.model.transforms_numeric(rest_configuration(sr))
            world.set_group_poses(sr.name, geoms[sr.name].poses(sr.T_world_base, link_poses))
    data = _stored_steps(rep, moving, entries)
    if data is not None:
        _Audit(rep, world, geoms, moving, data, [r for r in scene.robots if r.clearance > 0.0]).run(progress)
    return rep


def _stored_steps(rep: ValidationReport, moving: list[SceneRobot],
                  entries: dict[str, dict]) -> dict[str, tuple[np.ndarray, np.ndarray]] | None:
    """Per moving robot: the stored times (n,) and joint values (n, n_x); None (and a problem) when they do not fit."""
    data = {}
    for sr in moving:
        e = entries[sr.name]
        m = sr.robot.model
        names = [v.name for v in m.variables]
        if [v["name"] for v in e["variables"]] != names:
            rep.add(f"{sr.name}: the trajectory's variables do not match robot model {sr.model!r}")
            return None
        if list(e["operational"]) != [m.variables[i].label for i in m.operational]:
            rep.add(f"{sr.name}: operational variables {e['operational']} do not match the model")
            return None
        q = np.array([[s["q"][n] for n in names] for s in e["steps"]])
        t = np.array([s["t"] for s in e["steps"]])
        data[sr.name] = (t, q)
    n_steps = {len(d[0]) for d in data.values()}
    if len(n_steps) != 1 or min(n_steps) < 1:
        rep.add(f"robots have different numbers of steps: {sorted(n_steps)}; a joint trajectory shares one time base")
        return None
    for sr in moving:
        if not np.allclose(data[sr.name][0], data[moving[0].name][0]):
            rep.add(f"{sr.name}: time base differs from {moving[0].name}'s")
            return None
    return data


class _Audit:
    """The state-by-state check of the stored steps, ``rep.factor`` states per step."""

    def __init__(self, rep: ValidationReport, world: CollisionWorld, geoms: dict[str, RobotGeometry],
                 moving: list[SceneRobot], data: dict[str, tuple[np.ndarray, np.ndarray]],
                 guarded: list[SceneRobot]) -> None:
        self.rep, self.world, self.geoms, self.moving, self.data = rep, world, geoms, moving, data
        self.guarded = guarded
        self.tables = {sr.name: _limit_table(sr) for sr in moving}
        self.ref_signs = {}
        for sr in moving:
            ms = sr.robot.singularity_report(sr.robot.analysis.x).measures
            self.ref_signs[sr.name] = (ms["A"].det_sign, ms["B"].det_sign)
            rep.min_sigma[sr.name] = {k: math.inf for k in "NAB"}
        self.current = {sr.name: data[sr.name][1][0].copy() for sr in moving}

    def run(self, progress: Callable[[int, int], None] | None) -> None:
        rep, world, factor = self.rep, self.world, self.rep.factor
        n = len(next(iter(self.data.values()))[0])
        total = (n - 1) * factor + 1
        count = 0
        for k in range(n):
            subs = [0.0] if k == 0 else [j / factor for j in range(1, factor + 1)]
            for f in subs:
                count += 1
                where = f"step {k}" if f in (0.0, 1.0) else f"between steps {k - 1} and {k} ({f:.2f})"
                for sr in self.moving:
                    self.check_robot(sr, k, f, where)
                if world.in_collision():
                    pairs = world.contacts(max_pairs=3)
                    rep.add(f"at {where}: collision {', '.join(f'{a} - {b}' for a, b in pairs)}")
                for sr in self.guarded:
                    near = world.clearance(groups=[sr.name])
                    if near.pair is not None and 0.0 < near.distance < sr.clearance:
                        rep.add(f"at {where}: {near.pair[0]} - {near.pair[1]} {near.distance:.4g} apart, closer "
                                f"than the clearance {sr.clearance:g} of {sr.name}")
                if f in (0.0, 1.0):
                    rep.min_clearance = min(rep.min_clearance, world.clearance().distance)
                if progress is not None:
                    progress(count, total)
        rep.checked_states = count

    def check_robot(self, sr: SceneRobot, k: int, f: float, where: str) -> None:
        """Solve robot ``sr`` at fraction ``f`` of the way to step k, check it and pose it."""
        rep = self.rep
        _, q = self.data[sr.name]
        m = sr.robot.model
        op = list(m.operational)
        target = q[k] if k == 0 else q[k - 1] + f * (q[k] - q[k - 1])
        x0 = self.current[sr.name].copy()
        x0[op] = target[op]
        free = sorted(set(m.active) | set(m.passive))
        res = solve_closure(m.f_numeric, m.jacobian_numeric, x0, free=free, tol=1e-13, max_iter=50,
                            scale=sr.robot.mechanism.length_scale())
        x = res.x
        resid = float(np.max(np.abs(m.f_numeric(x)))) if m.n_equations else 0.0
        rep.max_residual = max(rep.max_residual, resid)
        if resid > RESIDUAL_TOL:
            rep.add(f"{sr.name} at {where}: closure not satisfied, max|F| = {resid:.3g}")
            return
        if f in (0.0, 1.0):
            scale = m.column_scale(sr.robot.mechanism.length_scale())
            dev = float(np.max(np.abs((x - q[k])[free] / scale[free]))) if free else 0.0
            if dev > 1e-6:
                rep.add(f"{sr.name} at {where}: continued solution differs from the stored joint "
                        f"values by {dev:.3g} (scaled): another assembly branch")
        self.check_limits(sr, x, where)
        self.check_singularities(sr, x, where)
        self.current[sr.name] = x
        self.world.set_group_poses(sr.name, self.geoms[sr.name].poses(sr.T_world_base, m.transforms_numeric(x)))

    def check_limits(self, sr: SceneRobot, x: np.ndarray, where: str) -> None:
        m = sr.robot.model
        lo, hi, cones = self.tables[sr.name]
        bad = np.nonzero((x < lo - 1e-9) | (x > hi + 1e-9))[0]
        for i in bad[:3]:
            self.rep.add(f"{sr.name} at {where}: {m.variables[i].label} = {x[i]:.6g} outside "
                         f"[{lo[i]:.6g}, {hi[i]:.6g}]")
        for irx, iry, cone, link in cones:
            tilt = math.acos(max(-1.0, min(1.0, math.cos(x[irx]) * math.cos(x[iry]))))
            if tilt > cone + 1e-9:
                self.rep.add(f"{sr.name} at {where}: {link} tilted {math.degrees(tilt):.3f} deg beyond "
                             f"its cone {math.degrees(cone):.3f} deg")

    def check_singularities(self, sr: SceneRobot, x: np.ndarray, where: str) -> None:
        rep = self.rep
        ms = sr.robot.singularity_report(x).measures
        for key in "NAB":
            rep.min_sigma[sr.name][key] = min(rep.min_sigma[sr.name][key], ms[key].sigma)
            if ms[key].sigma < sr.thresholds[key]:
                rep.add(f"{sr.name} at {where}: sigma({key}) = {ms[key].sigma:.4g} below threshold "
                        f"{sr.thresholds[key]:g}")
        signs = (ms["A"].det_sign, ms["B"].det_sign)
        if signs != self.ref_signs[sr.name]:
            rep.add(f"{sr.name} at {where}: orientation signs {signs} differ from the working "
                    f"mode's {self.ref_signs[sr.name]}")
