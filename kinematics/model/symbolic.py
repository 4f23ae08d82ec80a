"""Symbolic model of a mechanism: X, closure equations F(X) = 0, E_k and its M | N | K split.

Paper §2-4: transforms are built link by link (eq. 1-7), F stacks the constraint
equations (eq. 8), E_k = dF/dX (eq. 9) is split into active, passive and operational
columns (eq. 11). Variables appearing in no equation are *idle* and kept out of N.
"""

from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from ..description.topology import (
    ConstraintKind,
    JointKind,
    Mechanism,
    Placement,
    SerialLink,
    snap,
)
from ..rotations import sym_homogeneous, sym_rot
from .structure import ModelStructure
from .variables import Equation, Row, Variable, variable_kind

__all__ = ["Equation", "Row", "SymbolicModel", "Variable", "is_identically_zero", "joint_motion",
           "placement_matrix"]


def _num(v: float) -> sp.Expr:
    """A placement number as sympy: integers stay exact, round-off near integers removed."""
    v = snap(float(v))
    return sp.Integer(int(v)) if v == int(v) else sp.Float(v)


def placement_matrix(p: Placement) -> sp.Matrix:
    """A placement as an exact-where-possible sympy 4x4 matrix."""
    M = p.matrix()
    return sp.Matrix(4, 4, [_num(float(v)) for v in M.ravel()])


def joint_motion(kind: JointKind, q: list[sp.Symbol]) -> sp.Matrix:
    """The 4x4 motion of a joint of ``kind`` with variables ``q`` (R: Rz, P: Tz, U: Rx Ry, S: Rx Ry Rz)."""
    if kind is JointKind.R:
        return sym_homogeneous(sym_rot("z", q[0]))
    if kind is JointKind.P:
        return sym_homogeneous(sp.eye(3), sp.Matrix([0, 0, q[0]]))
    if kind is JointKind.U:
        return sym_homogeneous(sym_rot("x", q[0]) * sym_rot("y", q[1]))
    return sym_homogeneous(sym_rot("x", q[0]) * sym_rot("y", q[1]) * sym_rot("z", q[2]))


