"""Geometry as data: one parametric model per topology, geometries bound at run time, re-analysed each time."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from geometries import CASES, case_id, robot_at

from kinematics import (
    AssemblyError,
    KinematicsError,
    MechanismBuilder,
    Robot,
    RobotDefinitionError,
    euler_xyz_to_matrix,
    library_path,
    load_mechanism,
)
from kinematics import kernels as kn


@pytest.mark.parametrize(("name", "params"), CASES, ids=[case_id(*c) for c in CASES])
def test_bound_model_agrees_with_its_symbolic_view(name, params):
    """Per geometry, the bound model's rows, variable roles, dropped rows and sparsity are the symbolic model's."""
    m = robot_at(name, params).model
    view = m.view
    assert [(r.constraint, r.component, r.is_length) for r in m.rows] == \
        [(e.constraint, e.component, e.is_length) for e in view.equations]
    assert [(v.label, v.kind) for v in m.variables] == [(v.label, v.kind) for v in view.variables]
    assert m.trivial_equations == view.trivial_equations
    assert m.pattern == view.pattern


def test_numbers_names_and_radii_do_not_change_the_kernel_key():
    """Two mechanisms differing in numbers, link names or collision radii have one topology and one key."""
    base = load_mechanism("3sps-paper")
    other = load_mechanism("3sps-paper", {"side": 61.0, "hx": 40.0, "stroke_max": 70.0, "leg_radius": 3.0})
    def x(name: str) -> str:
        return name if name == "base" else f"{name}_x"

    renamed = dataclasses.replace(
        base, name="renamed",
        links=tuple(dataclasses.replace(ln, name=x(ln.name), **({"father": x(ln.father)} if hasattr(ln, "father")
                                                                  else {})) for ln in base.links),
        constraints=tuple(dataclasses.replace(c, first=x(c.first), second=x(c.second)) for c in base.constraints),
        reference=tuple((f"{x(lab.split('.')[0])}.{lab.split('.')[1]}", v) for lab, v in base.reference))
    assert other.geometry_vector().tolist() != base.geometry_vector().tolist()
    assert base.topology() == other.topology() == renamed.topology()
    assert kn.cache_key(base) == kn.cache_key(other) == kn.cache_key(renamed)
    turned = MechanismBuilder("t", length_unit="m")
    turned.serial("a", father="base", joint="R", active=True, rotation=(0.0, 0.0, 0.0))
    turned.mobile("p", variables=("rz",), operational=("rz",))
    turned.coincide("a", "p")
    plain = MechanismBuilder("t", length_unit="m")
    plain.serial("a", father="base", joint="R", active=True)
    plain.mobile("p", variables=("rz",), operational=("rz",))
    plain.coincide("a", "p")
    # a rotation written (even a zero one) is geometry; one not written is held by the topology
    assert kn.cache_key(turned.build()) != kn.cache_key(plain.build())


def test_reparametrized_robot_shares_the_kernels_and_is_analysed_afresh():
    """with_parameters keeps the topology's compiled code, recomputes the analysis and leaves the original robot."""
    robot = Robot.load("6ups").ready()
    wider = robot.with_parameters(platform_radius=0.34, home_height=0.65)
    assert wider.kernels.key == robot.kernels.key
    assert wider.kernels.gi[kn.layout.G_FJ] == robot.kernels.gi[kn.layout.G_FJ]
    assert "analysis" in wider.__dict__ and "kernels" in wider.__dict__
    assert not np.allclose(wider.analysis.x, robot.analysis.x)
    assert wider.model.reference_vector()[wider.model.variable("platform.z").index] == 0.65
    assert robot.parameters["platform_radius"] == 0.3 and wider.parameters["platform_radius"] == 0.34
    fresh = Robot.load("6ups", parameters={"platform_radius": 0.34, "home_height": 0.65})
    np.testing.assert_array_equal(fresh.analysis.x, wider.analysis.x)
    np.testing.assert_array_equal(fresh.kernels.gf, wider.kernels.gf)
    x_op = wider.analysis.x[list(wider.model.operational)] + 0.01
    a, b = fresh.inverse_kinematics(x_op), wider.inverse_kinematics(x_op)
    np.testing.assert_array_equal(a.x, b.x)


def test_unknown_parameter_is_an_error_listing_the_known_ones():
    """A parameter name the robot file does not define is refused, naming it and every defined one."""
    with pytest.raises(RobotDefinitionError, match=r"unknown parameter 'sid' .* known parameters: side, hx, hy"):
        Robot.load("3sps-paper", parameters={"sid": 52.0})
    with pytest.raises(RobotDefinitionError, match=r"unknown parameter 'sidee'"):
        Robot.load("3sps-paper").with_parameters(sidee=52.0)
    with pytest.raises(RobotDefinitionError, match=r"parameters.side: expected a finite number, got nan"):
        Robot.load("3sps-paper", parameters={"side": math.nan})


