"""One-line messages for schema errors: the field, what was expected, where it was written.

A pydantic :class:`~pydantic.ValidationError` becomes one
:class:`~impactpb.errors.ConfigError` naming the first failing field by its config path
(the union tags pydantic inserts in locations are dropped), with a short message
(``expected a number, got 'a'``; ``unknown key (did you mean 'kv'? allowed: ...)``), where
the value came from (``(paper.yaml, line 12)`` or ``(from --set)``) and how many other
errors there are.
"""

from __future__ import annotations

import difflib
import typing
from collections.abc import Mapping, Sequence
from typing import Any

from pydantic import BaseModel, ValidationError

from impactpb.config.keys import KeyPath, dotted, origin_of
from impactpb.config.schema import MODEL_TAGS, SCHEMA_TAGS, ExperimentConfig
from impactpb.errors import ConfigError

__all__ = ["error_message", "schema_error"]

_TYPE_WORDS = {
    "float": "a number",
    "int": "an integer",
    "bool": "true or false",
    "string": "a string",
    "list": "a list",
    "dict": "a mapping",
    "model": "a mapping",
}
"""How each pydantic type-error prefix names the expected type."""

_BOUNDS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
           "less_than_equal": "<="}
"""The comparison of each pydantic bound-error type."""


def _short(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to ``limit`` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _display_path(loc: Sequence[str | int], raw: Any) -> KeyPath:
    """Drop the union tags pydantic inserts in error locations (they are not config keys)."""
    out: list[str | int] = []
    node = raw
    for el in loc:
        if isinstance(node, dict) and el in node:
            node = node[el]
            out.append(el)
        elif isinstance(node, list) and isinstance(el, int) and 0 <= el < len(node):
            node = node[el]
            out.append(el)
        elif isinstance(el, str) and el in SCHEMA_TAGS:
            continue
        else:
            out.append(el)
            node = None
    return tuple(out)


def _unwrap(tp: Any) -> list[Any]:
    """The candidate types behind Annotated / Optional / Union."""
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        return _unwrap(typing.get_args(tp)[0])
    if origin is typing.Union or type(tp).__name__ == "UnionType":
        out: list[Any] = []
        for arg in typing.get_args(tp):
            if arg is not type(None):
                out.extend(_unwrap(arg))
        return out
    return [tp]


def _step(candidates: list[Any], el: str | int) -> list[Any]:
    """The types found one location element ``el`` below the ``candidates`` types."""
    nxt: list[Any] = []
    for tp in candidates:
        for c in _unwrap(tp):
            if isinstance(c, type) and issubclass(c, BaseModel):
                if isinstance(el, str) and el in c.model_fields:
                    nxt.append(c.model_fields[el].annotation)
            elif typing.get_origin(c) is list and isinstance(el, int):
                nxt.append(typing.get_args(c)[0])
            elif typing.get_origin(c) is dict and isinstance(el, str):
                nxt.append(typing.get_args(c)[1])
    return nxt


def _model_at(loc: Sequence[str | int]) -> type[BaseModel] | None:
    """The schema model at a (pydantic) error location, to list its allowed keys."""
    candidates: list[Any] = [ExperimentConfig]
    for el in loc:
        if isinstance(el, str) and el in MODEL_TAGS:
            candidates = [MODEL_TAGS[el]]
            continue
        candidates = _step(candidates, el)
        if not candidates:
            return None
    models = [
        c
        for tp in candidates
        for c in _unwrap(tp)
        if isinstance(c, type) and issubclass(c, BaseModel)
    ]
    return models[0] if len(models) == 1 else None


def _unknown_key_message(loc: Sequence[str | int]) -> str:
    """``unknown key (did you mean 'kv'? allowed: ...)`` for an extra key at ``loc``."""
    model = _model_at(loc[:-1])
    key = str(loc[-1]) if loc else "?"
    if model is None:
        return "unknown key"
    allowed = list(model.model_fields)
    close = difflib.get_close_matches(key, allowed, n=1)
    hint = f"did you mean {close[0]!r}? " if close else ""
    return f"unknown key ({hint}allowed: {', '.join(allowed)})"


def _length_message(kind: str, ctx: Mapping[str, Any]) -> str:
    """The message of a ``too_short`` / ``too_long`` error."""
    lo, hi = ctx.get("min_length"), ctx.get("max_length")
    got = ctx.get("actual_length")
    if kind == "too_short" and (hi is None or hi != lo):
        return f"expected at least {lo} items, got {got}"
    if kind == "too_long" and lo is None:
        return f"expected at most {hi} items, got {got}"
    return f"expected {lo if kind == 'too_short' else hi} values, got {got}"


def _type_message(kind: str, value: Any) -> str | None:
    """The message of a wrong-type error (``expected a number, got 'a'``), else None."""
    for prefix, word in _TYPE_WORDS.items():
        if kind.startswith(prefix + "_") and kind.endswith(("_type", "_parsing", "_from_float")):
            if kind == "int_from_float":
                return f"expected an integer, got {_short(value)}"
            return f"expected {word}, got {_short(value)}"
    if kind == "model_attributes_type":
        return f"expected a mapping, got {_short(value)}"
    if kind == "finite_number":
        return f"expected a finite number, got {_short(value)}"
    return None


def _union_tag_message(kind: str, ctx: Mapping[str, Any]) -> str:
    """The message of a missing or unknown ``type`` of a tagged union."""
    expected = str(ctx.get("expected_tags", "")).replace("'", "")
    if kind == "union_tag_not_found":
        return f"missing 'type' (one of: {expected})"
    return f"unknown type {ctx.get('tag')!r} (expected one of: {expected})"


def error_message(err: Mapping[str, Any]) -> str:
    """A short human message for one pydantic error (an item of ``ValidationError.errors()``).

    Args:
        err: The error: ``type``, ``loc``, ``msg``, ``input`` and ``ctx``.

    Returns:
        The message, without the field name.
    """
    kind = str(err.get("type", ""))
    ctx = err.get("ctx") or {}
    value = err.get("input")
    if kind == "missing":
        return "missing (required)"
    if kind == "extra_forbidden":
        return _unknown_key_message(err.get("loc", ()))
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        return _union_tag_message(kind, ctx)
    if kind == "literal_error":
        return f"expected {ctx.get('expected')}, got {_short(value)}"
    typed = _type_message(kind, value)
    if typed is not None:
        return typed
    if kind in _BOUNDS:
        limit = next(iter(ctx.values())) if ctx else "?"
        return f"expected a value {_BOUNDS[kind]} {limit}, got {_short(value)}"
    if kind in ("too_short", "too_long"):
        return _length_message(kind, ctx)
    msg = str(err.get("msg", kind))
    for prefix in ("Value error, ", "Assertion failed, "):
        if msg.startswith(prefix):
            msg = msg[len(prefix) :]
    return msg


def _misspelled_required(errors: Sequence[Mapping[str, Any]]) -> Mapping[str, Any] | None:
    """The unknown key that is a misspelling of a missing required sibling, if any.

    ``kpp:`` for ``kp:`` or ``controler:`` for ``controller:`` gives two errors, the
    required key missing and the unknown key; the unknown key's message is the useful one
    (its did-you-mean and the line it was written on), so it is reported first.
    """
    missing: dict[tuple[Any, ...], list[str]] = {}
    for e in errors:
        loc = tuple(e.get("loc", ()))
        if e.get("type") == "missing" and loc and isinstance(loc[-1], str):
            missing.setdefault(loc[:-1], []).append(loc[-1])
    for e in errors:
        loc = tuple(e.get("loc", ()))
        if e.get("type") != "extra_forbidden" or not loc or not isinstance(loc[-1], str):
            continue
        if difflib.get_close_matches(loc[-1], missing.get(loc[:-1], []), n=1):
            return e
    return None


def schema_error(
    err: ValidationError, raw: Any, origins: Mapping[KeyPath, str]
) -> ConfigError:
    """The one-line ConfigError of a failed schema validation (its first error).

    Args:
        err: The pydantic error.
        raw: The raw mapping that was validated (to tell config keys from union tags).
        origins: Where each key was written (:mod:`impactpb.config.keys`).

    Returns:
        The error, naming the field, with its origin and the count of further errors.
    """
    errors = err.errors(include_url=False)
    first = _misspelled_required(errors) or errors[0]
    path = _display_path(first["loc"], raw)
    if first["type"] in ("union_tag_invalid", "union_tag_not_found"):
        path = (*path, "type")
    message = error_message(first)
    origin = origin_of(origins, path)
    if origin:
        message += f" ({origin})"
    if len(errors) > 1:
        message += f" [+{len(errors) - 1} more error{'s' if len(errors) > 2 else ''}]"
    return ConfigError(dotted(path), message)
