"""Tests of the symbolic model: the paper's 3-SPS and its eq. (14)."""

import numpy as np
import pytest
import sympy as sp

from kinematics import Robot, VariableKind

x = sp.symbols("x0:18", real=True)
s, c = sp.sin, sp.cos
PAPER_EQ14 = [
    x[3] * s(x[1]) - x[15],
    -x[3] * s(x[0]) * c(x[1]) - x[16],
    x[3] * c(x[0]) * c(x[1]) - x[17],
    x[7] * s(x[5]) - x[15],
    -x[7] * s(x[4]) * c(x[5]) + 50 - x[16],
    x[7] * c(x[4]) * c(x[5]) - x[17],
    x[11] * s(x[9]) + sp.Float("43.3") - x[15],
    -x[11] * s(x[8]) * c(x[9]) + 25 - x[16],
    x[11] * c(x[8]) * c(x[9]) - x[17],
]


@pytest.fixture(scope="module")
def sps():
    return Robot.load("3sps-paper")


def test_eq14_equation_by_equation(sps):
    """The generated F of 3sps-paper equals the paper's eq. (14) symbolically, row by row."""
    F = sps.model.F
    assert F.shape == (9, 1)
    for i, (ours, paper) in enumerate(zip(F, PAPER_EQ14, strict=True)):
        assert sp.expand(ours - paper) == 0, f"row {i}: {ours} != {paper}"


def test_variables_as_in_paper(sps):
    """X = (x0..x17) with actives x3, x7, x11, operational x15..x17 and idle x2, x6, x10, x12, x13, x14."""
    names = [v.name for v in sps.model.variables]
    assert names == [f"x{i}" for i in range(18)]
    kinds = {k: [v.name for v in sps.model.variables if v.kind is k] for k in VariableKind}
    assert kinds[VariableKind.ACTIVE] == ["x3", "x7", "x11"]
    assert kinds[VariableKind.OPERATIONAL] == ["x15", "x16", "x17"]
    assert kinds[VariableKind.IDLE] == ["x2", "x6", "x10", "x12", "x13", "x14"]
    assert kinds[VariableKind.PASSIVE] == ["x0", "x1", "x4", "x5", "x8", "x9"]


def test_blocks_are_columns_of_Ek(sps):
    """M, N, K are the active, passive and operational columns of E_k = dF/dX (eq. 9, 11)."""
    m = sps.model
    Ek = sp.Matrix(PAPER_EQ14).jacobian(x)
    assert sp.simplify(m.Ek - Ek) == sp.zeros(9, 18)
    assert m.M == Ek[:, [3, 7, 11]]
    assert m.N == Ek[:, [0, 1, 4, 5, 8, 9]]
    assert m.K == Ek[:, [15, 16, 17]]


def test_equation_strings_parse_back(sps):
    """The printed equations sympify back to the same expressions over x0..x17."""
    names = {f"x{i}": x[i] for i in range(18)}
    for text, eq in zip(sps.model.equation_strings(), PAPER_EQ14, strict=True):
        assert sp.expand(sp.sympify(text, locals=names) - eq) == 0


def test_numeric_jacobian_matches_finite_differences(sps):
    """The numeric E_k equals central finite differences of F at seeded random states (tol 1e-6)."""
    rng = np.random.default_rng(3)
    f, jac = sps.model.f_numeric, sps.model.jacobian_numeric
    for _ in range(5):
        x0 = rng.uniform(-1, 1, 18) * 10
        h = 1e-6
        fd = np.column_stack([(f(x0 + h * e) - f(x0 - h * e)) / (2 * h) for e in np.eye(18)])
        np.testing.assert_allclose(jac(x0), fd, atol=1e-6 * 50)


def test_mobility_of_the_paper_robot(sps):
    """The 3-SPS has m = 18 - 9 = 9 with 6 idle variables, so effective mobility 3, M and K full rank."""
    a = sps.analysis
    assert (a.rank_Ek, a.mobility, a.effective_mobility) == (9, 9, 3)
    assert a.M_full_rank and a.K_full_rank
    assert a.redundant_equations == ()
    assert np.max(np.abs(sps.model.f_numeric(a.x))) < 1e-10


def test_latex_has_every_row(sps):
    """The LaTeX output has one row per equation and the paper's constants."""
    tex = sps.model.latex()
    assert tex.count(r"\\") == 8 and "43.3" in tex and "50" in tex
