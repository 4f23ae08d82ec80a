"""Scene files: several robots, obstacles and one task per robot, validated into dataclasses.

The format (TOML, like robot files) is documented in the README ("Scene files"). Every
error names the file, the key path, the offending value and what is accepted.
"""

from __future__ import annotations

import hashlib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kinematics import KinematicsError, Robot
from kinematics.library import resolve_robot
from kinematics.rotations import euler_xyz_to_matrix, homogeneous

from .exceptions import SceneError

LENGTH_IN_METRES = {"m": 1.0, "cm": 0.01, "mm": 0.001, "um": 1e-6, "in": 0.0254, "ft": 0.3048}
OBSTACLE_SHAPES = ("box", "cylinder", "sphere", "capsule", "mesh")
MESH_SUFFIXES = (".stl", ".obj", ".ply")
_SCENE_KEYS = {"name", "description", "length_unit", "angle_unit", "robots", "obstacles", "planning"}
_ROBOT_KEYS = {
    "name", "model", "base", "scale", "color", "thresholds", "limits", "bounds", "task",
    "working_mode", "radius", "allowed_collisions",
}
_OBSTACLE_KEYS = {"name", "shape", "size", "pose", "file", "scale", "color"}
_TASK_KEYS = {"frame", "start", "goal"}
_PLANNING_KEYS = {"planner", "time", "seed", "resolution", "mode", "simplify", "objective"}


@dataclass(frozen=True)
class Task:
    """Start and goal of one robot, in its operational coordinates and its base frame."""

    start: dict[str, float]
    """Operational variable label ("platform.x") -> value [robot length unit, rad]."""
    goal: dict[str, float]
    """Same for the goal."""


@dataclass(frozen=True)
class SceneRobot:
    """One robot of a scene."""

    name: str
    """Unique robot name in the scene."""
    model: str
    """Library name or robot file as written in the scene."""
    robot: Robot
    """The kinematic model."""
    T_world_base: np.ndarray
    """Pose of the base link in the world, (4, 4) [scene length unit]."""
    scale: float
    """Scene length per robot length (1 when both use the same unit)."""
    color: tuple[float, float, float, float]
    """RGBA in [0, 1]."""
    thresholds: dict[str, float]
    """Minimum scaled sigma of N, A, B for a valid state."""
    bounds: dict[str, tuple[float, float]]
    """Operational variable label -> (low, high) for planning [robot unit, rad]."""
    limits: dict[str, tuple[float | None, float | None]]
    """Joint variable label -> (low, high) overriding the robot file [robot unit, rad]."""
    cones: dict[str, float]
    """Joint link name -> cone angle overriding the robot file [rad]."""
    task: Task | None
    """Start and goal, or None for a robot that stays put (an obstacle)."""
    radius: float | None
    """Default link radius overriding the robot file's [robot unit]."""
    allowed_collisions: tuple[frozenset[str], ...]
    """Link pairs of this robot allowed to touch, besides the adjacent ones."""

    @property
    def operational_labels(self) -> tuple[str, ...]:
        """Labels of the robot's operational variables, in X order."""
        m = self.robot.model
        return tuple(m.variables[i].label for i in m.operational)


@dataclass(frozen=True)
class Obstacle:
    """A static obstacle."""

    name: str
    """Unique name."""
    shape: str
    """box, cylinder, sphere, capsule or mesh."""
    size: tuple[float, ...]
    """box: full sizes; cylinder/capsule: (radius, length) along +z; sphere: (radius,) [scene unit]."""
    T_world_obstacle: np.ndarray
    """Pose, (4, 4)."""
    file: Path | None = None
    """Mesh file (shape "mesh")."""
    scale: float = 1.0
    """Mesh scale factor."""
    color: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0)
    """RGBA."""


@dataclass(frozen=True)
class PlanningSettings:
    """Defaults for planning this scene (the command line overrides them)."""

    planner: str = "RRTConnect"
    time: float = 10.0
    seed: int = 0
    resolution: float | None = None
    mode: str = "joint"
    simplify: bool = True
    objective: str = "length"


