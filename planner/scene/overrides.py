"""Numbers of a scene file replaced by key path (``robots.tripod_a.base.translation[0]``), as design studies vary them.

A key path names a number of the scene file's TOML: dotted keys, a key with dots written
in double quotes (``robots.tripod_a.limits."leg1_p.z"[1]``), list entries by ``[index]``;
``robots.NAME`` and ``obstacles.NAME`` pick an entry of ``[[robots]]`` / ``[[obstacles]]``
by its name. A pose's ``translation`` or ``rotation`` that the file leaves out (its
default ``[0, 0, 0]``) may be set too.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Mapping
from typing import Any

from ..exceptions import SceneError

_SEGMENT = re.compile(r'(?:"([^"]*)"|([A-Za-z0-9_\-]+))((?:\[\d+\])*)')
_DEFAULT_LISTS = {"translation": [0.0, 0.0, 0.0], "rotation": [0.0, 0.0, 0.0]}
"""Lists a scene file may leave out, with their default, which an override may still set."""
NAMED_LISTS = ("robots", "obstacles")
"""Arrays of tables whose entries a key path picks by name."""


def parse_key_path(path: str) -> list[str | int]:
    """``robots.a.limits."leg1_p.z"[1]`` -> ``["robots", "a", "limits", "leg1_p.z", 1]``.

    Raises:
        SceneError: for a path that is not dotted keys with optional ``[index]`` suffixes.
    """
    parts: list[str | int] = []
    pos = 0
    while True:
        m = _SEGMENT.match(path, pos)
        if m is None or m.end() == pos:
            raise SceneError(f"bad key path {path!r} at character {pos}: expected a key (letters, digits, _ or -, "
                             f"or a \"quoted key\") followed by optional [index]; e.g. "
                             f"robots.NAME.base.translation[0]")
        parts.append(m.group(1) if m.group(1) is not None else m.group(2))
        parts.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(3)))
        pos = m.end()
        if pos == len(path):
            return parts
        if path[pos] != ".":
            raise SceneError(f"bad key path {path!r} at character {pos}: expected '.' or the end, got {path[pos]!r}")
        pos += 1


def _step(node: Any, part: str | int, parent: str | int | None, path: str, create: bool) -> Any:
    """The child ``part`` of ``node`` (an entry of robots/obstacles by name when ``parent`` is one of those)."""
    if isinstance(node, list) and isinstance(part, str) and parent in NAMED_LISTS:
        for entry in node:
            if isinstance(entry, dict) and entry.get("name") == part:
                return entry
        names = [e.get("name") for e in node if isinstance(e, dict)]
        raise SceneError(f"key path {path!r}: no {parent[:-1]} named {part!r}; {parent}: {', '.join(map(str, names))}")
    if isinstance(node, list) and isinstance(part, int):
        if part >= len(node):
            raise SceneError(f"key path {path!r}: index [{part}] past the end of a list of {len(node)}")
        return node[part]
    if isinstance(node, dict) and isinstance(part, str):
        if part not in node:
            if not create:
                raise SceneError(f"key path {path!r}: no key {part!r} here; keys: {', '.join(sorted(node)) or 'none'}")
            node[part] = copy.deepcopy(_DEFAULT_LISTS.get(part, {}))
        return node[part]
    raise SceneError(f"key path {path!r}: cannot take {part!r} of a {type(node).__name__}")


def set_number(data: dict, path: str, value: float) -> None:
    """Replace the number at key path ``path`` of scene data ``data`` (parsed TOML) by ``value``, in place.

    Raises:
        SceneError: when the path leads to no number of the file (the message says where it stops).
    """
    parts = parse_key_path(path)
    node: Any = data
    parent: str | int | None = None
    for part in parts[:-1]:
        node, parent = _step(node, part, parent, path, create=True), part
    last = parts[-1]
    if isinstance(node, list) and isinstance(last, int) and last < len(node) or \
            isinstance(node, dict) and isinstance(last, str) and last in node:
        old = node[last]
        if isinstance(old, bool) or not isinstance(old, int | float):
            raise SceneError(f"key path {path!r} leads to {old!r:.60}, not a number")
        node[last] = float(value)
        return
    _step(node, last, parent, path, create=False)  # raises with what is there instead
    raise SceneError(f"key path {path!r} leads to no number")  # pragma: no cover - _step raised


def with_numbers(data: dict, values: Mapping[str, float]) -> dict:
    """A deep copy of scene data ``data`` with the numbers at the key paths of ``values`` replaced."""
    out = copy.deepcopy(data)
    for path, value in values.items():
        set_number(out, path, value)
    return out
