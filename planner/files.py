"""Output files: written atomically (a temporary file in the same folder, then renamed) with the umask's mode.

``tempfile.mkstemp`` creates its file with mode 0600 whatever the umask; every file the
planner writes gets the mode a plain ``open(path, "w")`` would give it instead: a new
file 0666 & ~umask (0644 with the usual umask 022), a replaced file its old mode.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO


def current_umask() -> int:
    """The process's umask, read without changing it where the system says it (Linux), else set and restored."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def new_file_mode() -> int:
    """Mode of a newly created regular file under the current umask (0644 for umask 022)."""
    return 0o666 & ~current_umask()


def output_mode(path: str | Path) -> int:
    """Mode for writing ``path``: the existing file's permission bits, else :func:`new_file_mode`."""
    try:
        return os.stat(path).st_mode & 0o7777
    except OSError:
        return new_file_mode()


def write_atomic(path: str | Path, write: Callable[[IO], None], *, binary: bool = False) -> Path:
    """Write ``path`` through ``write(file)`` on a temporary file in the same folder, then rename it.

    The old file (if any) stays whole until the new one is complete: an exception, an
    interruption or a full disk leaves it untouched and removes the temporary file.
    The file gets the mode of :func:`output_mode`.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = output_mode(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb" if binary else "w", **({} if binary else {"encoding": "utf-8"})) as f:
            os.fchmod(f.fileno(), mode)
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
