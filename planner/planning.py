"""Planning a scene: tasks to OMPL problem, path to joint trajectory, independent re-validation.

Robots with a task move together in the compound operational space of all of them
("joint" mode); robots without a task stay at their assembled reference and are
obstacles. OMPL sees every length divided by its robot's characteristic length, so one
unit of distance is comparable for all robots and for rotations [rad].
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import state_space
from .revalidate import ValidationReport, revalidate
from .scene import Scene, SceneRobot
from .trajectory import FORMAT, VERSION, write_json_atomic
from .validity import SceneChecker

SPEED = 0.25
"""Speed of the time parameterisation: characteristic lengths (or rad) per second."""
STEP = 0.02
"""Spacing of the trajectory's steps in the scaled operational space."""


@dataclass
class PlanOutcome:
    """What planning a scene produced."""

    found: bool
    """A path was found and passed the independent re-validation."""
    message: str
    """Diagnosis for people."""
    diagnosis: list[dict] = field(default_factory=list)
    """Start/goal reports per robot when they are invalid."""
    trajectory: dict | None = None
    """The trajectory file's content (also when the re-validation failed: then found is False)."""
    result: state_space.PlanResult | None = None
    """OMPL's result."""
    validation: ValidationReport | None = None
    """The independent re-validation."""
    timings: dict[str, float] = field(default_factory=dict)
    """Wall times [s]."""
    checker: SceneChecker | None = None
    """The validity checker used (its counters hold the statistics)."""


def task_vector(sr: SceneRobot, which: str) -> np.ndarray:
    """Start or goal of ``sr`` as an operational vector in model order."""
    task = getattr(sr.task, which)
    return np.array([task[label] for label in sr.operational_labels])


def diagnose_tasks(checker: SceneChecker, start: np.ndarray, goal: np.ndarray) -> tuple[list[dict], str]:
    """Reports of the robots whose start or goal is invalid, and one line per problem for people."""
    diagnosis = []
    for which, x in (("start", start), ("goal", goal)):
        for d in checker.diagnose(x):
            if not d["valid"]:
                diagnosis.append({"which": which, **d})
    lines = [f"{d['which']} of robot {d['name']!r} is invalid: {'; '.join(d['reasons'])}" for d in diagnosis]
    return diagnosis, "\n".join(lines)


def _spaces(moving: list[SceneRobot]) -> tuple[list[state_space.RobotSpace], np.ndarray]:
    """OMPL spaces (lengths divided by L) and the per-coordinate scale to undo it."""
    spaces, scales = [], []
    for sr in moving:
        m = sr.robot.model
        L = sr.robot.mechanism.length_scale()
        comps = [m.variables[i].component for i in m.operational]
        names = comps if len(set(comps)) == len(comps) else list(sr.operational_labels)
        coords = []
        for i, name, label in zip(m.operational, names, sr.operational_labels, strict=True):
            s = L if m.variables[i].is_length else 1.0
            lo, hi = sr.bounds[label]
            coords.append(state_space.Coordinate(name, lo / s, hi / s, "length" if s != 1.0 else "angle"))
            scales.append(s)
        rotation = "euler" if {"rx", "ry", "rz"} <= set(names) else None
        spaces.append(state_space.RobotSpace(sr.name, tuple(coords), rotation))
    return spaces, np.array(scales)


