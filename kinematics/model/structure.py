"""What a model's variables and rows are, shared by the symbolic model and a geometry's bound model."""

from __future__ import annotations

import functools

import numpy as np

from ..description.topology import Mechanism, VariableKind
from .variables import Row, Variable


class ModelStructure:
    """Index sets, look-ups and scalings of a model with ``mechanism``, ``variables`` and ``rows``."""

    mechanism: Mechanism
    variables: tuple[Variable, ...]
    rows: tuple[Row, ...]

    def _indices(self, kind: VariableKind) -> tuple[int, ...]:
        return tuple(v.index for v in self.variables if v.kind is kind)

    @functools.cached_property
    def active(self) -> tuple[int, ...]:
        """Indices of q_a in X."""
        return self._indices(VariableKind.ACTIVE)

    @functools.cached_property
    def passive(self) -> tuple[int, ...]:
        """Indices of q_p in X (idle variables excluded)."""
        return self._indices(VariableKind.PASSIVE)

    @functools.cached_property
    def operational(self) -> tuple[int, ...]:
        """Indices of X_op in X."""
        return self._indices(VariableKind.OPERATIONAL)

    @functools.cached_property
    def idle(self) -> tuple[int, ...]:
        """Indices of variables that appear in no equation (of this geometry)."""
        return self._indices(VariableKind.IDLE)

    @property
    def n_variables(self) -> int:
        """dim X."""
        return len(self.variables)

    @property
    def n_equations(self) -> int:
        """Rows of F."""
        return len(self.rows)

    @functools.cached_property
    def _by_name(self) -> dict[str, Variable]:
        return {v.label: v for v in self.variables} | {v.name: v for v in self.variables}

    def variable(self, label_or_name: str) -> Variable:
        """Look a variable up by label ("leg1_p.z") or name ("x3")."""
        return self._by_name[label_or_name]

    @functools.cached_property
    def _length_rows(self) -> np.ndarray:
        return np.array([r.is_length for r in self.rows], dtype=bool)

    @functools.cached_property
    def _length_columns(self) -> np.ndarray:
        return np.array([v.is_length for v in self.variables], dtype=bool)

    def row_scale(self, length: float) -> np.ndarray:
        """Diagonal of the row scaling making E_k dimensionless: 1/L on length rows, (n_eq,)."""
        return np.where(self._length_rows, 1.0 / length, 1.0)

    def column_scale(self, length: float) -> np.ndarray:
        """Diagonal of the column scaling: L on length variables, 1 on angles, (n_x,)."""
        return np.where(self._length_columns, length, 1.0)

    def reference_vector(self) -> np.ndarray:
        """The mechanism's reference configuration as a vector X, (n_x,)."""
        x = np.zeros(self.n_variables)
        for label, value in self.mechanism.reference:
            x[self.variable(label).index] = value
        return x
