"""YAML reading (with the line of every key) and writing of configs.

YAML dialect: PyYAML's safe loader, with two changes: ``1e-3`` (no dot) is a float, as in
YAML 1.2 and every other language, not the string YAML 1.1 makes of it; and a key repeated
in one mapping is an error instead of silently keeping the last value. Configs are written
with block mappings and flow lists of numbers (``kv: [5.0, 2.0]``).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from impactpb.config.keys import KeyPath
from impactpb.errors import InputError

__all__ = ["dump_yaml", "parse_yaml", "parse_yaml_value", "read_config_file"]


class _ConfigLoader(yaml.SafeLoader):
    """Safe loader with YAML 1.2 floats (``1e-3``) and duplicate keys rejected."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        """Build a mapping, refusing a key given twice."""
        seen: dict[Any, yaml.Node] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                duplicate = key in seen
            except TypeError:  # an unhashable key: the base class reports it
                break
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping",
                    node.start_mark,
                    f"found the key {key!r} twice",
                    key_node.start_mark,
                )
            seen[key] = key_node
        return super().construct_mapping(node, deep=deep)


_ConfigLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


class _ConfigDumper(yaml.SafeDumper):
    """Block mappings, flow lists of numbers: ``kv: [5.0, 2.0]``."""


def _represent_list(dumper: yaml.SafeDumper, data: list[Any]) -> yaml.Node:
    """A list of scalars (or of lists of scalars) in flow style, others in block style."""
    flat = all(not isinstance(x, (list, dict)) for x in data)
    nested_flat = all(
        isinstance(x, list) and all(not isinstance(y, (list, dict)) for y in x) for x in data
    )
    return dumper.represent_sequence(
        "tag:yaml.org,2002:seq", data, flow_style=bool(data) and (flat or nested_flat)
    )


def _represent_dict(dumper: yaml.SafeDumper, data: dict[Any, Any]) -> yaml.Node:
    """A mapping in block style, keys in insertion order."""
    return dumper.represent_mapping("tag:yaml.org,2002:map", data.items(), flow_style=False)


_ConfigDumper.add_representer(list, _represent_list)
_ConfigDumper.add_representer(dict, _represent_dict)


def dump_yaml(data: Any) -> str:
    """Write config data as YAML (block mappings, flow lists of numbers, keys in order)."""
    return yaml.dump(
        data, Dumper=_ConfigDumper, sort_keys=False, width=100, allow_unicode=True
    )


def parse_yaml_value(text: str) -> Any:
    """Parse one YAML value (a ``--set`` value: scalar or flow list) in the config dialect.

    Raises:
        yaml.YAMLError: ``text`` is not valid YAML.
    """
    return yaml.load(text, Loader=_ConfigLoader)  # noqa: S506 - a SafeLoader subclass


def _yaml_error(err: yaml.YAMLError, where: str) -> InputError:
    """One-line description of a YAML error, with the line and column."""
    mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
    problem = getattr(err, "problem", None) or str(err).splitlines()[0]
    context = getattr(err, "context", None)
    text = f"{problem} ({context})" if context and "mapping" not in problem else problem
    text = " ".join(str(text).split())
    if mark is not None:
        return InputError(
            f"{where}, line {mark.line + 1}, column {mark.column + 1}: invalid YAML: {text}"
        )
    return InputError(f"{where}: invalid YAML: {text}")


def _key_lines(node: yaml.Node | None) -> dict[KeyPath, int]:
    """The line (1-based) of every mapping key and list item under a composed node."""
    lines: dict[KeyPath, int] = {}

    def walk(n: yaml.Node | None, path: KeyPath) -> None:
        if isinstance(n, yaml.MappingNode):
            for k, v in n.value:
                if isinstance(k, yaml.ScalarNode):
                    key_path = (*path, k.value)
                    lines[key_path] = k.start_mark.line + 1
                    walk(v, key_path)
        elif isinstance(n, yaml.SequenceNode):
            for i, v in enumerate(n.value):
                lines[(*path, i)] = v.start_mark.line + 1
                walk(v, (*path, i))

    walk(node, ())
    return lines


def parse_yaml(text: str, where: str) -> tuple[Any, dict[KeyPath, int]]:
    """Parse YAML text; also return the line (1-based) of every key and list item.

    Args:
        text: The YAML document.
        where: The file's name, for messages.

    Returns:
        The data and ``{(key, ...): line}``.

    Raises:
        InputError: ``text`` is not valid YAML (the message names the line and column).
    """
    try:
        node = yaml.compose(text, Loader=_ConfigLoader)
        data = yaml.load(text, Loader=_ConfigLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as err:
        raise _yaml_error(err, where) from err
    return data, _key_lines(node)


def _read_text(p: Path) -> str:
    """The text of the config file ``p``, or an InputError saying why it cannot be read."""
    if not p.exists():
        raise InputError(f"{p}: no such config file")
    if p.is_dir():
        raise InputError(f"{p}: is a directory, expected a YAML config file")
    try:
        return p.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise InputError(f"{p}: not a UTF-8 text file ({err.reason} at byte {err.start})") from err
    except OSError as err:
        raise InputError(f"{p}: cannot read the config file: {err.strerror or err}") from err


def read_config_file(path: str | Path) -> tuple[dict[str, Any], dict[KeyPath, int]]:
    """Read a YAML config file into a raw mapping.

    Args:
        path: The config file.

    Returns:
        The raw mapping and the line of each key ``{(key, ...): line}``.

    Raises:
        InputError: The file is missing or unreadable, is not valid YAML, or its top level
            is not a mapping.
    """
    p = Path(path)
    data, lines = parse_yaml(_read_text(p), str(p))
    if data is None:
        raise InputError(f"{p}: the config file is empty")
    if not isinstance(data, dict):
        raise InputError(
            f"{p}: expected a mapping of sections (robot, surface, ...) at the top level, "
            f"got a {type(data).__name__}"
        )
    return data, lines
