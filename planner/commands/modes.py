"""List every assembly mode (at given actuators) or working mode (at a given platform pose) of a robot.

With --actuators "v1,v2,..." the forward kinematics' solutions (the assembly modes), with
--platform "x,y,..." the inverse kinematics' (the working modes: the legs' branches); values
in the robot's units and the order `parakin inspect` prints, angles in degrees unless
--radians. Solutions are found from many seeded starting configurations (Newton, then
deduplication): a seed method can miss one. Each has a signature (signs of det A, det B and
of each leg block, then a label telling apart the solutions that share every sign, as on a
cuspidal 3-RPR) and its singularity measures; the robot's own mode is the one reached from
the reference by continuation along the straight path without meeting a singularity
(path-dependent on a cuspidal robot). --json prints
{"modes": [{"x": {...}, "signature": [...], "is_reference_mode": bool, "sigma": {...}}, ...]}.
"""

from __future__ import annotations

import argparse
import json
import math

from kinematics import Robot

from ..exceptions import PlannerError
from ..scene import resolve_model
from .move import parse_waypoints


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``parakin modes``."""
    p.add_argument("robot", metavar="NAME_OR_FILE", help="library name or robot file")
    at = p.add_mutually_exclusive_group(required=True)
    at.add_argument("--actuators", metavar="VALUES", help='actuator values "v1,v2,..." (assembly modes)')
    at.add_argument("--platform", metavar="VALUES", help='operational values "x,y,..." (working modes)')
    p.add_argument("--radians", action="store_true", help="angles are in radians")
    p.add_argument("--seeds", type=int, default=200, metavar="N", help="starting configurations (default 200)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random starting configurations")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    """Run ``parakin modes``; exit status 0 when at least one mode was found, 1 when none."""
    if args.seeds < 1:
        raise PlannerError(f"--seeds must be >= 1, got {args.seeds}")
    robot = Robot.load(resolve_model(args.robot))
    m = robot.model
    idx = m.active if args.actuators is not None else m.operational
    variables = [m.variables[i] for i in idx]
    scale = [1.0 if (v.is_length or args.radians) else math.pi / 180.0 for v in variables]
    text = args.actuators if args.actuators is not None else args.platform
    values = parse_waypoints(text, [v.label for v in variables], scale)
    if len(values) != 1:
        raise PlannerError(f"give one set of values, got {len(values)} (separated by ';') in {text!r}")
    find = robot.assembly_modes if args.actuators is not None else robot.working_modes
    found = find(values[0], seeds=args.seeds, seed=args.seed)
    if args.json:
        print(json.dumps(found.to_dict(), indent=2))
    else:
        print(_text(robot, found))
    return 0 if found.modes else 1


def _value(v, x: float) -> str:
    return f"{v.label} = {x:.6g}" if v.is_length else f"{v.label} = {math.degrees(x):.6g} deg"


def _text(robot: Robot, found) -> str:
    m = robot.model
    kind = "assembly modes (forward kinematics)" if found.kind == "assembly" else "working modes (inverse kinematics)"
    shown = m.operational if found.kind == "assembly" else m.active
    target = ", ".join(_value(m.variable(label), x) for label, x in found.target.items())
    lines = [f"robot {robot.name}: {len(found.modes)} {kind} at {target} (lengths in "
             f"{robot.mechanism.length_unit})",
             f"  found by {found.method}",
             f"  signature: {', '.join(found.signature_labels)}"]
    for i, mode in enumerate(found.modes):
        flags = [flag for flag, on in (("ROBOT'S MODE", mode.is_reference_mode),
                                       ("outside joint limits", not mode.limits_ok)) if on]
        signs = ", ".join(f"{s:+d}" for s in mode.signature[:-1])
        lines.append(f"  {i + 1}. signature [{signs}, {mode.label}]{'  ' + '; '.join(flags) if flags else ''}")
        lines.append(f"     {', '.join(_value(m.variables[j], mode.x[j]) for j in shown)}")
        lines.append(f"     sigma_N = {mode.sigma['N']:.4g}, sigma_A = {mode.sigma['A']:.4g}, "
                     f"sigma_B = {mode.sigma['B']:.4g}; distance from the reference {mode.distance:.4g} (scaled)")
    if found.reference_mode is None:
        lines.append(f"  no solution is the robot's mode: from the reference along the straight path, "
                     f"{found.reference_path.message}")
    lines.append("  (the robot's mode is reached from the reference by continuation along the straight path "
                 "without meeting a singularity; on a cuspidal robot this depends on the path)")
    return "\n".join(lines)
