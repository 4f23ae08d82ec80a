"""Hostile inputs: mutated scene, robot and trajectory files, loaded in a worker process that may crash or hang.

Used by ``tests/test_hostile_inputs.py`` (a bounded, seeded property-based run) and run on its
own as a campaign with a larger budget::

    python tests/hostile.py --files 5000 --seed 0 [--json]

Every file is a shipped scene, a library robot file or a planned trajectory, mutated:
type swaps, huge, tiny, negative, NaN and infinite numbers, integers beyond the float
range, long strings, deep nesting, missing and duplicated keys, wrong shapes, inverted
ranges, truncated or corrupted text. A worker process loads each one the way the
commands do (scene: ``load_scene``, the collision world and the start/goal diagnosis of
``parakin check``; robot: ``Robot.load``, its analysis and its collision shapes in a
world; trajectory: ``read_trajectory`` and ``revalidate``). The outcome of a file is
"loaded", "error" (a parakin error naming the file), or a failure: "unlocated" (a
parakin error that does not name the file), "foreign" (any other exception), "crash"
(the worker died, e.g. a segfault in FCL) or "hang" (no answer within the timeout).
Doctored trajectories (a path cut short, reversed, a robot's entry deleted or doubled,
a moved start, a zero factor, ...) must moreover be refused: "doctored-valid" is a
failure too.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import random
import select
import subprocess
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
SCENES = sorted((REPO / "scenes").glob("*.toml"))
ROBOTS = sorted((REPO / "kinematics" / "robots").glob("*.toml"))
FAILURES = ("unlocated", "foreign", "crash", "hang", "doctored-valid")
"""Outcomes that must never happen."""

# -- mutations of a parsed file ---------------------------------------------------------------

HUGE = [1e38, 3.4e38, 1e39, 1e100, 1e300, 1e308, -1e308, 1.7976931348623157e308, 10**400, -(10**30)]
ODD = [0, -0.0, -1, -1e-300, 1e-300, 5e-324, 0.5, 1e6, 1.000001e6, -1e6 - 1, 2**31, 2**63, True, False]
SPECIAL = [math.nan, math.inf, -math.inf]
EDGE = [1e6, -1e6, 999_999.9, 2e5, -3e5, 1e-300, 5e-324, 1e-12, 1e-9, 0.0, -0.0, 1e-6, 1e3, -1e3, 360.0, 720.0,
        179.999, 180.0, 1e5]
"""Numbers inside or at the edge of the bounds: the ones that reach the solvers and FCL."""


def _paths(data: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path of ``data`` (lists and dicts), the root included."""
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out.extend(_paths(v, (*prefix, k)))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out.extend(_paths(v, (*prefix, i)))
    return out


def _get(data: Any, path: tuple) -> Any:
    for p in path:
        data = data[p]
    return data


def _set(data: Any, path: tuple, value: Any) -> Any:
    if not path:
        return value
    _get(data, path[:-1])[path[-1]] = value
    return data