def test_geometry_that_cannot_assemble_is_the_assembly_error_and_nothing_half_built():
    """Legs too short for the reference fail with the assembly error naming the robot; the robot asked is intact."""
    robot = Robot.load("3sps-paper").ready()
    with pytest.raises(AssemblyError, match=r"cannot assemble robot '3sps-paper'.*max\|F\| = "):
        robot.with_parameters(side=400.0, hx=300.0)
    assert robot.analysis.mobility == 9 and robot.parameters["side"] == 50.0


def test_robot_built_in_python_has_no_parameters_to_change():
    """with_parameters on a robot that was not read from a file says so and how to proceed."""
    robot = Robot(load_mechanism(library_path("3sps-paper")))
    with pytest.raises(KinematicsError, match=r"not read from a robot file.*Robot\(mechanism\)"):
        robot.with_parameters(side=51.0)


# -- a Bennett loop: mobile only when its condition holds ----------------------------------

BENNETT = """
name = "bennett"
length_unit = "m"
angle_unit = "deg"
[parameters]
a = 0.2
b = 0.34641016151377546
alpha = 30.0
beta = 60.0
t1 = 60.0
t2 = 0.0
t3 = -60.0
px = 0.0
py = 0.0
pz = 0.0
ux = 0.0
uy = 0.0
uz = 1.0
[[links]]
name = "link1"
father = "base"
joint = "R"
active = true
[[links]]
name = "link2"
father = "link1"
joint = "R"
offset = ["a", 0, 0]
rotation = ["alpha", 0, 0]
[[links]]
name = "link3"
father = "link2"
joint = "R"
offset = ["b", 0, 0]
rotation = ["beta", 0, 0]
[[constraints]]
type = "point"
between = ["link3", "base"]
a = ["a", 0, 0]
b = ["px", "py", "pz"]
[[constraints]]
type = "parallel"
between = ["link3", "base"]
a = [0, "-sin(alpha*deg)", "cos(alpha*deg)"]
b = ["ux", "uy", "uz"]
[reference]
"link1.rz" = "t1"
"link2.rz" = "t2"
"link3.rz" = "t3"
"""


def _closing(a: float, b: float, alpha: float, beta: float, t: tuple[float, float, float]) -> dict[str, float]:
    """Parameters of the fourth joint (point and axis in the base) that close the loop at joint angles t [deg]."""
    def T(rot, off):
        M = np.eye(4)
        M[:3, :3] = euler_xyz_to_matrix(*np.radians(rot))
        M[:3, 3] = off
        return M
    rz = [T((0, 0, ti), (0, 0, 0)) for ti in t]
    T3 = rz[0] @ T((alpha, 0, 0), (a, 0, 0)) @ rz[1] @ T((beta, 0, 0), (b, 0, 0)) @ rz[2]
    p = T3 @ [a, 0, 0, 1]
    u = T3[:3, :3] @ [0, -math.sin(math.radians(alpha)), math.cos(math.radians(alpha))]
    return {"px": p[0], "py": p[1], "pz": p[2], "ux": u[0], "uy": u[1], "uz": u[2],
            "t1": t[0], "t2": t[1], "t3": t[2]}


def _bennett_angles(alpha: float, beta: float, t1: float) -> tuple[float, float, float]:
    """Joint angles [deg] of the closed Bennett loop at crank angle t1: tan(t1/2) tan(t2/2) = k."""
    al, be = math.radians(alpha), math.radians(beta)
    k = math.sin((be + al) / 2) / math.sin((be - al) / 2)
    return t1, math.degrees(2 * math.atan(k / math.tan(math.radians(t1) / 2))), -t1


def test_bennett_loop_loses_its_mobility_when_its_condition_is_broken(tmp_path: Path):
    """A Bennett 4R (sin a / a = sin b / b) has mobility 1; changing b, the loop still closed, leaves it rigid (0)."""
    path = tmp_path / "bennett.toml"
    path.write_text(BENNETT, encoding="utf-8")
    a, alpha, beta = 0.2, 30.0, 60.0
    b = a * math.sin(math.radians(beta)) / math.sin(math.radians(alpha))
    t = _bennett_angles(alpha, beta, 60.0)
    bennett = Robot.load(path, parameters={"b": b, **_closing(a, b, alpha, beta, t)})
    assert (bennett.analysis.mobility, bennett.analysis.degree_of_overconstraint) == (1, 4)
    broken = bennett.with_parameters(b=0.3, **_closing(a, 0.3, alpha, beta, t))
    assert broken.analysis.residual < 1e-12 and broken.kernels.key == bennett.kernels.key
    assert (broken.analysis.mobility, broken.analysis.degree_of_overconstraint) == (0, 3)
    assert bennett.analysis.mobility == 1
    again = broken.with_parameters(b=b, **_closing(a, b, alpha, beta, t))
    assert again.analysis.mobility == 1
