"""What joint and prioritized planning share: the request, the tasks as vectors, the spaces OMPL sees.

OMPL sees every length divided by its robot's characteristic length, so one unit of
distance is comparable for all robots and for rotations [rad].
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..scene import Scene, SceneRobot
from ..validity import SceneChecker
from .search import OPTIMIZING_PLANNERS
from .spaces import Coordinate, RobotSpace

SPEED = 0.25
"""Speed of the time parameterisation: characteristic lengths (or rad) per second."""
STEP = 0.02
"""Spacing of the trajectory's steps in the scaled operational space."""
MARGIN_PLANNER = "RRTstar"
"""The planner of the margin objective when neither the call nor the scene names an optimizing one."""


@dataclass(frozen=True)
class SearchRequest:
    """How to search a scene: the options of a planning call, the scene's ``[planning]`` defaults filled in."""

    planner: str
    """OMPL planner name."""
    time_limit: float
    """Search time limit [s] (per robot in prioritized mode)."""
    seed: int
    """Seed of OMPL's random generator."""
    simplify: bool
    """Shorten the path with OMPL's simplifier."""
    objective: str
    """"length", or "margin" (maximise the smallest singularity margin)."""
    progress: Callable[[str, float, int], None] | None = None
    """``progress(stage, elapsed_s, count)``, or None."""
    verbose: bool = False
    """Show OMPL's console output."""

    @classmethod
    def for_scene(cls, scene: Scene, *, planner: str | None = None, time_limit: float | None = None,
                  seed: int | None = None, simplify: bool | None = None, objective: str | None = None,
                  progress: Callable[[str, float, int], None] | None = None,
                  verbose: bool = False) -> SearchRequest:
        """The request with every option left None taken from ``scene.planning``.

        The margin objective needs an optimizing planner: when none is asked for and the
        scene's is not one, :data:`MARGIN_PLANNER` is used.
        """
        settings = scene.planning
        objective = objective or settings.objective
        chosen = planner or settings.planner
        if objective == "margin" and planner is None and chosen not in OPTIMIZING_PLANNERS:
            chosen = MARGIN_PLANNER  # the scene's planner ignores objectives: take one that optimizes
        return cls(
            planner=chosen,
            time_limit=settings.time if time_limit is None else time_limit,
            seed=settings.seed if seed is None else seed,
            simplify=settings.simplify if simplify is None else simplify,
            objective=objective,
            progress=progress,
            verbose=verbose,
        )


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


def scene_spaces(moving: list[SceneRobot]) -> tuple[list[RobotSpace], np.ndarray]:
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
            coords.append(Coordinate(name, lo / s, hi / s, "length" if s != 1.0 else "angle"))
            scales.append(s)
        rotation = "euler" if {"rx", "ry", "rz"} <= set(names) else None
        spaces.append(RobotSpace(sr.name, tuple(coords), rotation))
    return spaces, np.array(scales)