class Mutator:
    """Seeded mutations of a parsed TOML or JSON document (a tree of dicts, lists and scalars)."""

    def __init__(self, rng: random.Random, json_like: bool = False) -> None:
        self.rng = rng
        self.json_like = json_like

    def value(self, old: Any) -> Any:
        """A hostile replacement for ``old``."""
        r = self.rng
        kind = r.choice(["huge", "odd", "special", "swap", "negate", "scale", "string", "shape", "nest", "empty"])
        if kind == "huge":
            return r.choice(HUGE)
        if kind == "odd":
            return r.choice(ODD)
        if kind == "special":
            return r.choice(SPECIAL)
        if kind == "negate" and isinstance(old, int | float) and not isinstance(old, bool):
            return -old
        if kind == "scale" and isinstance(old, int | float) and not isinstance(old, bool):
            return old * r.choice([1e6, 1e12, 1e40, -1, 1e-12, 0])
        if kind == "string":
            return r.choice(["", "x" * r.choice([1001, 100_000]), "../../../etc/passwd", "a\u0000b", "nan",
                             "1e308", "none", "é" * 50, "{}", "[]", "3sps-paper", "sqrt(-1)", "-" * 900 + "1",
                             "9" * 400, "2**2**2**2**2"])
        if kind == "shape":
            if isinstance(old, list):
                return r.choice([old[:-1], old + old[-1:] if old else [1], old[::-1], [], [old]])
            return [old] * r.choice([0, 1, 2, 3, 4, 7])
        if kind == "nest":
            return self.nested(old, r.choice([40, 120, 250]))
        if kind == "empty":
            return r.choice([{}, [], [{}], {"x": 1}])
        return r.choice([7, 1.5, "7", [7], {"a": 7}, True, [[1, 2], [3]], [{"name": 1}]])

    @staticmethod
    def nested(value: Any, depth: int) -> Any:
        for _ in range(depth):
            value = [value]
        return value

    def numbers(self, data: Any, n: int | None = None) -> Any:
        """A copy of ``data`` with ``n`` (1 to 4) of its numbers replaced by edge values (its structure kept)."""
        data = copy.deepcopy(data)
        leaves = [p for p in _paths(data) if p and isinstance(_get(data, p), int | float)
                  and not isinstance(_get(data, p), bool)]
        for _ in range(n or self.rng.choice([1, 2, 4])):
            if not leaves:
                break
            path = self.rng.choice(leaves)
            old = _get(data, path)
            new = self.rng.choice(EDGE + [old * f for f in (1e3, 1e5, -1, 1e-9)])
            _set(data, path, int(new) if isinstance(old, int) and abs(new) < 2**53 else new)
        return data

    def mutate(self, data: Any, n: int | None = None) -> Any:
        """A copy of ``data`` with ``n`` (1 to 3) mutations: replaced values, deleted or duplicated entries."""
        data = copy.deepcopy(data)
        for _ in range(n or self.rng.choice([1, 1, 2, 3])):
            paths = _paths(data)
            path = self.rng.choice(paths[1:] or paths)
            op = self.rng.random()
            parent = _get(data, path[:-1]) if path else None
            if op < 0.15 and path:
                del parent[path[-1]]
            elif op < 0.25 and path and isinstance(parent, list):
                parent.insert(path[-1], copy.deepcopy(parent[path[-1]]))
            elif op < 0.3 and path and isinstance(parent, dict):
                parent[f"{path[-1]}_"] = copy.deepcopy(parent[path[-1]])
            else:
                data = _set(data, path, self.value(_get(data, path)))
        return data

    def raw(self, text: str) -> str:
        """Text-level damage: truncation, a duplicated line, flipped characters, deep brackets, garbage bytes."""
        r = self.rng
        kind = r.choice(["truncate", "duplicate", "flip", "deep", "garbage"])
        if kind == "truncate":
            return text[: r.randrange(max(1, len(text)))]
        lines = text.splitlines()
        if kind == "duplicate" and lines:
            i = r.randrange(len(lines))
            return "\n".join(lines[: i + 1] + [lines[i]] + lines[i + 1:])
        if kind == "flip" and text:
            chars = list(text)
            for _ in range(r.choice([1, 5, 50])):
                chars[r.randrange(len(chars))] = r.choice("[]{}=\"'#\\.,0e-+\n\x00\x7f")
            return "".join(chars)
        if kind == "deep":
            depth = r.choice([1000, 200_000])
            key = '"x": ' if self.json_like else "x = "
            deep = "[" * depth + "1" + "]" * depth
            return text.replace("{", "{" + key + deep + ", ", 1) if self.json_like else f"{key}{deep}\n{text}"
        return text + "".join(chr(r.randrange(1, 0x2FF)) for _ in range(200))


# -- writing TOML (every table inline: arrays of tables as arrays of inline tables) --------------

def _toml_key(k: Any) -> str:
    k = str(k)
    return k if k and all(c.isalnum() and c.isascii() or c in "_-" for c in k) else json.dumps(k, ensure_ascii=False)


def _toml_value(v: Any, depth: int = 0) -> str:
    if depth > 300:  # deeper than Python can write by recursion: the raw "deep" mutation covers it
        return "1"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x, depth + 1) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x, depth + 1)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(data: Any) -> str:
    """TOML text of a document (a top-level non-table is written as ``value = ...``: a file that cannot load)."""
    if not isinstance(data, dict):
        return f"value = {_toml_value(data)}\n"
    return "".join(f"{_toml_key(k)} = {_toml_value(v)}\n" for k, v in data.items())


