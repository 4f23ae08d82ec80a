"""Three geometries of every library robot: its file's numbers and two others, by named parameters."""

from __future__ import annotations

import functools

from kinematics import Robot

VARIANTS: dict[str, tuple[dict[str, float], ...]] = {
    "3sps-paper": ({"side": 53.0, "hx": 45.0, "hy": 24.0}, {"side": 47.0, "hx": 41.0}),
    "3sps-paper-method2": ({"side": 53.0, "hx": 45.0, "hy": 24.0}, {"side": 47.0, "hx": 41.0}),
    "3rpr": ({"rb": 0.52, "rp": 0.14}, {"rb": 0.48, "phi2": 200.0}),
    "3rps": ({"base_radius": 0.31, "platform_radius": 0.14}, {"home_height": 0.42, "phi2": 200.0}),
    "3upu": ({"base_radius": 0.31, "platform_radius": 0.16}, {"phi2": 205.0}),
    "6ups": ({"base_radius": 0.52, "platform_radius": 0.28}, {"base_half_angle": 12.0, "platform_half_angle": 18.0}),
    "delta": ({"arm_length": 0.26, "bar_length": 0.58}, {"base_radius": 0.21, "platform_radius": 0.055, "phi2": 115.0}),
    "five-bar": ({"base_distance": 0.22, "proximal_length": 0.24}, {"distal_length": 0.31}),
    "serial-6r": ({"upper_arm": 0.4, "forearm": 0.41}, {"shoulder_height": 0.1, "wrist1_offset": 0.11}),
}
"""Per library robot, two parameter changes that keep it assembling from its file's reference."""

CASES = [(name, params) for name in sorted(VARIANTS) for params in ({}, *VARIANTS[name])]
"""(robot, parameters) for every library robot at three geometries."""


def case_id(name: str, params: dict[str, float]) -> str:
    """A test id: the robot and its changed parameters."""
    return name + "".join(f"-{k}={v:g}" for k, v in sorted(params.items()))


@functools.cache
def _robot(name: str, params: tuple[tuple[str, float], ...]) -> Robot:
    return Robot.load(name, parameters=dict(params))


def robot_at(name: str, params: dict[str, float]) -> Robot:
    """Library robot ``name`` with ``params`` changed, ready (loaded once per session)."""
    return _robot(name, tuple(sorted(params.items())))