@dataclass(frozen=True)
class Scene:
    """A work cell: robots, obstacles, planning settings."""

    name: str
    path: Path | None
    sha256: str
    length_unit: str
    robots: tuple[SceneRobot, ...]
    obstacles: tuple[Obstacle, ...]
    planning: PlanningSettings = field(default_factory=PlanningSettings)
    description: str = ""

    def robot(self, name: str) -> SceneRobot:
        """The robot called ``name``."""
        for r in self.robots:
            if r.name == name:
                return r
        raise KeyError(f"no robot {name!r} in scene {self.name!r}; robots: {[r.name for r in self.robots]}")


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise SceneError("scene file not found", file=str(path)) from None
    except OSError as e:
        raise SceneError(f"cannot read scene file: {e}", file=str(path)) from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise SceneError(f"TOML syntax error: {e}", file=str(path)) from None
    return _SceneReader(data, path, hashlib.sha256(raw).hexdigest()).scene()


_robot_cache: dict[tuple[str, float], Robot] = {}


def _load_robot(path: Path) -> Robot:
    """Robots are cached by file and modification time: a scene with 3 tripods builds one model."""
    key = (str(path.resolve()), path.stat().st_mtime)
    if key not in _robot_cache:
        _robot_cache[key] = Robot.load(path)
    return _robot_cache[key]