def plan_scene(
    scene: Scene,
    *,
    planner: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    simplify: bool | None = None,
    objective: str | None = None,
    factor: int = 10,
    progress: Callable[[str, float, int], None] | None = None,
    verbose: bool = False,
    mode: str | None = None,
    robots: list[str] | None = None,
    backend: str = "compiled",
) -> PlanOutcome:
    """Plan every task of ``scene`` together; re-validate the path before returning it.

    Args:
        scene: the scene.
        planner, time_limit, seed, simplify, objective: override the scene's
            ``[planning]`` settings; objective "length" or "margin" (maximise the
            smallest singularity margin along the path; needs RRTstar or BITstar).
        factor: resolution factor of the independent re-validation.
        progress: ``progress(stage, elapsed_s, count)``.
        verbose: show OMPL's console output.
        robots: plan only these robots (each needs a task); the others stay at their
            task's start (or reference when they have no task). Default: every robot
            with a task.
        backend: "compiled" (default) or "numpy", the validity checker's implementation
            (same semantics; "numpy" is the benchmark's baseline).
        mode: "joint" (this function) or "prioritized" (``prioritized.plan_prioritized``:
            robots one after another in space-time); default: the scene's ``[planning] mode``.
    """
    settings = scene.planning
    mode = mode or settings.mode
    if mode == "prioritized":
        from .prioritized import plan_prioritized

        return plan_prioritized(scene, planner=planner, time_limit=time_limit, seed=seed, simplify=simplify,
                                objective=objective, factor=factor, progress=progress, verbose=verbose)
    if mode != "joint":
        from .exceptions import PlannerError

        raise PlannerError(f"unknown planning mode {mode!r}; accepted: joint, prioritized")
    planner = planner or settings.planner
    time_limit = settings.time if time_limit is None else time_limit
    seed = settings.seed if seed is None else seed
    simplify = settings.simplify if simplify is None else simplify
    objective = objective or settings.objective
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    if robots is not None:
        from .exceptions import PlannerError

        for name in robots:
            sr = next((r for r in scene.robots if r.name == name), None)
            if sr is None or sr.task is None:
                raise PlannerError(f"robot {name!r} is not a robot with a task in scene {scene.name!r}; "
                                   f"robots with a task: {[r.name for r in scene.robots if r.task]}")
    checker = SceneChecker(scene, moving=robots, backend=backend)
    timings["setup_s"] = time.perf_counter() - t0
    moving = checker.moving
    if not moving:
        return PlanOutcome(False, f"scene {scene.name!r} has no task: nothing to plan", checker=checker)
    start = np.concatenate([task_vector(r, "start") for r in moving])
    goal = np.concatenate([task_vector(r, "goal") for r in moving])
    diagnosis, message = diagnose_tasks(checker, start, goal)
    if diagnosis:
        return PlanOutcome(False, message, diagnosis, checker=checker, timings=timings)

    spaces, scales = _spaces(moving)

    def is_valid(y: np.ndarray) -> bool:
        return checker.is_valid(y * scales)

    def check_motion(y0: np.ndarray, y1: np.ndarray) -> bool:
        return checker.check_motion(y0 * scales, y1 * scales)

    cost = "length"
    if objective == "margin":
        def cost(y: np.ndarray) -> float:  # noqa: E306 - the margin objective's state cost
            sols = checker.solve_all(y * scales)
            return -min(min(s.sigma[k] / r.thresholds[k] for k in "NAB") for s, r in zip(sols, moving, strict=True))
    elif objective != "length":
        from .exceptions import PlannerError

        raise PlannerError(f"unknown objective {objective!r}; accepted: length, margin")

    def ompl_progress(elapsed: float, n: int) -> None:
        if progress:
            progress("planning", elapsed, n)

    result = state_space.plan(
        spaces, is_valid, check_motion, start / scales, goal / scales,
        planner=planner, time_limit=time_limit, seed=seed, simplify=simplify, objective=cost,
        progress=ompl_progress, verbose=verbose,
    )
    timings["planning_s"] = result.planning_time
    timings["simplify_s"] = result.simplify_time
    if not result.found:
        return PlanOutcome(False, result.message, result=result, checker=checker, timings=timings)

    dense = result.interpolate(STEP) * scales
    robots = trajectory_entries(checker, dense)
    stats = {"validity_checks": checker.n_checks, "motion_checks": checker.n_motion_checks,
             "vertices": result.stats.vertices, "ompl_status": result.stats.ompl_status}
    return validated_outcome(scene, robots, result, checker, timings, t0, progress, factor,
                             header={"planner": result.planner, "seed": seed, "mode": "joint",
                                     "objective": objective},
                             stats=stats, message=result.message)


