"""The entries of X and the rows of F as data: names, roles and units, without sympy."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..description.topology import LENGTH_COMPONENTS, MobileLink, SerialLink, VariableKind

if TYPE_CHECKING:
    import sympy as sp


@dataclass(frozen=True)
class Variable:
    """One entry of X."""

    index: int
    """Position in X."""
    name: str
    """Paper-style symbol name: x0, x1, ..."""
    label: str
    """"link.component", e.g. "leg1_s.rx"."""
    link: str
    """Link the variable belongs to."""
    component: str
    """rx, ry, rz (angles [rad]) or x, y, z (lengths)."""
    kind: VariableKind
    """Active, passive, operational or idle."""

    @property
    def is_length(self) -> bool:
        """True for translations (length unit), False for angles (rad)."""
        return self.component in LENGTH_COMPONENTS


@dataclass(frozen=True)
class Row:
    """What one row of F stands for, without its expression."""

    index: int
    """Position in F."""
    constraint: str
    """Label of the constraint that produced it."""
    component: str
    """Which component of the constraint (x, y, z; rx, ry, rz for orientations)."""
    is_length: bool
    """True when the equation is a distance (length unit), False when dimensionless."""


@dataclass(frozen=True)
class Equation:
    """One row of F."""

    index: int
    """Position in F."""
    expr: sp.Expr
    """Left-hand side of ``expr = 0``."""
    constraint: str
    """Label of the constraint that produced it."""
    component: str
    """Which component of the constraint (x, y, z; rx, ry, rz for orientations)."""
    is_length: bool
    """True when the equation is a distance (length unit), False when dimensionless."""

    @property
    def row(self) -> Row:
        """The row without its expression."""
        return Row(self.index, self.constraint, self.component, self.is_length)


def variable_kind(mechanism, label: str, idle: bool) -> VariableKind:
    """Role of the variable ``label`` ("link.component"): active, operational, else idle or passive."""
    link_name, comp = label.rsplit(".", 1)
    link = mechanism.link(link_name)
    if isinstance(link, SerialLink) and comp in link.joint.active:
        return VariableKind.ACTIVE
    if isinstance(link, MobileLink) and comp in link.operational:
        return VariableKind.OPERATIONAL
    return VariableKind.IDLE if idle else VariableKind.PASSIVE


def make_variables(mechanism, idle: set[int]) -> tuple[Variable, ...]:
    """X of ``mechanism``: one :class:`Variable` per label, ``idle`` the indices appearing in no equation."""
    out = []
    for i, label in enumerate(mechanism.variable_labels()):
        link_name, comp = label.rsplit(".", 1)
        out.append(Variable(i, f"x{i}", label, link_name, comp, variable_kind(mechanism, label, i in idle)))
    return tuple(out)
