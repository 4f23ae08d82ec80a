"""Legs whose inverse kinematics has a closed form: U-P or S-P chains from the base to a known point.

A leg of a Gough-Stewart platform or of the paper's 3-SPS is a universal or spherical
joint on the base, a prismatic joint along its z axis, and a point constraint tying the
prismatic link's axis to a point of a link whose pose the operational coordinates fix
(the platform, or the base). With the platform given, such a leg has the closed form
``length = |v|``, ``Rx(rx) Ry(ry) e_z = v / length``, v the target point in the joint's
frame (DESIGN.md's Euler X-Y-Z convention). The shared solve starts the IK from it
(:func:`kinematics.kernels.routines.seed_legs`), keeping the guess's branch: the sign of
the length, the sign of cos ry, and every angle unwrapped next to the guess. Newton then
verifies it (one evaluation of F) and corrects whatever the closed form does not cover.

This module finds such legs in one geometry and packs them for the compiled seed. It is
pure numpy, run once per binding.
"""

from __future__ import annotations

import numpy as np

from ..description.topology import ConstraintKind, JointKind, MobileLink, SerialLink

LEG_INTS = 10
"""Columns of the int table: n_rot (2: U, 3: S), X indices of rx, ry, the length, then of the target
link's rx, ry, rz, x, y, z (-1: absent, or the target is the base)."""
LEG_FLOATS = 16
"""Columns of the float table: the joint frame's rotation (9, row-major) and origin (3) in the base frame,
the target point b in its link's frame (3), the length offset along the axis (1)."""
_STRAIGHT = 1e-12
"""Relative size below which a placement's off-axis part counts as zero."""


def leg_tables(model, operational: tuple[int, ...], idle: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The int (n_legs, LEG_INTS) and float (n_legs, LEG_FLOATS) tables of the closed-form legs of ``model``.

    A target link is known when each of its variables is operational or idle (in no equation,
    as the orientation of a platform that is only a point): its pose is then read from X.
    """
    mech = model.mechanism
    known = set(operational) | set(idle)
    ints, floats, seeded = [], [], set()
    for c in mech.constraints:
        if c.kind is not ConstraintKind.POINT:
            continue
        for leg_name, a, target_name, b in ((c.first, c.a, c.second, c.b), (c.second, c.b, c.first, c.a)):
            row = _leg_row(model, leg_name, a, target_name, b, known, set(operational))
            if row is not None and row[0][3] not in seeded:
                seeded.add(row[0][3])
                ints.append(row[0])
                floats.append(row[1])
                break
    return (np.array(ints, dtype=np.int64).reshape(-1, LEG_INTS),
            np.array(floats, dtype=np.float64).reshape(-1, LEG_FLOATS))


def _leg_row(model, leg_name: str, a, target_name: str, b, known: set[int], given: set[int]):
    """The two table rows of the leg ending at ``leg_name``'s point a, tied to ``target_name``'s point b, or None."""
    mech = model.mechanism
    if leg_name == mech.base:
        return None
    slider = mech.link(leg_name)
    if not isinstance(slider, SerialLink) or slider.joint.kind is not JointKind.P or slider.father == mech.base:
        return None
    joint = mech.link(slider.father)
    if not isinstance(joint, SerialLink) or joint.joint.kind not in (JointKind.U, JointKind.S) \
            or joint.father != mech.base:
        return None
    target = _target_columns(model, target_name, known)
    if target is None:
        return None
    t_slider = np.asarray(slider.placement.translation, dtype=float)
    scale = max(1.0, float(np.max(np.abs(t_slider))), float(np.max(np.abs(a))))
    if any(slider.placement.rotation) or max(abs(t_slider[0]), abs(t_slider[1]), abs(a[0]), abs(a[1])) > \
            _STRAIGHT * scale:
        return None  # the point is off the sliding axis: no closed form here
    var = {comp: model.variable(f"{joint.name}.{comp}").index for comp in joint.joint.kind.components}
    length = model.variable(f"{leg_name}.z").index
    if given & {var["rx"], var["ry"], length}:
        return None  # the leg's own variables are to be solved, not given
    W = joint.placement.matrix()
    ints = [len(var), var["rx"], var["ry"], length, *target]
    floats = [*W[:3, :3].ravel(), *W[:3, 3], *(float(v) for v in b), float(t_slider[2] + a[2])]
    return ints, floats


def _target_columns(model, name: str, known: set[int]) -> list[int] | None:
    """X indices of the target link's rx, ry, rz, x, y, z (-1 absent), when operational; None otherwise."""
    mech = model.mechanism
    if name == mech.base:
        return [-1] * 6
    link = mech.link(name)
    if not isinstance(link, MobileLink):
        return None
    columns = [model.variable(f"{name}.{comp}").index if comp in link.variables else -1
               for comp in ("rx", "ry", "rz", "x", "y", "z")]
    return columns if all(c in known for c in columns if c >= 0) else None