def validated_outcome(scene: Scene, robots: list[dict], result, checker, timings: dict, t0: float,
                      progress, factor: int, *, header: dict, stats: dict, message: str) -> PlanOutcome:
    """Re-validate planned trajectories independently and wrap them as an outcome and a trajectory document.

    ``found`` is true only when the re-validation passes; otherwise the message says why.
    """
    t2 = time.perf_counter()

    def validation_progress(i: int, n: int) -> None:
        if progress:
            progress("validating", time.perf_counter() - t2, i)

    report = revalidate(scene, robots, factor=factor, progress=validation_progress)
    timings["validation_s"] = time.perf_counter() - t2
    timings["total_s"] = time.perf_counter() - t0
    traj = {
        "format": FORMAT, "version": VERSION,
        "found": report.ok,
        "scene": str(scene.path) if scene.path else scene.name,
        "scene_sha256": scene.sha256,
        "length_unit": scene.length_unit,
        **header,
        "timings": timings,
        "stats": stats,
        "robots": robots,
        "validation": report.as_dict(),
    }
    if not report.ok:
        msg = ("the planned path FAILED the independent re-validation and is not a solution: "
               + "; ".join(report.problems[:5]))
        return PlanOutcome(False, msg, trajectory=traj, result=result, validation=report, checker=checker,
                           timings=timings)
    return PlanOutcome(True, message, trajectory=traj, result=result, validation=report,
                       checker=checker, timings=timings)


def trajectory_entries(checker: SceneChecker, dense: np.ndarray) -> list[dict]:
    """Per moving robot: the steps of the trajectory (time, coordinates, joints, sigmas, clearance)."""
    parts = [checker.split(x) for x in dense]
    # time: constant speed in the scaled space, the slowest robot setting the pace
    d = [0.0] + [checker.segment_length(dense[i], dense[i + 1]) for i in range(len(dense) - 1)]
    times = np.cumsum(d) / SPEED
    entries = []
    sols_prev = None
    per_robot: list[list[dict]] = [[] for _ in checker.moving]
    for k, x in enumerate(dense):
        sols = checker.solve_all(x, None if sols_prev is None else [s.x for s in sols_prev])
        for r, s in zip(checker.moving, sols, strict=True):
            checker.pose_robot(r.name, s.x)
        clearance = checker.world.clearance().distance
        for i, (r, s) in enumerate(zip(checker.moving, sols, strict=True)):
            m = r.robot.model
            per_robot[i].append({
                "t": float(times[k]),
                "x_op": [float(v) for v in parts[k][i]],
                "q": {v.name: float(s.x[v.index]) for v in m.variables},
                "sigma": {key: float(s.sigma[key]) for key in "NAB"},
                "clearance": float(clearance),
            })
        sols_prev = sols
    for i, r in enumerate(checker.moving):
        m = r.robot.model
        entries.append({
            "name": r.name, "model": r.model,
            "base_pose": r.T_world_base.tolist(), "scale": r.scale,
            "color": list(r.color),
            "operational": list(r.operational_labels),
            "variables": [{"name": v.name, "label": v.label, "kind": v.kind.value} for v in m.variables],
            "thresholds": dict(r.thresholds),
            "steps": per_robot[i],
        })
    return entries


def write_trajectory(outcome: PlanOutcome, path: str | Path) -> Path:
    """Write the outcome's trajectory atomically (only a re-validated one)."""
    if outcome.trajectory is None or not outcome.found:
        from .exceptions import PlannerError

        raise PlannerError("no validated trajectory to write")
    return write_json_atomic(path, outcome.trajectory)


def path_length(traj: dict) -> float:
    """Largest scaled operational path length over the robots of a trajectory."""
    return max(
        sum(math.dist(a["x_op"], b["x_op"]) for a, b in zip(r["steps"], r["steps"][1:], strict=False))
        for r in traj["robots"]
    )