# -- doctored trajectories -------------------------------------------------------------------------

def _retime(steps: list[dict], times: list[float]) -> list[dict]:
    for s, t in zip(steps, times, strict=False):
        s["t"] = t
    return steps


def doctor(traj: dict, how: str, rng: random.Random) -> tuple[dict, list[str]]:
    """A copy of a valid trajectory whose claim is false in the way ``how``, and extra ``validate`` arguments."""
    d = copy.deepcopy(traj)
    robots = d["robots"]
    r = rng.randrange(len(robots))
    steps = robots[r]["steps"]
    if how == "cut":
        for e in robots:
            e["steps"] = e["steps"][: max(1, len(e["steps"]) // 2)]
    elif how == "first":
        for e in robots:
            e["steps"] = e["steps"][:1]
    elif how == "reversed":
        for e in robots:
            times = [s["t"] for s in e["steps"]]
            e["steps"] = _retime(e["steps"][::-1], times)
    elif how == "deleted":
        del robots[r]
    elif how == "duplicate":  # the second robot's entry renamed as the first
        robots[-1]["name"] = robots[0]["name"]
    elif how in ("moved start", "moved goal"):  # one operational coordinate moved, in x_op and q alike
        step = steps[0] if how == "moved start" else steps[-1]
        name = next(v["name"] for v in robots[r]["variables"] if v["label"] == robots[r]["operational"][0])
        delta = rng.choice([-1, 1]) * 0.5
        step["x_op"][0] += delta
        step["q"][name] += delta
    elif how == "time":
        k = rng.randrange(1, len(steps))
        for e in robots:
            e["steps"][k]["t"] = e["steps"][k - 1]["t"]
    elif how == "thresholds":
        robots[r]["thresholds"] = {k: 0.0 for k in "NAB"}
    elif how == "sigma":
        steps[rng.randrange(len(steps))]["sigma"]["A"] = 5.0
    elif how == "x_op":
        steps[rng.randrange(len(steps))]["x_op"][0] += 3.0
    elif how == "base":
        robots[r]["base_pose"][0][3] += 0.5
    elif how == "extra robot":
        robots.append({**copy.deepcopy(robots[r]), "name": "idle"})
    elif how in ("factor 0", "factor negative"):
        return d, ["--factor", "0" if how == "factor 0" else "-2"]
    return d, []


DOCTORINGS = ("cut", "first", "reversed", "deleted", "duplicate", "moved start", "moved goal", "time",
              "thresholds", "sigma", "x_op", "base", "extra robot", "factor 0", "factor negative")
"""Ways to make a valid trajectory's claim false; each must be refused."""


# -- the worker: loads one file per request, answers one JSON line ---------------------------

def _located(message: str, path: str) -> bool:
    """An error is located when it names the file (its path or its name)."""
    return path in message or Path(path).name in message


def _load_scene_case(path: str) -> str:
    import numpy as np

    from planner import SceneChecker, load_scene, task_vector

    scene = load_scene(path)
    checker = SceneChecker(scene)
    if checker.moving:
        for which in ("start", "goal"):
            checker.diagnose(np.concatenate([task_vector(r, which) for r in checker.moving]))
    return f"{len(scene.robots)} robots"


def _load_robot_case(path: str) -> str:
    """The robot file loads and assembles, then, placed in a scene of its own, gets collision shapes in a world."""
    import math

    from kinematics import Robot
    from planner.geometry import CollisionWorld, derive_geometry
    from planner.scene import load_scene, rest_configuration

    robot = Robot.load(path)
    analysis = robot.analysis
    m, L = robot.model, robot.mechanism.length_scale()
    bounds = []
    for i in m.operational:
        v, w = float(analysis.x[i]), (L if m.variables[i].is_length else 0.5)
        lo, hi = max(v - w, -1e6), min(v + w, 1e6)
        if math.isfinite(v) and lo < hi:
            bounds.append(f'"{m.variables[i].label}" = [{lo!r}, {hi!r}]')
    scene_path = Path(path).with_suffix(".scene.toml")
    scene_path.write_text(f'name = "robot-case"\nlength_unit = "{robot.mechanism.length_unit}"\n'
                          f'angle_unit = "rad"\n[[robots]]\nname = "r"\nmodel = {json.dumps(str(Path(path).resolve()))}'
                          f'\n[robots.bounds]\n' + "\n".join(bounds) + "\n")
    sr = load_scene(scene_path).robots[0]
    geometry = derive_geometry(sr)
    world = CollisionWorld([s.shape for s in geometry.shapes], [], list(geometry.allowed_pairs))
    world.set_group_poses("r", geometry.poses(sr.T_world_base, m.transforms_numeric(rest_configuration(sr))))
    world.in_collision()
    world.clearance()
    return f"{m.n_variables} variables"


def _validate_case(path: str, args: list[str]) -> str:
    import contextlib
    import io

    from planner.commands.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(["validate", path, "--factor", "2", *args])
        except SystemExit as e:  # argparse refusing an argument: a refusal, when it names the argument
            code = e.code
    text = (out.getvalue() + err.getvalue()).strip()
    if args and code == 2 and f"argument {args[0]}" in text:
        raise _Refused(text)
    if code == 0:
        return "VALID"
    if code == 1:
        raise _Refused(text)
    if "internal error" in text:
        raise _Foreign(text)
    raise _CommandError(text)


class _Refused(Exception):
    """validate answered INVALID (exit 1)."""


class _CommandError(Exception):
    """validate refused the file (exit 2) with this message."""


class _Foreign(Exception):
    """validate reported an internal error."""


def handle(request: dict) -> dict:
    """Run one request in this process; the answer's ``outcome`` is loaded, error, refused, unlocated or foreign."""
    from kinematics import KinematicsError
    from planner import PlannerError

    path, kind = request["path"], request["kind"]
    try:
        if kind == "scene":
            detail = _load_scene_case(path)
        elif kind == "robot":
            detail = _load_robot_case(path)
        else:
            detail = _validate_case(path, request.get("args", []))
        return {"outcome": "loaded", "message": detail}
    except _Refused as e:
        return {"outcome": "refused", "message": str(e)[:2000]}
    except _CommandError as e:
        return {"outcome": "error" if _located(str(e), path) else "unlocated", "message": str(e)[:2000]}
    except (KinematicsError, PlannerError) as e:
        return {"outcome": "error" if _located(str(e), path) else "unlocated", "message": str(e)[:2000]}
    except _Foreign as e:
        return {"outcome": "foreign", "message": str(e)[:2000]}
    except Exception as e:  # what must never happen: reported with its traceback
        return {"outcome": "foreign", "message": f"{type(e).__name__}: {str(e)[:300]}",
                "traceback": traceback.format_exc()[-3000:]}


def worker_main() -> None:
    """Serve requests (JSON lines on stdin), one JSON line of answer each on stdout."""
    import numpy as np  # noqa: F401 - loaded once, before the first request's clock starts

    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        print(json.dumps(handle(json.loads(line))), flush=True)


class Worker:
    """A worker process; a crash or a hang is an outcome, and the next request gets a fresh process."""

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self.proc: subprocess.Popen | None = None

    def start(self) -> None:
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), str(REPO / "tests")])}
        self.proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--worker"], cwd=REPO,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                     text=True, env=env)
        ready = self._read(120.0)
        if not isinstance(ready, dict) or not ready.get("ready"):
            raise RuntimeError("the hostile-input worker did not start")

    def _read(self, timeout: float) -> dict | str:
        """The worker's next answer, or "timeout", or "eof" (it died)."""
        assert self.proc is not None and self.proc.stdout is not None
        ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
        if not ready:
            return "timeout"
        line = self.proc.stdout.readline()
        return json.loads(line) if line else "eof"

    def run(self, request: dict) -> dict:
        if self.proc is None or self.proc.poll() is not None:
            self.start()
        assert self.proc is not None and self.proc.stdin is not None
        try:
            self.proc.stdin.write(json.dumps(request) + "\n")
            self.proc.stdin.flush()
        except BrokenPipeError:
            pass
        t0 = time.perf_counter()
        answer = self._read(self.timeout)
        if isinstance(answer, dict):
            answer["seconds"] = time.perf_counter() - t0
            return answer
        if answer == "timeout":
            self.proc.kill()
            self.proc.wait()
            self.proc = None
            return {"outcome": "hang", "message": f"no answer within {self.timeout} s"}
        code = self.proc.wait()
        self.proc = None
        return {"outcome": "crash", "message": f"the worker died with exit status {code}"}

    def close(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None


# -- cases ---------------------------------------------------------------------------------------

@dataclass
class Case:
    """One hostile file and what it was made from."""

    kind: str
    """scene, robot or trajectory."""
    source: str
    """The file it was mutated from."""
    how: str
    """The mutation: "tree", "raw" or a doctoring of :data:`DOCTORINGS`."""
    path: Path
    """The mutated file."""
    args: list[str] = field(default_factory=list)
    """Extra ``validate`` arguments."""

    def request(self) -> dict:
        return {"kind": self.kind, "path": str(self.path), "args": self.args}


def _read_tree(path: Path) -> Any:
    import tomllib

    return tomllib.loads(path.read_text(encoding="utf-8"))


def make_case(kind: str, index: int, rng: random.Random, folder: Path, trajectory: Path | None) -> Case:
    """The ``index``-th hostile file of ``kind`` (written into ``folder``)."""
    mut = Mutator(rng, json_like=kind == "trajectory")
    if kind == "trajectory":
        assert trajectory is not None
        data = json.loads(trajectory.read_text())
        out = trajectory.parent / f"hostile-{index}.json"  # beside the original: its scene path still resolves
        if rng.random() < 0.4:
            how = rng.choice(DOCTORINGS)
            doctored, args = doctor(data, how, rng)
            out.write_text(json.dumps(doctored))
            return Case(kind, str(trajectory), how, out, args)
        if rng.random() < 0.2:
            out.write_text(mut.raw(trajectory.read_text()))
            return Case(kind, str(trajectory), "raw", out)
        how = rng.choice(["tree", "numbers"])
        out.write_text(json.dumps(mut.mutate(data) if how == "tree" else mut.numbers(data), allow_nan=True))
        return Case(kind, str(trajectory), how, out)
    source = rng.choice(SCENES if kind == "scene" else ROBOTS)
    out = folder / f"hostile-{index}-{source.name}"
    how = rng.choices(["raw", "tree", "numbers"], weights=[2, 4, 4])[0]
    if how == "raw":
        out.write_text(mut.raw(source.read_text()))
    elif how == "tree":
        out.write_text(to_toml(mut.mutate(_read_tree(source))))
    else:
        out.write_text(to_toml(mut.numbers(_read_tree(source))))
    if kind == "scene":  # mesh files and robot files named relative to the scene still resolve
        (folder / "meshes").mkdir(exist_ok=True)
        for mesh in (REPO / "scenes" / "meshes").iterdir():
            target = folder / "meshes" / mesh.name
            if not target.exists():
                target.write_bytes(mesh.read_bytes())
    return Case(kind, str(source), how, out)


def verdict(case: Case, answer: dict) -> str:
    """The outcome of a case: the worker's, with a VALID doctored trajectory counted as a failure."""
    outcome = answer["outcome"]
    if case.kind == "trajectory" and case.how in DOCTORINGS and outcome == "loaded":
        return "doctored-valid"
    return outcome


TRIPOD = """[[robots]]
name = "{name}"
model = "3sps-paper"
scale = 0.01
base = {{ translation = [{x}, {y}, 0.0] }}
thresholds = {{ N = 0.05, A = 0.05, B = 0.05 }}
limits = {{ "leg1_p.z" = [25, 50], "leg2_p.z" = [25, 50], "leg3_p.z" = [25, 50] }}
[robots.bounds]
"platform.x" = [-5, 40]
"platform.y" = [5, 45]
"platform.z" = [15, 45]
"""

PAIR_SCENE = ('name = "pair"\nlength_unit = "m"\n[planning]\ntime = 10.0\nseed = 1\n'
              + TRIPOD.format(name="left", x=0.0, y=0.0)
              + '[robots.task]\nstart = { "platform.x" = 5, "platform.y" = 30, "platform.z" = 23 }\n'
                'goal = { "platform.x" = 18, "platform.y" = 24, "platform.z" = 36 }\n'
              + TRIPOD.format(name="right", x=1.0, y=0.0)
              + '[robots.task]\nstart = { "platform.x" = 20, "platform.y" = 9, "platform.z" = 20 }\n'
                'goal = { "platform.x" = 14, "platform.y" = 22, "platform.z" = 36 }\n'
              + TRIPOD.format(name="idle", x=0.0, y=1.0)
              + '[[obstacles]]\nname = "post"\nshape = "cylinder"\nsize = [0.02, 0.3]\n'
                'pose = { translation = [0.5, 0.5, 0.15] }\n')
"""Two tripods with a task and one without, and a post: the scene of the trajectory cases."""


def planned_trajectory(folder: Path) -> Path:
    """Plan :data:`PAIR_SCENE` in ``folder`` and write its trajectory there; returns the trajectory file."""
    from planner import load_scene, plan_scene, write_trajectory

    scene_path = folder / "pair.toml"
    scene_path.write_text(PAIR_SCENE)
    outcome = plan_scene(load_scene(scene_path))
    if not outcome.found:
        raise RuntimeError(f"the trajectory cases' scene did not plan: {outcome.message}")
    return write_trajectory(outcome, folder / "pair.trajectory.json")


def campaign(n_files: int, seed: int, timeout: float, folder: Path, progress: bool = True,
             log: Path | None = None) -> dict:
    """Make and run ``n_files`` hostile files (scene : robot : trajectory = 5 : 2 : 3); counts by outcome."""
    rng = random.Random(seed)
    trajectory = planned_trajectory(folder)
    worker = Worker(timeout)
    counts: dict[str, dict[str, int]] = {}
    failures = []
    t0 = time.perf_counter()
    try:
        for i in range(n_files):
            kind = rng.choices(["scene", "robot", "trajectory"], weights=[5, 2, 3])[0]
            case = make_case(kind, i, rng, folder, trajectory)
            answer = worker.run(case.request())
            outcome = verdict(case, answer)
            if log is not None:
                with log.open("a", encoding="utf-8") as f:
                    f.write(json.dumps({"case": i, "kind": kind, "how": case.how, "source": Path(case.source).name,
                                        "outcome": outcome, "message": answer.get("message")}) + "\n")
            counts.setdefault(kind, {}).setdefault(outcome, 0)
            counts[kind][outcome] += 1
            if outcome in FAILURES:
                failures.append({"case": i, "kind": kind, "how": case.how, "source": case.source,
                                 "file": str(case.path), "outcome": outcome, "message": answer.get("message"),
                                 "traceback": answer.get("traceback")})
            elif case.path.exists() and case.path.parent == folder:
                case.path.unlink()
            if progress and (i + 1) % 100 == 0:
                print(f"{i + 1}/{n_files} files, {len(failures)} failures, {time.perf_counter() - t0:.0f} s",
                      file=sys.stderr, flush=True)
    finally:
        worker.close()
    return {"files": n_files, "seed": seed, "seconds": time.perf_counter() - t0, "counts": counts,
            "failures": failures}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--files", type=int, default=1000, help="number of hostile files (default 1000)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds before a file counts as a hang")
    parser.add_argument("--keep", help="folder to keep the files in (default: a temporary one)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--log", help="append every file's outcome and message to this JSON-lines file")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        worker_main()
        return 0
    with tempfile.TemporaryDirectory(prefix="parakin-hostile-") as tmp:
        folder = Path(args.keep or tmp)
        folder.mkdir(parents=True, exist_ok=True)
        result = campaign(args.files, args.seed, args.timeout, folder, log=Path(args.log) if args.log else None)
    if args.json:
        print(json.dumps(result, indent=1))
        return 1 if result["failures"] else 0
    print(f"{result['files']} hostile files (seed {result['seed']}) in {result['seconds']:.0f} s")
    print(f"| kind | {' | '.join(('loaded', 'error', 'refused', *FAILURES))} |")
    print(f"|---|{'---|' * (3 + len(FAILURES))}")
    for kind, c in sorted(result["counts"].items()):
        print(f"| {kind} | {' | '.join(str(c.get(o, 0)) for o in ('loaded', 'error', 'refused', *FAILURES))} |")
    for f in result["failures"][:20]:
        print(f"FAILURE {f['outcome']} ({f['kind']}, {f['how']} of {Path(f['source']).name}): {f['message']}")
        if f.get("traceback"):
            print(f["traceback"])
    return 1 if result["failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