class SymbolicModel(ModelStructure):
    """The symbolic kinematic model of a :class:`Mechanism`.

    Attributes:
        mechanism: the mechanism.
        variables: X, one :class:`Variable` per entry, in declaration order.
        symbols: the sympy symbols x0, x1, ... of X.
        equations: the rows of F (identically zero rows are removed and listed in
            ``trivial_equations``).
        F: sympy column matrix, shape (n_eq, 1).
        Ek: dF/dX, shape (n_eq, n_x).
        M, N, K: the active, passive and operational columns of E_k.
    """

    def __init__(self, mechanism: Mechanism) -> None:
        self.mechanism = mechanism
        labels = mechanism.variable_labels()
        self.symbols: tuple[sp.Symbol, ...] = tuple(sp.Symbol(f"x{i}", real=True) for i in range(len(labels)))
        self._by_label = {label: s for label, s in zip(labels, self.symbols, strict=True)}
        self.transforms: dict[str, sp.Matrix] = {mechanism.base: sp.eye(4)}
        for link in mechanism.links:
            self._transform(link.name)
        self.equations, self.trivial_equations = self._build_equations()
        used = set().union(*(eq.expr.free_symbols for eq in self.equations)) if self.equations else set()
        self.variables = tuple(
            self._classify(i, label, used) for i, label in enumerate(labels)
        )
        self.F = sp.Matrix([eq.expr for eq in self.equations])
        self.Ek = self.F.jacobian(self.symbols) if self.equations else sp.zeros(0, len(labels))
        self.M = self.Ek[:, list(self.active)]
        self.N = self.Ek[:, list(self.passive)]
        self.K = self.Ek[:, list(self.operational)]

    @property
    def rows(self) -> tuple[Row, ...]:
        """The rows of F without their expressions."""
        return tuple(eq.row for eq in self.equations)

    @functools.cached_property
    def pattern(self) -> tuple[tuple[int, ...], ...]:
        """Per row of F, the columns of E_k that are not identically zero."""
        return tuple(tuple(j for j in range(self.n_variables) if self.Ek[i, j] != 0)
                     for i in range(self.n_equations))

    # -- numeric evaluation (plain lambdify; the compiled kernels are kinematics.kernels) --
    @functools.cached_property
    def f_numeric(self):
        """F as a numpy function of X, returning (n_eq,)."""
        fn = sp.lambdify([self.symbols], list(self.F), modules="numpy", cse=True)
        return lambda x: np.asarray(fn(x), dtype=float).reshape(-1)

    @functools.cached_property
    def jacobian_numeric(self):
        """E_k as a numpy function of X, returning (n_eq, n_x)."""
        n_eq, n_x = self.Ek.shape
        fn = sp.lambdify([self.symbols], self.Ek, modules="numpy", cse=True)
        return lambda x: np.asarray(fn(x), dtype=float).reshape(n_eq, n_x)

    @functools.cached_property
    def transforms_numeric(self):
        """Every link's ``T_base_link`` as a numpy function of X: dict name -> (4, 4)."""
        names = list(self.transforms)
        fn = sp.lambdify([self.symbols], [self.transforms[n] for n in names], modules="numpy", cse=True)
        return lambda x: {n: np.asarray(T, dtype=float) for n, T in zip(names, fn(x), strict=True)}

    # -- construction ------------------------------------------------------------------
    def _classify(self, index: int, label: str, used: set[sp.Symbol]) -> Variable:
        link_name, comp = label.rsplit(".", 1)
        kind = variable_kind(self.mechanism, label, self.symbols[index] not in used)
        return Variable(index, self.symbols[index].name, label, link_name, comp, kind)

    def _transform(self, name: str) -> sp.Matrix:
        if name in self.transforms:
            return self.transforms[name]
        link = self.mechanism.link(name)
        if isinstance(link, SerialLink):
            q = [self._by_label[f"{name}.{c}"] for c in link.joint.kind.components]
            T = self._transform(link.father)
            if not link.placement.is_identity:
                T = T * placement_matrix(link.placement)
            T = T * joint_motion(link.joint.kind, q)
        else:
            v = {c: self._by_label.get(f"{name}.{c}", sp.Integer(0)) for c in ("rx", "ry", "rz", "x", "y", "z")}
            R = sp.eye(3)
            for axis in ("x", "y", "z"):
                if f"{name}.r{axis}" in self._by_label:
                    R = R * sym_rot(axis, v[f"r{axis}"])
            T = sym_homogeneous(R, sp.Matrix([v["x"], v["y"], v["z"]]))
        self.transforms[name] = T
        return T

    def _build_equations(self) -> tuple[tuple[Equation, ...], tuple[tuple[str, str], ...]]:
        rows: list[tuple[sp.Expr, str, str, bool]] = []
        for c in self.mechanism.constraints:
            Ti, Tj = self.transforms[c.first], self.transforms[c.second]
            if c.kind is ConstraintKind.POINT:
                a = sp.Matrix([*map(_num, c.a), 1])
                b = sp.Matrix([*map(_num, c.b), 1])
                diff = Ti * a - Tj * b
                rows += [(diff[k], c.label, "xyz"[k], True) for k in range(3)]
            elif c.kind is ConstraintKind.PARALLEL:
                diff = Ti[:3, :3] * sp.Matrix(list(map(_num, c.a))) - Tj[:3, :3] * sp.Matrix(list(map(_num, c.b)))
                rows += [(diff[k], c.label, "xyz"[k], False) for k in range(3)]
            else:
                Tc = placement_matrix(c.placement)
                Ri, Rj, Rc = Ti[:3, :3], Tj[:3, :3], Tc[:3, :3]
                pos = Ri.T * (Tj[:3, 3] - Ti[:3, 3]) - Tc[:3, 3]
                rows += [(pos[k], c.label, "xyz"[k], True) for k in range(3)]
                # Orientation error: the vee of the skew part of Rc^T Ri^T Rj, which is the
                # rotation vector to first order (3 independent equations at E = I).
                E = Rc.T * Ri.T * Rj
                ori = [(E[2, 1] - E[1, 2]) / 2, (E[0, 2] - E[2, 0]) / 2, (E[1, 0] - E[0, 1]) / 2]
                rows += [(ori[k], c.label, ("rx", "ry", "rz")[k], False) for k in range(3)]
        kept: list[Equation] = []
        trivial: list[tuple[str, str]] = []
        for expr, label, comp, is_len in rows:
            if is_identically_zero(expr):
                trivial.append((label, comp))
            else:
                kept.append(Equation(len(kept), expr, label, comp, is_len))
        return tuple(kept), tuple(trivial)

    # -- display -----------------------------------------------------------------------
    def equation_strings(self) -> list[str]:
        """F's rows as strings that ``sympy.sympify`` parses back over x0, x1, ..."""
        return [sp.sstr(eq.expr) for eq in self.equations]

    def latex(self) -> str:
        """F(X) = 0 in LaTeX, as in the paper's eq. (14)."""
        body = r" \\ ".join(sp.latex(eq.expr) for eq in self.equations)
        return rf"F(\mathbf{{X}}) = \begin{{pmatrix}} {body} \end{{pmatrix}} = 0"


def is_identically_zero(expr: sp.Expr) -> bool:
    """True when ``expr`` is 0 for every X: literal zero, or zero at random points and simplifiable to 0."""
    if expr == 0:
        return True
    free = sorted(expr.free_symbols, key=lambda s: s.name)
    if not free:
        return bool(abs(float(expr)) < 1e-12)
    fn = sp.lambdify(free, expr, modules="math")
    rng = np.random.default_rng(0)
    for _ in range(3):
        if abs(fn(*rng.uniform(-2.0, 2.0, len(free)))) > 1e-9:
            return False
    return sp.simplify(expr) == 0
