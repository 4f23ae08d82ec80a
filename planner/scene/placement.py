"""Where a scene robot sits: its base plate, and the configuration it keeps while others move."""

from __future__ import annotations

import numpy as np

from kinematics import SerialLink, solve_closure

from ..exceptions import PlannerError
from .model import SceneRobot


def base_disc(r: SceneRobot) -> tuple[np.ndarray, float]:
    """Centre of the robot's base plate (robot units, base frame) and its radius (scene units).

    The plate is centred on the base joints' centroid and reaches past the farthest
    joint by two link radii.
    """
    mech = r.robot.mechanism
    pts = np.array([ln.placement.translation for ln in mech.links
                    if getattr(ln, "father", None) == mech.base] or [(0.0, 0.0, 0.0)])
    centre = pts.mean(axis=0)
    centre[2] = 0.0
    far = float(np.max(np.linalg.norm((pts - centre)[:, :2], axis=1)))
    return centre, (far + 2 * default_link_radius(r)) * r.scale


def default_link_radius(r: SceneRobot) -> float:
    """Radius of the links that give none [robot unit]: the scene's, else the robot file's first leg's, else 3 % of L.

    Only serial links (legs) count: a mobile link's ``radius`` is the radius of its own
    plate and never the default of the legs.
    """
    mech = r.robot.mechanism
    legs = (ln.geometry.radius for ln in mech.links if isinstance(ln, SerialLink) and ln.geometry.radius)
    return r.radius or next(legs, None) or 0.03 * mech.length_scale()


def rest_configuration(sr: SceneRobot) -> np.ndarray:
    """Where a robot that does not move stays: its task's start if it has one, else its assembled reference."""
    x = sr.robot.analysis.x.copy()
    if sr.task is None:
        return x
    m = sr.robot.model
    x[list(m.operational)] = [sr.task.start[m.variables[i].label] for i in m.operational]
    res = solve_closure(m.f_numeric, m.jacobian_numeric, x, free=sorted(set(m.active) | set(m.passive)),
                        tol=1e-13, max_iter=100, scale=sr.robot.mechanism.length_scale())
    if not res.converged:
        raise PlannerError(f"robot {sr.name!r}: its task's start does not assemble (max|F| = {res.residual:.3g})")
    return res.x
