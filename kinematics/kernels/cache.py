"""Disk cache of the generated kernel modules: keys, trusted files, import.

The generated file and its numba cache live in ``$PARAKIN_CACHE/kernels/<key>/`` (default
``~/.cache/parakin/kernels/<key>/``) where ``key`` is the sha256 of the mechanism's
content, the generator version, the sources that shape the generated code
(:data:`MODEL_SOURCES`) and the numba and sympy versions. A ``meta.json`` next to it
records the sha256 of the generated source; a file that is missing, unreadable, garbled
or whose hash does not match is regenerated, never trusted.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import json
import logging
import os
import pickle
import shutil
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numba
import sympy as sp

from ..exceptions import KinematicsError
from .generator import GENERATOR, GENERATOR_VERSION, generate_source
from .structure import build_structure

_log = logging.getLogger(__name__)

MODEL_SOURCES = (
    "kernels/layout.py", "kernels/numerics.py", "kernels/structure.py", "kernels/reference.py",
    "kernels/generator.py", "model/symbolic.py", "rotations.py", "description/topology.py",
    "analysis/mobility.py", "analysis/assembly.py", "analysis/elimination.py", "analysis/singularity.py",
)
"""Modules (relative to the kinematics package) whose source shapes a generated file or the
compiled code it calls: any change to them gives a new key."""


def cache_root() -> Path:
    """``$PARAKIN_CACHE/kernels`` or ``~/.cache/parakin/kernels``."""
    base = os.environ.get("PARAKIN_CACHE")
    root = Path(base) if base else Path.home() / ".cache" / "parakin"
    return root / "kernels"


def _model_sources_hash() -> str:
    h = hashlib.sha256()
    package = Path(__file__).parent.parent
    for name in MODEL_SOURCES:
        h.update(name.encode())
        h.update((package / name).read_bytes())
    return h.hexdigest()


def cache_key(mechanism) -> str:
    """sha256 of the mechanism's content, the generator version, the sources that build the
    model and the kernels (:data:`MODEL_SOURCES`), and the numba and sympy versions."""
    h = hashlib.sha256()
    for part in (repr(mechanism), GENERATOR_VERSION, _model_sources_hash(), numba.__version__,
                 sp.__version__):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()


def _write_atomic(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _module_name(name: str, key: str) -> str:
    safe = "".join(ch if ch.isalnum() else "_" for ch in name)
    return f"pk_{safe}_{key[:16]}"


@dataclass(frozen=True)
class CacheState:
    """How a kernel module was obtained."""

    directory: Path
    """The key directory holding the module, meta.json and numba's cache."""
    module_file: Path
    rebuilt: bool
    """True when the source was (re)generated in this process."""
    reason: str
    """Why it was (re)generated, or "cache hit"."""


def _check_cache(directory: Path, module_file: Path, key: str) -> str | None:
    """None when the cached source can be trusted, else the reason it cannot."""
    meta_file = directory / "meta.json"
    try:
        meta = json.loads(meta_file.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return "no cached kernels"
    except (OSError, UnicodeDecodeError, ValueError) as e:
        return f"meta.json unreadable or garbled ({e})"
    if not isinstance(meta, dict) or meta.get("key") != key or meta.get("generator_version") != GENERATOR_VERSION:
        return "meta.json does not describe this mechanism and generator"
    try:
        data = module_file.read_bytes()
    except OSError as e:
        return f"kernel module unreadable ({e})"
    if hashlib.sha256(data).hexdigest() != meta.get("source_sha256"):
        return "kernel module does not match its recorded sha256"
    return _check_numba_index(directory)


def _check_numba_index(directory: Path) -> str | None:
    """numba's index files must unpickle (a garbled one would crash numba)."""
    pyc = directory / "__pycache__"
    if not pyc.is_dir():
        return None
    for index in pyc.glob("*.nbi"):
        try:
            with open(index, "rb") as fh:
                pickle.load(fh)
                pickle.loads(fh.read())
        except Exception as e:  # noqa: BLE001 - any failure means "do not trust"
            return f"numba cache index {index.name} garbled ({type(e).__name__})"
    return None


def prepare_module(model, analysis_fn: Callable[[], object], cache_dir: Path | None = None) -> CacheState:
    """Make sure a trusted kernel module for ``model`` exists on disk; (re)generate it if not."""
    key = cache_key(model.mechanism)
    root = cache_root() if cache_dir is None else Path(cache_dir)
    directory = root / key
    module_file = directory / f"{_module_name(model.mechanism.name, key)}.py"
    reason = _check_cache(directory, module_file, key)
    if reason is None:
        return CacheState(directory, module_file, False, "cache hit")
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise KinematicsError(
            f"cannot create the kernel cache directory {str(directory)!r} ({e}); set "
            f"PARAKIN_CACHE to a writable directory"
        ) from e
    _log.info("compiling the kinematic kernels of %s (once; cached in %s)", model.mechanism.name, directory)
    structure = build_structure(model, analysis_fn())
    source = generate_source(model, structure, key)
    shutil.rmtree(directory / "__pycache__", ignore_errors=True)
    data = source.encode("utf-8")
    _write_atomic(module_file, data)
    meta = {
        "key": key,
        "generator": GENERATOR,
        "generator_version": GENERATOR_VERSION,
        "numba": numba.__version__,
        "sympy": sp.__version__,
        "robot": model.mechanism.name,
        "robot_file": model.mechanism.source,
        "module": module_file.name,
        "source_sha256": hashlib.sha256(data).hexdigest(),
    }
    _write_atomic(directory / "meta.json", json.dumps(meta, indent=2).encode("utf-8"))
    return CacheState(directory, module_file, True, reason)


def _import_file(path: Path) -> ModuleType:
    name = path.stem
    loaded = sys.modules.get(name)
    if loaded is not None and getattr(loaded, "__file__", None) == str(path):
        # the module name carries the key: same name, same (verified) content
        return loaded
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise KinematicsError(f"cannot import kernel module {str(path)!r}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return module


def load_module(
    model, analysis_fn: Callable[[], object], cache_dir: Path | None = None
) -> tuple[ModuleType, CacheState]:
    """The imported kernel module of ``model`` and how it was obtained.

    A cached module that does not import is not trusted: its directory is removed and the
    module generated again, once; a fresh module that still does not import is an error.
    """
    state = prepare_module(model, analysis_fn, cache_dir)
    try:
        return _import_file(state.module_file), state
    except Exception as e:  # noqa: BLE001 - a module that does not import is not trusted
        first_error = e
    shutil.rmtree(state.directory, ignore_errors=True)
    state = prepare_module(model, analysis_fn, cache_dir)
    try:
        module = _import_file(state.module_file)
    except Exception as e2:
        raise KinematicsError(
            f"generated kernel module {str(state.module_file)!r} does not import: {e2}"
        ) from e2
    return module, CacheState(state.directory, state.module_file, True,
                              f"cached module did not import ({type(first_error).__name__})")
