"""Why a search found no path: what it rejected and why, what blocked it most, and how close it came.

The counts come from the checker's :class:`~planner.validity.Rejections`, the closest
approach from OMPL's explored states (:class:`~planner.planning.search.Approach`), both
turned into each robot's operational coordinates (robot unit, the file's angle unit in
words) so that a user can act on them.
"""

from __future__ import annotations

import math

import numpy as np

from ..scene import SceneRobot
from ..validity import WORDS, Rejections
from .search import PlanResult


def search_diagnosis(rejections: Rejections, result: PlanResult | None, robots: list[SceneRobot],
                     scales: np.ndarray, checks: int, motion_checks: int, *, timed: bool = False) -> dict:
    """The diagnosis of a failed search, as a JSON-ready dict.

    Args:
        rejections: what the checker refused during the search.
        result: OMPL's result (its approach, its status), or None.
        robots: the robots searched, in the order of the search's coordinates.
        scales: per coordinate, the factor from OMPL's scaled coordinates to the robot's.
        checks, motion_checks: states and motions checked during the search.
        timed: the search's last coordinate is time (prioritized planning; OMPL's time is
            ``TIME_WEIGHT`` x t: its scale is the last entry of ``scales``).
    """
    counts = rejections.as_dict()
    rejected = sum(rejections.states.values())
    out = {
        "states_checked": checks,
        "states_rejected": rejected,
        "rejections": counts["states"],
        "motions_checked": motion_checks,
        "motions_rejected": counts["motions"],
        "blocking_pairs": counts["blocking_pairs"],
        "blocking_pairs_in_motions": counts["blocking_pairs_in_motions"],
        "examples": _examples(rejections, robots),
        "closest_to_goal": None,
        "trees_gap": None,
        "stopped": None if result is None else result.stats.ompl_status,
    }
    approach = None if result is None else result.approach
    if approach is not None:
        out["closest_to_goal"] = {"distance": approach.goal_distance,
                                  "robots": _per_robot(robots, approach.nearest * scales, timed)}
        if approach.tree_gap is not None:
            a, b = approach.tree_points
            out["trees_gap"] = {"distance": approach.tree_gap,
                                "start_tree": _per_robot(robots, a * scales, timed),
                                "goal_tree": _per_robot(robots, b * scales, timed)}
    return out


def _examples(rejections: Rejections, robots: list[SceneRobot]) -> dict:
    """Robot -> reason -> the first state rejected for it (operational coordinates)."""
    by_name = {r.name: r for r in robots}
    out: dict[str, dict] = {}
    for (name, reason), x in rejections.examples.items():
        if name in by_name:
            out.setdefault(name, {})[reason] = _named(by_name[name], x)
    return out


def _named(sr: SceneRobot, x_op: np.ndarray) -> dict[str, float]:
    return {label: float(v) for label, v in zip(sr.operational_labels, x_op, strict=True)}


def _per_robot(robots: list[SceneRobot], x: np.ndarray, timed: bool) -> dict:
    """Per robot: the state (operational coordinates), its goal, and how far it is from it."""
    out = {}
    offset = 0
    for sr in robots:
        n = len(sr.operational_labels)
        part = x[offset:offset + n]
        offset += n
        goal = np.array([sr.task.goal[label] for label in sr.operational_labels]) if sr.task else part
        m = sr.robot.model
        is_length = np.array([m.variables[i].is_length for i in m.operational])
        entry = {"state": _named(sr, part), "goal": _named(sr, goal),
                 "length_to_goal": float(np.linalg.norm((part - goal)[is_length])),
                 "angle_to_goal": float(np.max(np.abs((part - goal)[~is_length]), initial=0.0))}
        out[sr.name] = entry
    if timed:
        out["t"] = float(x[-1])
    return out


def describe(diagnosis: dict, robots: list[SceneRobot], *, top: int = 5) -> list[str]:
    """The diagnosis for people: one line per fact, the largest counts first."""
    d = diagnosis
    lines = []
    checked, rejected = d["states_checked"], d["states_rejected"]
    lines.append(f"the search checked {checked} states and rejected {rejected}"
                 + (f" ({100 * rejected / checked:.0f} %)" if checked else "") + ":")
    for robot, reasons in d["rejections"].items():
        for reason, n in list(reasons.items())[:top]:
            lines.append(f"    {robot:<12} {n:>8}  {WORDS.get(reason, reason)}")
    if d["blocking_pairs"]:
        lines.append("  most frequent blocking pairs (states):")
        lines += [f"    {p['pair'][0]} - {p['pair'][1]}: {p['states']}" for p in d["blocking_pairs"][:top]]
    motions = d["motions_rejected"]
    if d["motions_checked"]:
        lines.append(f"  motions between valid states: {d['motions_checked']} checked, {sum(motions.values())} "
                     f"rejected" + (": " + ", ".join(f"{WORDS.get(k, k)} {n}" for k, n in motions.items())
                                    if motions else ""))
    if d["blocking_pairs_in_motions"]:
        lines.append("  most frequent blocking pairs (motions): " + ", ".join(
            f"{p['pair'][0]} - {p['pair'][1]} ({p['motions']})" for p in d["blocking_pairs_in_motions"][:3]))
    units = {sr.name: sr.robot.mechanism.length_unit for sr in robots}
    closest = d["closest_to_goal"]
    if closest is not None:
        lines.append("  closest approach to the goal:")
        lines += [f"    {name}: {_where(e, units[name])}" for name, e in closest["robots"].items() if name in units]
    gap = d["trees_gap"]
    if gap is not None:
        lines.append(f"  the start and goal trees came within {gap['distance']:.3g} (scaled) of each other, at:")
        lines += [f"    {name}: {_coords(e['state'])} (start tree) / {_coords(gap['goal_tree'][name]['state'])} "
                  f"(goal tree)" for name, e in gap["start_tree"].items() if name in units]
    return lines


def _coords(values: dict[str, float]) -> str:
    return ", ".join(f"{label.rsplit('.', 1)[-1]} = {_value(label, v)}" for label, v in values.items())


def _value(label: str, v: float) -> str:
    angle = label.rsplit(".", 1)[-1] in ("rx", "ry", "rz")
    return f"{math.degrees(v):.3g} deg" if angle else f"{v:.4g}"


def _where(entry: dict, unit: str) -> str:
    text = f"{_coords(entry['state'])}; goal {_coords(entry['goal'])}: {entry['length_to_goal']:.3g} {unit} away"
    if entry["angle_to_goal"] > 0:
        text += f", {math.degrees(entry['angle_to_goal']):.3g} deg off"
    return text
