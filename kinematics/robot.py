"""A robot: its mechanism, symbolic model and analysis, in one object."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from .analysis.mobility import ModelAnalysis, analyze
from .analysis.singularity import SingularityReport, singularity_report
from .description.library import load_mechanism
from .description.topology import Mechanism
from .model.symbolic import SymbolicModel


class Robot:
    """A mechanism with its symbolic model; the analysis is computed on first use.

    Example::

        robot = Robot.load("3sps-paper")
        robot.analysis.mobility          # 9
        robot.singularity_report(robot.analysis.x).describe()
    """

    def __init__(self, mechanism: Mechanism) -> None:
        self.mechanism = mechanism
        self.model = SymbolicModel(mechanism)

    @classmethod
    def load(cls, name_or_path: str | Path) -> Robot:
        """A library robot by name, or a robot file by path."""
        return cls(load_mechanism(name_or_path))

    @property
    def name(self) -> str:
        """The robot's name."""
        return self.mechanism.name

    @functools.cached_property
    def analysis(self) -> ModelAnalysis:
        """Mobility and checks at the assembled reference configuration."""
        return analyze(self.model)

    def singularity_report(
        self, x: np.ndarray, thresholds: dict[str, float] | None = None, method: str = "svd"
    ) -> SingularityReport:
        """N, A, B measures at an assembled configuration ``x`` (n_x,)."""
        a = self.analysis
        return singularity_report(
            self.model,
            np.asarray(x, dtype=float),
            expected_ranks=a.expected_ranks,
            n_redundant=a.n_equations - a.rank_Ek,
            thresholds=thresholds,
            method=method,
        )

    @functools.cached_property
    def kernels(self):
        """Compiled numeric kernels (:mod:`kinematics.kernels`), from the disk cache when possible."""
        from .kernels.runtime import load_kernels

        return load_kernels(self.model, lambda: self.analysis)

    def inverse_kinematics(self, x_op, guess=None, **options):
        """Joint values placing the platform at ``x_op`` (:func:`kinematics.motion.solvers.inverse_kinematics`)."""
        from .motion.solvers import inverse_kinematics

        return inverse_kinematics(self, x_op, guess, **options)

    def forward_kinematics(self, q_a, guess=None, **options):
        """Platform pose for actuator values ``q_a`` (:func:`kinematics.motion.solvers.forward_kinematics`)."""
        from .motion.solvers import forward_kinematics

        return forward_kinematics(self, q_a, guess, **options)
