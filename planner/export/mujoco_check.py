"""An exported MJCF model loaded in MuJoCo, set from parakin's configurations and checked (the one module importing it).

What it measures: after ``mj_forward`` at parakin's joint values, the residuals of the
equality constraints (``efc_pos`` of the rows whose ``efc_type`` is an equality) and the
world pose of any link's body; then, with every position actuator holding its joint's
value, the residuals along a simulated stretch of time (MuJoCo's equalities are soft: the
loop stays closed to within what the solver's stiffness allows, not exactly).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .files import ExportError
from .mjcf import MjcfModel

__all__ = ["HoldReport", "LoadedModel"]


@dataclass(frozen=True)
class HoldReport:
    """What happened while the actuators held their joints."""

    seconds: float
    """Simulated time [s]."""
    steps: int
    """Simulation steps taken."""
    max_residual: float
    """Largest |equality residual| seen at any step [length unit]."""
    final_residual: float
    """Largest |equality residual| at the end [length unit]."""


class LoadedModel:
    """An :class:`MjcfModel` compiled by MuJoCo, with its data."""

    def __init__(self, model: MjcfModel) -> None:
        try:
            self.m = mujoco.MjModel.from_xml_string(model.xml, assets=dict(model.meshes))
        except ValueError as e:
            raise ExportError(f"MuJoCo refused the exported model: {e}") from e
        self.d = mujoco.MjData(self.m)
        self.model = model
        self.qpos_address = {j.name: int(self.m.joint(j.name).qposadr[0]) for j in model.joints}

    def set_configuration(self, x_by_robot: dict[str, np.ndarray]) -> None:
        """qpos from parakin's configurations (robots not given at qpos0), zero velocity, then ``mj_forward``."""
        for name, values in self.model.qpos(x_by_robot).items():
            a = self.qpos_address[name]
            self.d.qpos[a:a + len(values)] = values
        self.d.qvel[:] = 0.0
        for k, (_, joint) in enumerate(self.model.actuators):
            self.d.ctrl[k] = self.d.qpos[self.qpos_address[joint]]
        mujoco.mj_forward(self.m, self.d)

    def configuration(self, robot: str) -> np.ndarray:
        """parakin's X of ``robot`` read back from MuJoCo's qpos."""
        qpos = {}
        for j in self.model.joints:
            a = self.qpos_address[j.name]
            qpos[j.name] = self.d.qpos[a:a + (4 if j.type == "ball" else 1)].copy()
        return self.model.configuration(robot, qpos)

    def equality_residuals(self) -> np.ndarray:
        """Residuals of every equality-constraint row at the current state [length unit, or rad-like for welds]."""
        rows = self.d.efc_type[: self.d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        return self.d.efc_pos[: self.d.nefc][rows].copy()

    def body_pose(self, robot: str, link: str) -> np.ndarray:
        """World pose of a link's body, (4, 4) [scene or robot unit]."""
        body = self.m.body(self.model.bodies[(robot, link)]).id
        T = np.eye(4)
        T[:3, :3] = self.d.xmat[body].reshape(3, 3)
        T[:3, 3] = self.d.xpos[body]
        return T

    def hold(self, seconds: float) -> HoldReport:
        """Simulate ``seconds`` from the current state with the actuators holding their current controls."""
        steps = int(round(seconds / self.m.opt.timestep))
        worst = 0.0
        for _ in range(steps):
            mujoco.mj_step(self.m, self.d)
            r = self.equality_residuals()
            worst = max(worst, float(np.max(np.abs(r))) if r.size else 0.0)
        mujoco.mj_forward(self.m, self.d)
        r = self.equality_residuals()
        final = float(np.max(np.abs(r))) if r.size else 0.0
        return HoldReport(steps * self.m.opt.timestep, steps, worst, final)
