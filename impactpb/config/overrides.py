"""``--set key=value`` overrides of a raw config, applied before validation.

``key`` is a dotted path (``controller.kv``, ``initial.dq[0]`` or ``initial.dq.0`` for a list
element, ``batch.vary.initial.dq.uniform`` for a varied key's distribution) and ``value``
is parsed as a YAML scalar or flow list (``[5, 2]``, ``null``, ``1e-3``). They are applied
to the raw mapping before validation, so an override is validated exactly like the file;
paths set by an override are relative to the config file too. One convenience:
``--set controller.type=pd`` on a repetitive config drops the file's ``alpha`` and ``beta``
(parameters the new type does not take) instead of reporting them as unknown keys.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import yaml

from impactpb.config.keys import KeyPath, dotted, split_key
from impactpb.config.schema_control import CONTROLLER_TYPES
from impactpb.config.yaml_io import parse_yaml_value
from impactpb.errors import ConfigError, InputError

__all__ = ["apply_overrides", "drop_other_controller_keys", "parse_overrides"]


def parse_overrides(items: Iterable[str]) -> list[tuple[KeyPath, Any]]:
    """Parse ``key=value`` overrides (values as YAML scalars or flow lists).

    Args:
        items: Strings such as ``"sim.duration=5"``, ``"controller.kv=[5, 2]"``.

    Returns:
        ``[(path, value), ...]`` in the given order.

    Raises:
        InputError: An item has no ``=``, a malformed key, or a value that is not YAML.
    """
    out: list[tuple[KeyPath, Any]] = []
    for item in items:
        if "=" not in item:
            raise InputError(f"--set {item}: expected key=value, e.g. sim.duration=5")
        key, text = item.split("=", 1)
        path = split_key(key)
        try:
            value = parse_yaml_value(text) if text.strip() else None
        except yaml.YAMLError as err:
            raise InputError(
                f"--set {key}: the value {text!r} is not valid YAML "
                f"({getattr(err, 'problem', None) or 'syntax error'})"
            ) from err
        out.append((path, value))
    return out


def _container_of(data: dict[str, Any], path: KeyPath) -> Any:
    """The mapping or list that holds ``path[-1]``, creating missing mappings on the way.

    Raises:
        ConfigError: The path goes through a value that is neither a mapping nor a list,
            or a list index is out of range.
    """
    node: Any = data
    for i, key in enumerate(path[:-1]):
        here = dotted(path[: i + 1])
        if isinstance(node, dict):
            if node.get(key) is None:
                node[key] = {}
            elif not isinstance(node[key], (dict, list)):
                raise ConfigError(here, f"--set {dotted(path)}: {here} is a "
                                        f"{type(node[key]).__name__}, not a mapping")
            node = node[key]
        elif isinstance(node, list) and isinstance(key, int):
            if not 0 <= key < len(node):
                raise ConfigError(here, f"--set: index {key} out of range (the list has "
                                        f"{len(node)} items)")
            node = node[key]
        else:
            raise ConfigError(here, f"--set {dotted(path)}: {dotted(path[:i])} is not "
                                    "a mapping")
    return node


def _set(data: dict[str, Any], path: KeyPath, value: Any) -> None:
    """Set the value at ``path`` in place (a mapping key, or an existing list element)."""
    node = _container_of(data, path)
    last = path[-1]
    if isinstance(node, dict):
        node[last] = value
    elif isinstance(node, list) and isinstance(last, int):
        if not 0 <= last < len(node):
            raise ConfigError(dotted(path), f"--set: index {last} out of range (the list "
                                            f"has {len(node)} items)")
        node[last] = value
    else:
        raise ConfigError(dotted(path), f"--set: {dotted(path[:-1])} is not a mapping")


def apply_overrides(
    raw: Mapping[str, Any], overrides: Iterable[tuple[KeyPath, Any]]
) -> dict[str, Any]:
    """Return a deep copy of ``raw`` with the overrides set.

    Missing intermediate mappings are created (an unknown key is then reported by the
    schema); a list element can be replaced by index.

    Args:
        raw: The raw config mapping.
        overrides: ``[(path, value), ...]`` as returned by :func:`parse_overrides`.

    Returns:
        The new mapping.

    Raises:
        ConfigError: A path goes through a value that is neither a mapping nor a list, or
            a list index is out of range.
    """
    data: dict[str, Any] = copy.deepcopy(dict(raw))
    for path, value in overrides:
        _set(data, path, value)
    return data


def drop_other_controller_keys(
    raw: dict[str, Any], parsed: Sequence[tuple[KeyPath, Any]]
) -> None:
    """After ``--set controller.type=T``, drop the file's parameters that T does not take.

    So ``--set controller.type=pd`` works on a repetitive config (its ``alpha``, ``beta``
    are dropped). Keys given by ``--set`` themselves are kept, and so still checked.

    Args:
        raw: The raw config with the overrides applied; changed in place.
        parsed: The overrides, as returned by :func:`parse_overrides`.
    """
    if not any(path == ("controller", "type") for path, _ in parsed):
        return
    section = raw.get("controller")
    if not isinstance(section, dict) or not isinstance(section.get("type"), str):
        return
    model = CONTROLLER_TYPES.get(section["type"])
    if model is None:
        return
    explicit = {path[1] for path, _ in parsed if len(path) >= 2 and path[0] == "controller"}
    for key in list(section):
        if key not in model.model_fields and key not in explicit:
            del section[key]