class _SceneReader:
    def __init__(self, data: dict[str, Any], path: Path, sha: str) -> None:
        self.d, self.path, self.sha = data, path, sha
        self.angle = 1.0

    def fail(self, key: str, message: str) -> SceneError:
        return SceneError(message, file=str(self.path), key=key)

    def keys(self, t: Any, allowed: set[str], key: str) -> dict:
        if not isinstance(t, dict):
            raise self.fail(key, f"expected a table, got {t!r}")
        for k in t:
            if k not in allowed:
                raise self.fail(f"{key}.{k}" if key else k,
                                f"unknown key {k!r}; accepted here: {', '.join(sorted(allowed))}")
        return t

    def number(self, v: Any, key: str) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(key, f"expected a number, got {v!r}")
        if not math.isfinite(v):
            raise self.fail(key, f"expected a finite number, got {v!r}")
        return float(v)

    def numbers(self, v: Any, key: str, n: int | None = None) -> list[float]:
        if not isinstance(v, list) or (n is not None and len(v) != n):
            raise self.fail(key, f"expected {n or 'a list of'} numbers, got {v!r}")
        return [self.number(x, f"{key}[{i}]") for i, x in enumerate(v)]

    def pose(self, t: Any, key: str) -> np.ndarray:
        t = self.keys(t, {"translation", "rotation"}, key)
        p = self.numbers(t.get("translation", [0, 0, 0]), f"{key}.translation", 3)
        r = [a * self.angle for a in self.numbers(t.get("rotation", [0, 0, 0]), f"{key}.rotation", 3)]
        return homogeneous(euler_xyz_to_matrix(*r), np.array(p))

    def color(self, v: Any, key: str, default) -> tuple[float, float, float, float]:
        if v is None:
            return default
        if isinstance(v, str) and v.startswith("#") and len(v) in (7, 9):
            try:
                vals = [int(v[i : i + 2], 16) / 255 for i in range(1, len(v), 2)]
            except ValueError:
                raise self.fail(key, f"bad hex colour {v!r}; accepted: '#rrggbb' or [r, g, b(, a)] in 0..1") from None
            return tuple((vals + [1.0])[:4])  # type: ignore[return-value]
        vals = self.numbers(v, key)
        if len(vals) not in (3, 4) or not all(0 <= c <= 1 for c in vals):
            raise self.fail(key, f"bad colour {v!r}; accepted: '#rrggbb' or [r, g, b(, a)] in 0..1")
        return tuple((vals + [1.0])[:4])  # type: ignore[return-value]

    def scene(self) -> Scene:
        d = self.keys(self.d, _SCENE_KEYS, "")
        unit = d.get("length_unit")
        if not isinstance(unit, str):
            raise self.fail("length_unit", f"missing or not a string ({unit!r}); accepted: "
                            f"{', '.join(LENGTH_IN_METRES)}, unit")
        if unit not in LENGTH_IN_METRES and unit != "unit":
            raise self.fail("length_unit", f"unknown length unit {unit!r}; accepted: "
                            f"{', '.join(LENGTH_IN_METRES)}, unit")
        angle = d.get("angle_unit", "deg")
        if angle not in ("deg", "rad"):
            raise self.fail("angle_unit", f"unknown angle unit {angle!r}; accepted: deg, rad")
        self.angle = math.pi / 180 if angle == "deg" else 1.0
        robots_raw = d.get("robots", [])
        if not isinstance(robots_raw, list) or not robots_raw:
            raise self.fail("robots", "expected at least one [[robots]] table")
        robots = []
        for i, r in enumerate(robots_raw):
            robots.append(self.robot(r, f"robots[{i}]", unit))
            if robots[-1].name in [x.name for x in robots[:-1]]:
                raise self.fail(f"robots[{i}].name", f"duplicate robot name {robots[-1].name!r}")
        obstacles = []
        for i, o in enumerate(d.get("obstacles", [])):
            obstacles.append(self.obstacle(o, f"obstacles[{i}]"))
            if obstacles[-1].name in [x.name for x in obstacles[:-1]]:
                raise self.fail(f"obstacles[{i}].name", f"duplicate obstacle name {obstacles[-1].name!r}")
        self.check_bases_apart(robots)
        p = self.keys(d.get("planning", {}), _PLANNING_KEYS, "planning")
        mode = p.get("mode", "joint")
        if mode not in ("joint", "prioritized"):
            raise self.fail("planning.mode", f"unknown mode {mode!r}; accepted: joint, prioritized")
        planning = PlanningSettings(
            planner=str(p.get("planner", "RRTConnect")),
            time=self.number(p.get("time", 10.0), "planning.time"),
            seed=int(self.number(p.get("seed", 0), "planning.seed")),
            resolution=None if "resolution" not in p else self.number(p["resolution"], "planning.resolution"),
            mode=mode,
            simplify=bool(p.get("simplify", True)),
            objective=str(p.get("objective", "length")),
        )
        return Scene(
            name=str(d.get("name", self.path.stem)),
            path=self.path,
            sha256=self.sha,
            length_unit=unit,
            robots=tuple(robots),
            obstacles=tuple(obstacles),
            planning=planning,
            description=str(d.get("description", "")),
        )

    def robot(self, t: Any, key: str, scene_unit: str) -> SceneRobot:
        t = self.keys(t, _ROBOT_KEYS, key)
        name = t.get("name")
        if not isinstance(name, str) or not name.isidentifier():
            raise self.fail(f"{key}.name", f"expected an identifier (letters, digits, _), got {name!r}")
        model = t.get("model")
        if not isinstance(model, str):
            raise self.fail(f"{key}.model", f"expected a library robot name or a robot file, got {model!r}")
        candidate = (self.path.parent / model) if model.endswith(".toml") else Path(model)
        try:
            robot = _load_robot(resolve_robot(candidate if model.endswith(".toml") else model))
            robot.analysis  # noqa: B018 - assemble now, so a broken robot is reported here
        except KinematicsError as e:
            raise self.fail(f"{key}.model", str(e)) from None
        robot_unit = robot.mechanism.length_unit
        if "scale" in t:
            scale = self.number(t["scale"], f"{key}.scale")
            if scale <= 0:
                raise self.fail(f"{key}.scale", f"expected a positive number, got {scale}")
        elif robot_unit == scene_unit:
            scale = 1.0
        elif robot_unit in LENGTH_IN_METRES and scene_unit in LENGTH_IN_METRES:
            scale = LENGTH_IN_METRES[robot_unit] / LENGTH_IN_METRES[scene_unit]
        else:
            raise self.fail(f"{key}.scale", f"robot {model!r} is in {robot_unit!r} and the scene in "
                            f"{scene_unit!r}: give `scale` (scene length per robot length)")
        th = self.keys(t.get("thresholds", {}), {"N", "A", "B"}, f"{key}.thresholds")
        thresholds = {k: 1e-3 for k in "NAB"}
        for k, v in th.items():
            thresholds[k] = self.number(v, f"{key}.thresholds.{k}")
            if thresholds[k] < 0:
                raise self.fail(f"{key}.thresholds.{k}", f"expected >= 0, got {v}")
        m = robot.model
        labels = {v.label: v for v in m.variables}
        op_labels = [m.variables[i].label for i in m.operational]
        bounds = {}
        for lab, v in self.keys(t.get("bounds", {}), set(op_labels), f"{key}.bounds").items():
            lo, hi = self.numbers(v, f'{key}.bounds."{lab}"', 2)
            s = 1.0 if labels[lab].is_length else self.angle
            if not lo < hi:
                raise self.fail(f'{key}.bounds."{lab}"', f"expected [low, high] with low < high, got {v!r}")
            bounds[lab] = (lo * s, hi * s)
        missing = [lab for lab in op_labels if lab not in bounds]
        if missing:
            raise self.fail(f"{key}.bounds", f"missing bounds for operational variables {missing}; "
                            f"give [low, high] for each of {op_labels}")
        limits, cones = {}, {}
        lim = t.get("limits", {})
        if not isinstance(lim, dict):
            raise self.fail(f"{key}.limits", f"expected a table, got {lim!r}")
        for lab, v in lim.items():
            k2 = f'{key}.limits."{lab}"'
            if lab.endswith(".cone"):
                link = lab[: -len(".cone")]
                if link not in [ln.name for ln in robot.mechanism.links]:
                    raise self.fail(k2, f"no link {link!r} in robot {model!r}")
                cones[link] = self.number(v, k2) * self.angle
            elif lab in labels:
                lo, hi = self.numbers(v, k2, 2)
                s = 1.0 if labels[lab].is_length else self.angle
                limits[lab] = (lo * s, hi * s)
            else:
                raise self.fail(k2, f"not a joint variable or 'link.cone' of robot {model!r}; "
                                f"variables: {', '.join(labels)}")
        task = None
        if "task" in t:
            task = self.task(t["task"], f"{key}.task", op_labels, labels, bounds, t)
        allowed = []
        for i, pair in enumerate(t.get("allowed_collisions", [])):
            if not (isinstance(pair, list) and len(pair) == 2 and all(p in robot.mechanism.link_names for p in pair)):
                raise self.fail(f"{key}.allowed_collisions[{i}]",
                                f"expected two link names of robot {model!r}, got {pair!r}")
            allowed.append(frozenset(pair))
        radius = None if "radius" not in t else self.number(t["radius"], f"{key}.radius")
        return SceneRobot(
            name=name,
            model=model,
            robot=robot,
            T_world_base=self.pose(t.get("base", {}), f"{key}.base"),
            scale=scale,
            color=self.color(t.get("color"), f"{key}.color", (0.2, 0.45, 0.8, 1.0)),
            thresholds=thresholds,
            bounds=bounds,
            limits=limits,
            cones=cones,
            task=task,
            radius=radius,
            allowed_collisions=tuple(allowed),
        )

    def task(self, t, key, op_labels, labels, bounds, robot_table) -> Task:
        t = self.keys(t, _TASK_KEYS, key)
        frame = t.get("frame", "base")
        if frame != "base":
            raise self.fail(f"{key}.frame", f"unknown frame {frame!r}; accepted: base (operational "
                            f"coordinates in the robot's base frame, robot length unit)")
        out = {}
        for which in ("start", "goal"):
            vals = self.keys(t.get(which), set(op_labels), f"{key}.{which}")
            missing = [lab for lab in op_labels if lab not in vals]
            if missing:
                raise self.fail(f"{key}.{which}", f"missing {missing}; give every operational variable {op_labels}")
            conf = {}
            for lab, v in vals.items():
                s = 1.0 if labels[lab].is_length else self.angle
                value = self.number(v, f'{key}.{which}."{lab}"') * s
                lo, hi = bounds[lab]
                if not lo <= value <= hi:
                    raise self.fail(f'{key}.{which}."{lab}"', f"value {v} is outside the bounds "
                                    f"{robot_table['bounds'][lab]} of {lab}")
                conf[lab] = value
            out[which] = conf
        return Task(out["start"], out["goal"])

    def obstacle(self, t: Any, key: str) -> Obstacle:
        t = self.keys(t, _OBSTACLE_KEYS, key)
        name = t.get("name")
        if not isinstance(name, str) or not name:
            raise self.fail(f"{key}.name", f"expected a name, got {name!r}")
        shape = t.get("shape")
        if shape not in OBSTACLE_SHAPES:
            raise self.fail(f"{key}.shape", f"unknown shape {shape!r}; accepted: {', '.join(OBSTACLE_SHAPES)}")
        pose = self.pose(t.get("pose", {}), f"{key}.pose")
        color = self.color(t.get("color"), f"{key}.color", (0.6, 0.6, 0.6, 1.0))
        if shape == "mesh":
            f = t.get("file")
            if not isinstance(f, str):
                raise self.fail(f"{key}.file", f"a mesh obstacle needs a file ({', '.join(MESH_SUFFIXES)}), got {f!r}")
            path = self.path.parent / f
            if path.suffix.lower() not in MESH_SUFFIXES:
                raise self.fail(f"{key}.file",
                                f"unsupported mesh format {path.suffix!r}; accepted: {', '.join(MESH_SUFFIXES)}")
            if not path.is_file():
                raise self.fail(f"{key}.file", f"mesh file {str(path)!r} not found")
            scale = self.number(t.get("scale", 1.0), f"{key}.scale")
            if scale <= 0:
                raise self.fail(f"{key}.scale", f"expected a positive number, got {scale}")
            return Obstacle(name, shape, (), pose, path, scale, color)
        n = {"box": 3, "cylinder": 2, "capsule": 2, "sphere": 1}[shape]
        size = self.numbers(t.get("size"), f"{key}.size", n)
        if any(s <= 0 for s in size):
            raise self.fail(f"{key}.size", f"sizes must be > 0, got {size}")
        return Obstacle(name, shape, tuple(size), pose, None, 1.0, color)

    def check_bases_apart(self, robots: list[SceneRobot]) -> None:
        """Two bases closer than their base plates' radii overlap: refuse the scene."""
        for i, a in enumerate(robots):
            for j in range(i):
                b = robots[j]
                ca, ra = base_disc(a)
                cb, rb = base_disc(b)
                wa = a.T_world_base[:3, :3] @ (ca * a.scale) + a.T_world_base[:3, 3]
                wb = b.T_world_base[:3, :3] @ (cb * b.scale) + b.T_world_base[:3, 3]
                d = float(np.linalg.norm(wa - wb))
                if d < ra + rb:
                    raise self.fail(f"robots[{i}].base", f"the base of robot {a.name!r} overlaps the base of "
                                    f"{b.name!r}: centres {d:.4g} apart, base radii {ra:.4g} + {rb:.4g}")


def base_disc(r: SceneRobot) -> tuple[np.ndarray, float]:
    """Centre of the robot's base plate (robot units, base frame) and its radius (scene units).

    The plate is centred on the base joints' centroid and reaches past the farthest
    joint by two link radii.
    """
    mech = r.robot.mechanism
    pts = np.array([ln.placement.translation for ln in mech.links
                    if getattr(ln, "father", None) == mech.base] or [(0.0, 0.0, 0.0)])
    centre = pts.mean(axis=0)
    centre[2] = 0.0
    far = float(np.max(np.linalg.norm((pts - centre)[:, :2], axis=1)))
    rad = r.radius or next((ln.geometry.radius for ln in mech.links if ln.geometry.radius), None) \
        or 0.03 * mech.length_scale()
    return centre, (far + 2 * rad) * r.scale
