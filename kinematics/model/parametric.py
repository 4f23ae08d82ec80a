"""The symbolic model of a topology: F(X, p) = 0 with the geometry p as symbols (paper eq. 8-9).

The same construction as :class:`~kinematics.model.symbolic.SymbolicModel` (transforms link
by link, eq. 1-7; one row per constraint component), but every number of the geometry is
a symbol ``p_k`` of the geometry vector (:meth:`Topology.parameter_slots`): a given
translation is 3 symbols, a given rotation the 9 entries of its matrix (so that no
trigonometry of parameters reaches compiled code), a given constraint vector 3 symbols.
A part the topology holds (not given) is zero, identity or the default vector. Rows that
vanish for every X and p are dropped; rows that vanish only for some geometries stay here
and are dropped per geometry (:class:`~kinematics.model.bound.BoundModel`).

Everything is indexed: links by their index (0 the base), constraints by position, so the
model, and the code generated from it, depend on the topology alone.
"""

from __future__ import annotations

import sympy as sp

from ..description.topology import (
    MOBILE_COMPONENTS,
    ConstraintKind,
    JointKind,
    Topology,
)
from ..rotations import sym_homogeneous, sym_rot
from .symbolic import joint_motion
from .table import ModelTable


def variable_count(link: tuple) -> int:
    """Entries of X of one link of a :class:`Topology` (its joint's components, or its variables)."""
    return len(JointKind(link[2]).components) if link[0] == "serial" else len(link[1])


