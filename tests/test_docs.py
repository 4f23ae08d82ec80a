"""The documents say what the code does: the tutorial runs as written, the README's commands and claims hold."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TUTORIAL = REPO / "docs" / "first-robot.md"
README = REPO / "README.md"

_BLOCK = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```", re.MULTILINE | re.DOTALL)


def blocks(markdown: str) -> list[tuple[str, str, str]]:
    """The fenced blocks of a markdown text: (language, the rest of the opening line, body), in order."""
    return [(m.group(1), m.group(2).strip(), m.group(3)) for m in _BLOCK.finditer(markdown)]


def command(line: str) -> tuple[list[str], int, list[str]]:
    """A documented command line: its argv (``parakin`` run as ``python -m planner``), the exit status its
    comment announces (``# exit status 1``, else 0) and the texts it says it prints (``prints "..."``)."""
    code, _, comment = line.partition("  #")
    argv = shlex.split(code)
    if argv[0] == "parakin":
        argv = [sys.executable, "-m", "planner", *argv[1:]]
    status = re.search(r"exit status (\d+)", comment)
    return argv, int(status.group(1)) if status else 0, re.findall(r'prints "([^"]*)"', comment)


def run_document(markdown: str, folder: Path) -> list[str]:
    """Write the document's files and run its commands and Python blocks in ``folder``; the lines run."""
    done = []
    for language, info, body in blocks(markdown):
        target = re.match(r"file=(\S+)", info)
        if target:
            (folder / target.group(1)).write_text(body)
        elif language == "bash":
            for line in (x.strip() for x in body.splitlines()):
                if not line or line.startswith("#"):
                    continue
                argv, status, texts = command(line)
                run = subprocess.run(argv, cwd=folder, capture_output=True, text=True, timeout=600)
                assert run.returncode == status, f"{line}\n{run.stdout}\n{run.stderr}"
                for text in texts:
                    assert text in run.stdout, f"{line}: {text!r} not printed:\n{run.stdout}"
                done.append(line)
        elif language == "python":
            run = subprocess.run([sys.executable, "-c", body], cwd=folder, capture_output=True, text=True,
                                 timeout=600)
            assert run.returncode == 0, f"{body}\n{run.stderr}"
            done.append("python")
    return done


@pytest.mark.slow
def test_the_tutorial_runs_as_written(tmp_path):
    """docs/first-robot.md, in an empty folder: every file written, every command exits and prints as it says."""
    done = run_document(TUTORIAL.read_text(encoding="utf-8"), tmp_path)
    assert any(line.startswith("parakin plan my-cell.toml") for line in done) and "python" in done
    assert (tmp_path / "out" / "my-cell.trajectory.json").is_file()
    assert (tmp_path / "out" / "my-cell-show.html").stat().st_size > 100_000
    assert (tmp_path / "out" / "my-cell-again.html").is_file()


def test_the_tutorial_names_the_files_it_writes():
    """Every file block of the tutorial has a name, and the commands use those names."""
    names = [re.match(r"file=(\S+)", info).group(1) for lang, info, _ in blocks(TUTORIAL.read_text()) if info]
    assert names == ["my-3prs.toml", "my-cell.toml", "my-cell-blocked.toml"]


def test_the_quick_start_says_python3_and_ci_runs_the_readme_test_command():
    """The quick start makes the venv with `python3` (>= 3.11); .ci/run runs the README's test command verbatim."""
    text = README.read_text(encoding="utf-8")
    quick = text.split("## Quick start", 1)[1].split("##", 1)[0]
    lines = [x for x in quick.splitlines() if "-m venv" in x]
    assert len(lines) == 2 and all(x.startswith("python3 -m venv") for x in lines), lines
    assert "python3.11" not in quick and "3.11" in quick  # the minimum stated, not a hard-coded interpreter
    ci = (REPO / ".ci" / "run").read_text(encoding="utf-8").strip().splitlines()[-1]
    assert ci == lines[1].strip()


def test_the_readme_singularity_showcase_stops_before_a_type_ii_singularity():
    """The README's `parakin move` example stops, as its comment says, before the type II singularity (matrix A)."""
    text = README.read_text(encoding="utf-8")
    line = next(x for x in text.splitlines() if "parakin move 3sps-paper" in x)
    code, _, comment = line.partition("#")
    assert "type II" in comment
    argv = shlex.split(code.replace(".venv/bin/parakin", "parakin"))
    run = subprocess.run([sys.executable, "-m", "planner", *argv[1:]], capture_output=True, text=True, timeout=300)
    assert run.returncode == 1  # it stopped
    assert "stopped before a singularity" in run.stdout and "matrix A: type II (parallel)" in run.stdout


def test_every_scene_and_robot_key_is_documented():
    """Every key the scene and robot readers accept appears in docs/files.md, and the README links it."""
    from kinematics.description import robot_file
    from planner.scene import reader

    doc = (REPO / "docs" / "files.md").read_text(encoding="utf-8")
    keys = set()
    for module, names in ((reader, ("_SCENE_KEYS", "_ROBOT_KEYS", "_OBSTACLE_KEYS", "_TASK_KEYS", "_PLANNING_KEYS",
                                    "_VIEW_KEYS")),
                          (robot_file, ("_TOP_KEYS", "_SERIAL_KEYS", "_MOBILE_KEYS", "_CONSTRAINT_KEYS"))):
        for name in names:
            keys |= set(getattr(module, name))
    missing = sorted(k for k in keys if f"`{k}`" not in doc and f"`[{k}]`" not in doc and f"`[[{k}]]`" not in doc
                     and f"[robots.{k}]" not in doc)
    assert not missing, missing
    assert "docs/files.md" in README.read_text(encoding="utf-8")
