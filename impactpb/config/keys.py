"""Key paths of a raw config and where each key was written.

A key path is a tuple of mapping keys and list indices, ``('initial', 'dq', 0)``, written
``initial.dq[0]`` (or ``initial.dq.0``) in messages and ``--set`` overrides. The *origins*
of a config map key paths to where they were written: ``"paper.yaml, line 12"`` or
``"from --set"``, so that a message can point at the bad value.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping

from impactpb.errors import ConfigError, InputError

__all__ = [
    "KeyPath",
    "dotted",
    "file_origins",
    "locate",
    "mark_overridden",
    "origin_of",
    "split_key",
]

KeyPath = tuple[str | int, ...]
"""A location in the raw config: keys and list indices."""

_TOKEN_RE = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def split_key(key: str) -> KeyPath:
    """``controller.kv`` → ('controller', 'kv'); ``initial.dq[0]`` / ``initial.dq.0`` too.

    The keys of ``batch.vary`` are themselves dotted config keys (``initial.dq``), so
    ``batch.vary.initial.dq.uniform`` is ('batch', 'vary', 'initial.dq', 'uniform').

    Args:
        key: A dotted key, as given to ``--set``.

    Returns:
        The key path; digit-only parts are list indices.

    Raises:
        InputError: The key is empty, malformed, or does not start with a section name.
    """
    key = key.strip()
    if not key:
        raise InputError("--set: empty key (expected key=value, e.g. sim.duration=5)")
    parts: list[str | int] = []
    pos = 0
    for m in _TOKEN_RE.finditer(key):
        between = key[pos : m.start()]
        if between not in ("", "."):
            raise InputError(f"--set {key}: malformed key")
        if m.group(1) is not None:
            token = m.group(1)
            parts.append(int(token) if token.isdigit() else token)
        else:
            parts.append(int(m.group(2)))
        pos = m.end()
    if key[pos:] or key.endswith(".") or key.startswith("."):
        raise InputError(f"--set {key}: malformed key")
    if not isinstance(parts[0], str):
        raise InputError(f"--set {key}: the key must start with a section name")
    if parts[:3] == ["batch", "vary", "initial"] and len(parts) > 3 and isinstance(parts[3], str):
        parts[2:4] = [f"initial.{parts[3]}"]
    return tuple(parts)


def dotted(path: KeyPath) -> str:
    """('surface', 'parts', 0, 'radius') → 'surface.parts[0].radius'."""
    text = ""
    for p in path:
        text += f"[{p}]" if isinstance(p, int) else (f".{p}" if text else str(p))
    return text


def file_origins(lines: Mapping[KeyPath, int], where: str) -> dict[KeyPath, str]:
    """The origins of the keys read from a file: ``{path: "<where>, line <line>"}``.

    Args:
        lines: The line (1-based) of each key path in the file.
        where: The file's name, as shown in messages.

    Returns:
        The origins.
    """
    return {path: f"{where}, line {line}" for path, line in lines.items()}


def mark_overridden(origins: dict[KeyPath, str], paths: Iterable[KeyPath]) -> None:
    """Record in place that ``paths`` (and everything under them) come from ``--set``."""
    for path in paths:
        for p in list(origins):
            if p[: len(path)] == path:
                del origins[p]
        origins[path] = "from --set"


def origin_of(origins: Mapping[KeyPath, str], path: KeyPath) -> str | None:
    """Where the value at ``path`` (or its nearest written parent) came from."""
    for k in range(len(path), 0, -1):
        origin = origins.get(tuple(path[:k]))
        if origin is not None:
            return origin
    return None


def locate(err: ConfigError, origins: Mapping[KeyPath, str]) -> ConfigError:
    """``err`` with where its field was written appended, when known and not yet said.

    Args:
        err: An error naming a config field (``controller.kv``).
        origins: Where each key was written.

    Returns:
        A new error with ``(paper.yaml, line 12)`` or ``(from --set)`` appended, or ``err``
        itself when its field has no known origin or the message already gives it.
    """
    try:
        path = split_key(err.field) if err.field else ()
    except InputError:
        return err
    origin = origin_of(origins, path)
    if not origin or origin in err.message:
        return err
    return ConfigError(err.field, f"{err.message} ({origin})")
