"""The disk cache of the kernels, from fresh processes: shared by geometries, robust to corrupted files."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from kinematics import library_path

RUN = """
import logging, sys
logging.basicConfig(level=logging.INFO, format="%(message)s")
from kinematics import Robot
from kinematics.kernels import routines, runtime
robot = Robot.load(sys.argv[1]).ready()
k = robot.kernels
x, info = k.new_outputs()
status = k.ik(k.x_ref[k.operational], k.x_ref, k.default_params, x, info)
fj = runtime.topology_functions(k.cache).fj
misses = sum(sum(getattr(routines, n).stats.cache_misses.values()) for n in ("solve",))
print("result", status, repr(float(x.sum())), "fj-hits", fj.cache_hits, "solve-misses", misses)
"""
"""Load a robot file in a fresh process (INFO messages on stderr), solve at the reference, report."""


def _run(robot: Path, cache: Path, numba_cache: Path | None = None, processes: int = 1) -> subprocess.CompletedProcess:
    env = {**os.environ, "PARAKIN_CACHE": str(cache), "PARAKIN_COMPILE_PROCESSES": str(processes)}
    env.pop("NUMBA_CACHE_DIR", None)
    if numba_cache is not None:
        env["NUMBA_CACHE_DIR"] = str(numba_cache)
    out = subprocess.run([sys.executable, "-c", RUN, str(robot)], capture_output=True, text=True, timeout=600,
                         env=env)
    assert out.returncode == 0, out.stderr
    return out


def _result(out: subprocess.CompletedProcess) -> list[str]:
    return next(line for line in out.stdout.splitlines() if line.startswith("result")).split()


def _tripod(tmp_path: Path, name: str, side: float, suffix: str = "") -> Path:
    """A copy of the paper's 3-SPS with another side length, link names ending in ``suffix`` and fatter legs."""
    text = library_path("3sps-paper").read_text(encoding="utf-8").replace("side = 50.0", f"side = {side}")
    text = text.replace("leg_radius = 1.5", "leg_radius = 2.5")
    for leg in ("leg1", "leg2", "leg3"):
        text = text.replace(f"{leg}_s", f"{leg}_s{suffix}").replace(f"{leg}_p", f"{leg}_p{suffix}")
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.slow
def test_a_second_robot_differing_only_in_numbers_and_names_compiles_nothing(tmp_path: Path):
    """After one process compiled a robot, a fresh process loading another geometry (renamed links) compiles nothing."""
    cache = tmp_path / "cache"
    first = _run(_tripod(tmp_path, "a.toml", 50.0), cache)
    assert "deriving" in first.stderr
    second = _run(_tripod(tmp_path, "b.toml", 54.0, suffix="_b"), cache)
    assert "compil" not in second.stderr and "deriving" not in second.stderr, second.stderr
    got = _result(second)
    assert got[1] == "0" and got[got.index("fj-hits") + 1] == "1" and got[got.index("solve-misses") + 1] == "0"
    assert len(list((cache / "kernels").iterdir())) == 1


def _damage(path: Path, how: str) -> None:
    data = path.read_bytes()
    if how == "garbage":
        mid = len(data) // 2
        path.write_bytes(data[:mid] + bytes((b + 91) % 256 for b in data[mid:mid + 64]) + data[mid + 64:])
    elif how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    else:
        path.write_bytes(b"")


def _topology_file(cache: Path, kind: str) -> Path:
    (directory,) = (cache / "kernels").iterdir()
    patterns = {"kernel module": "pk_*[0-9a-f].py", "numeric twin": "pk_*_twin.py", "meta.json": "meta.json",
                "model.pkl": "model.pkl", "fj index": "__pycache__/*.fj-*.nbi", "fj code": "__pycache__/*.fj-*.nbc"}
    (path,) = directory.glob(patterns[kind])
    return path


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["kernel module", "numeric twin", "meta.json", "model.pkl", "fj index", "fj code"])
def test_a_corrupted_topology_cache_file_is_discarded_and_rebuilt(tmp_path: Path, kind: str):
    """Garbage in, truncation of or a zero-byte cache file of this kind is detected, rebuilt, said once on stderr."""
    robot = _tripod(tmp_path, "a.toml", 50.0)
    cache = tmp_path / "cache"
    good = _result(_run(robot, cache))
    for how in ("garbage", "truncated", "empty"):
        _damage(_topology_file(cache, kind), how)
        out = _run(robot, cache)
        assert _result(out)[:3] == good[:3], (how, out.stderr)
        warnings = [ln for ln in out.stderr.splitlines() if "discarded a corrupted" in ln]
        assert len(warnings) == 1, (how, out.stderr)
        clean = _run(robot, cache)
        assert "discarded" not in clean.stderr and "compil" not in clean.stderr, (how, clean.stderr)


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".nbi", ".nbc"])
def test_a_corrupted_cache_file_of_the_shared_routines_is_discarded_and_compiled_again(tmp_path: Path, suffix: str):
    """A damaged numba file of a shared compiled step (own NUMBA_CACHE_DIR) is deleted and compiled again, said once.

    The first run compiles everything, the elimination step in a second process.
    """
    robot = _tripod(tmp_path, "a.toml", 50.0)
    cache, numba_cache = tmp_path / "cache", tmp_path / "numba"
    first = _run(robot, cache, numba_cache, processes=2)
    assert "compiling the shared kinematics routine elimination_step in a second process" in first.stderr
    good = _result(first)
    for how in ("garbage", "truncated", "empty"):
        (path,) = [p for p in numba_cache.rglob(f"routines.checks_step-*{suffix}")]
        _damage(path, how)
        out = _run(robot, cache, numba_cache)
        assert _result(out)[:3] == good[:3], (how, out.stderr)
        warnings = [ln for ln in out.stderr.splitlines() if "discarded a corrupted" in ln]
        assert len(warnings) == 1 and "checks_step" in warnings[0], (how, out.stderr)
        assert "compiling the shared kinematics routine checks_step" in out.stderr