class ParametricModel:
    """F(X, p), E_k = dF/dX and the link transforms of a :class:`Topology`, in sympy.

    Attributes:
        topology: the topology.
        symbols: x0, x1, ... (X).
        parameters: p0, p1, ... (the geometry vector).
        transforms: ``T_base_link`` per link index (0: the base), 4x4 sympy matrices.
        rows: per row of F, (expression, constraint index, component, is a length).
        F: (n_rows, 1); Ek: (n_rows, n_x).
        weld_traces: trace(Rc^T Ri^T Rj) of each link-coincidence constraint (3 when welded).
    """

    def __init__(self, topology: Topology) -> None:
        self.topology = topology
        counts = [variable_count(link) for link in topology.links]
        n_x = sum(counts)
        self.symbols = tuple(sp.Symbol(f"x{i}", real=True) for i in range(n_x))
        self.parameters = tuple(sp.Symbol(f"p{i}", real=True) for i in range(topology.n_parameters))
        starts = [sum(counts[:i]) for i in range(len(counts))]
        self._x_of = {i + 1: tuple(range(s, s + c)) for i, (s, c) in enumerate(zip(starts, counts, strict=True))}
        self._slots = {(s.owner, s.index, s.part): self.parameters[s.start:s.start + s.size]
                       for s in topology.parameter_slots()}
        self.transforms: dict[int, sp.Matrix] = {0: sp.eye(4)}
        self._derivatives: dict[int, dict[int, sp.Matrix]] = {0: {}}
        for i in range(len(topology.links)):
            self._transform(i + 1)
        rows, derivatives = self._rows()
        kept = [k for k, r in enumerate(rows) if r[0] != 0]
        self.rows = [rows[k] for k in kept]
        self.F = sp.Matrix([r[0] for r in self.rows]) if self.rows else sp.zeros(0, 1)
        self.Ek = sp.zeros(len(self.rows), n_x)
        for i, k in enumerate(kept):
            for j, d in derivatives[k].items():
                self.Ek[i, j] = d
        self.weld_traces = self._weld_traces()

    @property
    def n_variables(self) -> int:
        """dim X."""
        return len(self.symbols)

    def table(self) -> ModelTable:
        """The plain-data part of the model (:class:`ModelTable`)."""
        pattern = tuple(tuple(j for j in range(self.n_variables) if self.Ek[i, j] != 0)
                        for i in range(len(self.rows)))
        welds = tuple(j for j, c in enumerate(self.topology.constraints) if c[0] == ConstraintKind.LINK.value)
        return ModelTable(self.n_variables, len(self.parameters), len(self.topology.links) + 1,
                          tuple((c, comp, length) for _, c, comp, length in self.rows), pattern, welds)

    # -- construction ------------------------------------------------------------------
    def placement(self, owner: str, index: int) -> sp.Matrix:
        """The 4x4 placement of a serial link or a link constraint: its given parts as symbols."""
        T = sp.eye(4)
        t = self._slots.get((owner, index, "translation"))
        if t is not None:
            T[:3, 3] = sp.Matrix(t)
        R = self._slots.get((owner, index, "rotation"))
        if R is not None:
            T[:3, :3] = sp.Matrix(3, 3, R)
        return T

    def vector(self, index: int, part: str, default: tuple[int, int, int]) -> sp.Matrix:
        """Vector ``part`` ("a" or "b") of constraint ``index``: symbols when given, else ``default``."""
        v = self._slots.get(("constraint", index, part))
        return sp.Matrix(v if v is not None else default)

    def _transform(self, index: int) -> sp.Matrix:
        """T_base_link of link ``index`` and its derivatives by every variable it depends on.

        ``T = T_father P M(q)``: dT/dx_i is ``dT_father/dx_i P M`` for the father's variables
        and ``T_father P dM/dq_k`` for the joint's own (the product rule on matrices, which
        keeps the expressions as small as F itself, unlike a derivative of the expanded entries).
        """
        if index in self.transforms:
            return self.transforms[index]
        link = self.topology.links[index - 1]
        own = self._x_of[index]
        q = [self.symbols[i] for i in own]
        if link[0] == "serial":
            T_father = self._transform(link[1])
            P = self.placement("link", index - 1)
            M = joint_motion(JointKind(link[2]), q)
            PM = P * M
            T = T_father * PM
            d = {i: dT * PM for i, dT in self._derivatives[link[1]].items()}
            TP = T_father * P
            d |= {i: TP * M.diff(qi) for i, qi in zip(own, q, strict=True)}
        else:
            v = dict(zip(link[1], q, strict=True))
            R = sp.eye(3)
            for axis in ("x", "y", "z"):
                if f"r{axis}" in v:
                    R = R * sym_rot(axis, v[f"r{axis}"])
            T = sym_homogeneous(R, sp.Matrix([v.get(c, sp.Integer(0)) for c in MOBILE_COMPONENTS[3:]]))
            d = {i: T.diff(qi) for i, qi in zip(own, q, strict=True)}
        self.transforms[index] = T
        self._derivatives[index] = {i: dT for i, dT in d.items() if dT != sp.zeros(4, 4)}
        return T

    def _rows(self) -> tuple[list[tuple[sp.Expr, int, str, bool]], list[dict[int, sp.Expr]]]:
        """The rows of every constraint and, per row, its non-zero derivatives by the variables."""
        rows: list[tuple[sp.Expr, int, str, bool]] = []
        derivatives: list[dict[int, sp.Expr]] = []
        for j, (kind, first, second, _) in enumerate(self.topology.constraints):
            value, slopes, comps, lengths = self._constraint_rows(j, kind, first, second)
            for k in range(len(comps)):
                rows.append((value[k], j, comps[k], lengths[k]))
                derivatives.append({i: e for i, e in ((i, s[k]) for i, s in sorted(slopes.items())) if e != 0})
        return rows, derivatives

    def _constraint_rows(self, j: int, kind: str, first: int, second: int):
        """(values, {variable: slopes}, components, is a length) per row of constraint ``j`` (eq. 1-7)."""
        Ti, Tj = self.transforms[first], self.transforms[second]
        dTi, dTj = self._derivatives[first], self._derivatives[second]
        zero = sp.zeros(4, 4)
        variables = sorted(set(dTi) | set(dTj))
        if kind == ConstraintKind.POINT.value:
            a = sp.Matrix([*self.vector(j, "a", (0, 0, 0)), 1])
            b = sp.Matrix([*self.vector(j, "b", (0, 0, 0)), 1])
            slopes = {i: dTi.get(i, zero) * a - dTj.get(i, zero) * b for i in variables}
            return Ti * a - Tj * b, slopes, "xyz", (True,) * 3
        if kind == ConstraintKind.PARALLEL.value:
            a, b = self.vector(j, "a", (0, 0, 1)), self.vector(j, "b", (0, 0, 1))
            slopes = {i: dTi.get(i, zero)[:3, :3] * a - dTj.get(i, zero)[:3, :3] * b for i in variables}
            return Ti[:3, :3] * a - Tj[:3, :3] * b, slopes, "xyz", (False,) * 3
        Tc = self.placement("constraint", j)
        Ri, Rj, Rc = Ti[:3, :3], Tj[:3, :3], Tc[:3, :3]
        gap = Tj[:3, 3] - Ti[:3, 3]
        value = list(Ri.T * gap - Tc[:3, 3]) + self._vee(Rc.T * Ri.T * Rj)
        slopes = {}
        for i in variables:
            di, dj = dTi.get(i, zero), dTj.get(i, zero)
            dpos = di[:3, :3].T * gap + Ri.T * (dj[:3, 3] - di[:3, 3])
            slopes[i] = list(dpos) + self._vee(Rc.T * (di[:3, :3].T * Rj + Ri.T * dj[:3, :3]))
        return value, slopes, ("x", "y", "z", "rx", "ry", "rz"), (True,) * 3 + (False,) * 3

    @staticmethod
    def _vee(E: sp.Matrix) -> list[sp.Expr]:
        """The vee of the skew part of E: the rotation vector of E to first order."""
        return [(E[2, 1] - E[1, 2]) / 2, (E[0, 2] - E[2, 0]) / 2, (E[1, 0] - E[0, 1]) / 2]

    def _weld_traces(self) -> list[sp.Expr]:
        out = []
        for j, (kind, first, second, _) in enumerate(self.topology.constraints):
            if kind == ConstraintKind.LINK.value:
                Rc = self.placement("constraint", j)[:3, :3]
                E = Rc.T * self.transforms[first][:3, :3].T * self.transforms[second][:3, :3]
                out.append(E[0, 0] + E[1, 1] + E[2, 2])
        return out

