"""Tests of `parakin inspect`."""

import json

import sympy as sp

from planner.commands.cli import main


def test_inspect_json_has_the_documented_keys(capsys):
    """`parakin inspect 3sps-paper --json` prints one object with variables, equations, mobility and checks."""
    assert main(["inspect", "3sps-paper", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("variables", "equations", "mobility", "effective_mobility", "rank_Ek",
                "redundant_equations", "M_full_rank", "K_full_rank"):
        assert key in out
    assert out["mobility"] == 9 and out["effective_mobility"] == 3 and out["rank_Ek"] == 9
    assert out["M_full_rank"] is True and out["K_full_rank"] is True
    kinds = {v["name"]: v["kind"] for v in out["variables"]}
    assert kinds["x3"] == "active" and kinds["x2"] == "idle" and kinds["x15"] == "operational"
    assert kinds["x0"] == "passive"
    names = {f"x{i}": sp.Symbol(f"x{i}", real=True) for i in range(18)}
    eq = [sp.sympify(e, locals=names) for e in out["equations"]]
    assert sp.expand(eq[4] - (-names["x7"] * sp.sin(names["x4"]) * sp.cos(names["x5"]) + 50 - names["x16"])) == 0


def test_inspect_text_shows_equations_and_mobility(capsys):
    """The text report prints the paper's equations and the mobility computation."""
    assert main(["inspect", "3sps-paper"]) == 0
    out = capsys.readouterr().out
    assert "-x15 + x3*sin(x1) = 0" in out
    assert "mobility m = dim X - rank E_k = 18 - 9 = 9" in out
    assert "effective mobility (without 6 idle variables) = 3" in out


def test_inspect_latex(capsys):
    """--latex prints F(X) = 0 as a LaTeX pmatrix."""
    assert main(["inspect", "3sps-paper", "--latex"]) == 0
    assert r"\begin{pmatrix}" in capsys.readouterr().out


def test_inspect_unknown_robot_is_a_clear_error(capsys):
    """An unknown robot name exits with status 2 and a one-line error listing the library (and the closest names)."""
    assert main(["inspect", "no-such-robot"]) == 2
    err = capsys.readouterr().err
    assert "unknown robot 'no-such-robot': library robots: 3rpr," in err and "Traceback" not in err
    assert main(["inspect", "6upz"]) == 2
    assert "did you mean '6ups'" in capsys.readouterr().err
