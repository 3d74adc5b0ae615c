"""Experiments from YAML configs: load, validate, build, run (``docs/architecture.md``).

An :class:`Experiment` is a validated config (:class:`~impactpb.config_schema.ExperimentConfig`)
whose paths are absolute and whose defaults are explicit. :meth:`Experiment.build` turns it
into the inspectable parts (:class:`BuiltExperiment`: robot, surface, plant, reference design,
controller, initial state, settings) and checks everything that needs the robot: the number
of joints of every vector, the reference design, and that the initial tip is not inside the
surface. :meth:`Experiment.run` simulates it. :meth:`Experiment.to_yaml` writes the resolved
config, which reproduces the run bit for bit.

Every problem in a config is an :class:`~impactpb.errors.InputError` whose one-line message
names the field (``controller.kv: expected 2 values for a 2-joint robot, got 3``) or the
file (``paper.yaml, line 4: invalid YAML: ...``); schema errors also say where the value
came from (``(paper.yaml, line 12)`` or ``(from --set)``).

YAML dialect: PyYAML's safe loader, with two changes: ``1e-3`` (no dot) is a float, as in
YAML 1.2 and every other language, not the string YAML 1.1 makes of it; and a key repeated
in one mapping is an error instead of silently keeping the last value.

Overrides (``--set key=value``): ``key`` is a dotted path (``controller.kv``,
``initial.dq[0]`` or ``initial.dq.0`` for a list element) and ``value`` is parsed as a YAML
scalar or flow list (``[5, 2]``, ``null``, ``1e-3``). They are applied to the raw mapping
before validation, so an override is validated exactly like the file; paths set by an
override are relative to the config file too. One convenience: ``--set controller.type=pd``
on a repetitive config drops the file's ``alpha`` and ``beta`` (parameters the new type does
not take) instead of reporting them as unknown keys.

Pinocchio-heavy modules (robot, reference, sim) are imported inside the methods that need
them, so importing this module (and starting the CLI) stays fast.
"""

from __future__ import annotations

import copy
import difflib
import re
import typing
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from pydantic import BaseModel, ValidationError

from impactpb.config_schema import (
    BATCH_VARIABLE_KEYS,
    MODEL_TAGS,
    SCHEMA_TAGS,
    CubicReferenceConfig,
    ExperimentConfig,
    NoControllerConfig,
    PDControllerConfig,
    PhiHatRestitution,
    RepetitiveControllerConfig,
)
from impactpb.errors import (
    ConfigError,
    InputError,
    PenetrationError,
    ReferenceError,
    UnknownShippedFileError,
    URDFError,
)

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.control import Controller
    from impactpb.reference import DesignedReference, Reference
    from impactpb.robot import Robot
    from impactpb.sim import InitialState, Plant, SimSettings, Trajectory
    from impactpb.surfaces import Surface

__all__ = [
    "BuiltExperiment",
    "Experiment",
    "apply_overrides",
    "load_experiment",
    "parse_overrides",
    "read_config_file",
    "resolve_config",
]

FloatArray = np.ndarray[Any, np.dtype[np.float64]]
Path_ = tuple[str | int, ...]
"""A location in the raw config: keys and list indices."""

ProgressCallback = Callable[..., Any]
"""Whatever :func:`impactpb.sim.simulate` accepts as ``progress``."""


# =============================================================================== YAML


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
    flat = all(not isinstance(x, (list, dict)) for x in data)
    nested_flat = all(
        isinstance(x, list) and all(not isinstance(y, (list, dict)) for y in x) for x in data
    )
    return dumper.represent_sequence(
        "tag:yaml.org,2002:seq", data, flow_style=bool(data) and (flat or nested_flat)
    )


def _represent_dict(dumper: yaml.SafeDumper, data: dict[Any, Any]) -> yaml.Node:
    return dumper.represent_mapping("tag:yaml.org,2002:map", data.items(), flow_style=False)


_ConfigDumper.add_representer(list, _represent_list)
_ConfigDumper.add_representer(dict, _represent_dict)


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


def _parse_yaml(text: str, where: str) -> tuple[Any, dict[Path_, int]]:
    """Parse YAML text; also return the line (1-based) of every key and list item."""
    try:
        node = yaml.compose(text, Loader=_ConfigLoader)
        data = yaml.load(text, Loader=_ConfigLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as err:
        raise _yaml_error(err, where) from err
    lines: dict[Path_, int] = {}

    def walk(n: yaml.Node | None, path: Path_) -> None:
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
    return data, lines


def read_config_file(path: str | Path) -> tuple[dict[str, Any], dict[Path_, int]]:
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
    if not p.exists():
        raise InputError(f"{p}: no such config file")
    if p.is_dir():
        raise InputError(f"{p}: is a directory, expected a YAML config file")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise InputError(f"{p}: not a UTF-8 text file ({err.reason} at byte {err.start})") from err
    except OSError as err:
        raise InputError(f"{p}: cannot read the config file: {err.strerror or err}") from err
    data, lines = _parse_yaml(text, str(p))
    if data is None:
        raise InputError(f"{p}: the config file is empty")
    if not isinstance(data, dict):
        raise InputError(
            f"{p}: expected a mapping of sections (robot, surface, ...) at the top level, "
            f"got a {type(data).__name__}"
        )
    return data, lines


# ========================================================================== overrides

_TOKEN_RE = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def _split_key(key: str) -> Path_:
    """``controller.kv`` → ('controller', 'kv'); ``initial.dq[0]`` / ``initial.dq.0`` too."""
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
    return tuple(parts)


def parse_overrides(items: Iterable[str]) -> list[tuple[Path_, Any]]:
    """Parse ``key=value`` overrides (values as YAML scalars or flow lists).

    Args:
        items: Strings such as ``"sim.duration=5"``, ``"controller.kv=[5, 2]"``.

    Returns:
        ``[(path, value), ...]`` in the given order.

    Raises:
        InputError: An item has no ``=``, a malformed key, or a value that is not YAML.
    """
    out: list[tuple[Path_, Any]] = []
    for item in items:
        if "=" not in item:
            raise InputError(f"--set {item}: expected key=value, e.g. sim.duration=5")
        key, text = item.split("=", 1)
        path = _split_key(key)
        try:
            value = yaml.load(text, Loader=_ConfigLoader) if text.strip() else None  # noqa: S506
        except yaml.YAMLError as err:
            raise InputError(
                f"--set {key}: the value {text!r} is not valid YAML "
                f"({getattr(err, 'problem', None) or 'syntax error'})"
            ) from err
        out.append((path, value))
    return out


def _dotted(path: Path_) -> str:
    """('surface', 'parts', 0, 'radius') → 'surface.parts[0].radius'."""
    text = ""
    for p in path:
        text += f"[{p}]" if isinstance(p, int) else (f".{p}" if text else str(p))
    return text


def apply_overrides(
    raw: Mapping[str, Any], overrides: Iterable[tuple[Path_, Any]]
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
        node: Any = data
        for i, key in enumerate(path[:-1]):
            here = _dotted(path[: i + 1])
            if isinstance(node, dict):
                if node.get(key) is None:
                    node[key] = {}
                elif not isinstance(node[key], (dict, list)):
                    raise ConfigError(here, f"--set {_dotted(path)}: {here} is a "
                                            f"{type(node[key]).__name__}, not a mapping")
                node = node[key]
            elif isinstance(node, list) and isinstance(key, int):
                if not 0 <= key < len(node):
                    raise ConfigError(here, f"--set: index {key} out of range (the list has "
                                            f"{len(node)} items)")
                node = node[key]
            else:
                raise ConfigError(here, f"--set {_dotted(path)}: {_dotted(path[:i])} is not "
                                        "a mapping")
        last = path[-1]
        if isinstance(node, dict):
            node[last] = value
        elif isinstance(node, list) and isinstance(last, int):
            if not 0 <= last < len(node):
                raise ConfigError(_dotted(path), f"--set: index {last} out of range (the list "
                                                 f"has {len(node)} items)")
            node[last] = value
        else:
            raise ConfigError(_dotted(path), f"--set: {_dotted(path[:-1])} is not a mapping")
    return data


# ================================================================ validation messages


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _display_path(loc: Sequence[str | int], raw: Any) -> Path_:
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


def _model_at(loc: Sequence[str | int]) -> type[BaseModel] | None:
    """The schema model at a (pydantic) error location, to list its allowed keys."""
    candidates: list[Any] = [ExperimentConfig]
    for el in loc:
        if isinstance(el, str) and el in MODEL_TAGS:
            candidates = [MODEL_TAGS[el]]
            continue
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
        if not nxt:
            return None
        candidates = nxt
    models = [
        c
        for tp in candidates
        for c in _unwrap(tp)
        if isinstance(c, type) and issubclass(c, BaseModel)
    ]
    return models[0] if len(models) == 1 else None


_TYPE_WORDS = {
    "float": "a number",
    "int": "an integer",
    "bool": "true or false",
    "string": "a string",
    "list": "a list",
    "dict": "a mapping",
    "model": "a mapping",
}


def _message(err: Mapping[str, Any]) -> str:
    """A short human message for one pydantic error."""
    kind = str(err.get("type", ""))
    ctx = err.get("ctx") or {}
    value = err.get("input")
    loc = err.get("loc", ())
    if kind == "missing":
        return "missing (required)"
    if kind == "extra_forbidden":
        model = _model_at(loc[:-1])
        key = str(loc[-1]) if loc else "?"
        if model is None:
            return "unknown key"
        allowed = list(model.model_fields)
        close = difflib.get_close_matches(key, allowed, n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        return f"unknown key ({hint}allowed: {', '.join(allowed)})"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        expected = str(ctx.get("expected_tags", "")).replace("'", "")
        if kind == "union_tag_not_found":
            return f"missing 'type' (one of: {expected})"
        return f"unknown type {ctx.get('tag')!r} (expected one of: {expected})"
    if kind == "literal_error":
        return f"expected {ctx.get('expected')}, got {_short(value)}"
    for prefix, word in _TYPE_WORDS.items():
        if kind.startswith(prefix + "_") and kind.endswith(("_type", "_parsing", "_from_float")):
            if kind == "int_from_float":
                return f"expected an integer, got {_short(value)}"
            return f"expected {word}, got {_short(value)}"
    if kind == "model_attributes_type":
        return f"expected a mapping, got {_short(value)}"
    if kind == "finite_number":
        return f"expected a finite number, got {_short(value)}"
    bounds = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
              "less_than_equal": "<="}
    if kind in bounds:
        limit = next(iter(ctx.values())) if ctx else "?"
        return f"expected a value {bounds[kind]} {limit}, got {_short(value)}"
    if kind in ("too_short", "too_long"):
        lo, hi = ctx.get("min_length"), ctx.get("max_length")
        got = ctx.get("actual_length")
        if kind == "too_short" and (hi is None or hi != lo):
            return f"expected at least {lo} items, got {got}"
        if kind == "too_long" and lo is None:
            return f"expected at most {hi} items, got {got}"
        return f"expected {lo if kind == 'too_short' else hi} values, got {got}"
    msg = str(err.get("msg", kind))
    for prefix in ("Value error, ", "Assertion failed, "):
        if msg.startswith(prefix):
            msg = msg[len(prefix) :]
    return msg


# =========================================================================== experiment


def _resolve_path(value: str, base_dir: Path) -> str:
    p = Path(value).expanduser()
    return str(p if p.is_absolute() else (base_dir / p).resolve())


def _check_lengths(field_name: str, values: Sequence[Any] | None, n: int) -> None:
    if values is not None and len(values) != n:
        raise ConfigError(field_name, f"expected {n} values for a {n}-joint robot, "
                                      f"got {len(values)}")


@dataclass(frozen=True)
class BuiltExperiment:
    """The inspectable parts of an experiment, ready to simulate.

    Attributes:
        experiment: The experiment this was built from.
        robot: The arm (Pinocchio model underneath).
        surface: The struck surface.
        plant: Robot + surface + impact law (the only part that knows the model).
        design: The reference design (conditions c_wmax, c_v, ...), or None without reference.
        reference: The reference q_r(s) handed to the simulator, or None.
        controller: The model-free controller.
        initial: The initial state ``q, v`` of shape ``(B, n)`` [rad], [rad/s].
        settings: The simulation settings.
        initial_distance: Signed distance of the initial tip position to the surface,
            ``(B,)`` [m] (> 0 in free space).
    """

    experiment: Experiment
    robot: Robot
    surface: Surface
    plant: Plant
    design: DesignedReference | None
    reference: Reference | None
    controller: Controller
    initial: InitialState
    settings: SimSettings
    initial_distance: FloatArray = field(repr=False)

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.robot.n)

    @property
    def batch_size(self) -> int:
        """Number of robots B simulated together (1 without a batch section)."""
        return int(np.asarray(self.initial_distance).size)

    def run(self, progress: ProgressCallback | None = None) -> Trajectory:
        """Simulate the experiment.

        Args:
            progress: Forwarded to :func:`impactpb.sim.simulate` (progress reporting).

        Returns:
            The trajectory.

        Raises:
            SimulationError: The simulation failed; ``err.trajectory`` holds the partial run.
        """
        from impactpb.sim import simulate

        return simulate(
            self.plant,
            self.controller,
            self.reference,
            self.initial,
            self.settings,
            progress=progress,
        )


class Experiment:
    """A validated experiment config with absolute paths and explicit defaults.

    Build with :func:`load_experiment` (from a file) or :meth:`from_dict`.

    Attributes:
        config: The resolved, validated config.
        source: The config file it was read from, or None.
        base_dir: Folder relative paths were resolved against.
    """

    def __init__(
        self,
        config: ExperimentConfig,
        source: Path | None = None,
        base_dir: Path | None = None,
        origins: Mapping[Path_, str] | None = None,
    ) -> None:
        """Wrap an already validated and resolved config (use the constructors instead).

        Args:
            config: The config.
            source: The file it came from.
            base_dir: Folder of relative paths.
            origins: Where each raw key came from (``"file, line 3"``, ``"--set"``), used
                to locate build-time errors.
        """
        self.config = config
        self.source = source
        self.base_dir = base_dir if base_dir is not None else Path.cwd()
        self._origins: dict[Path_, str] = dict(origins or {})

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_dict(
        cls,
        data: Mapping[str, Any],
        base_dir: str | Path | None = None,
        source: str | Path | None = None,
        overrides: Iterable[str] | None = None,
        lines: Mapping[Path_, int] | None = None,
    ) -> Experiment:
        """Validate a raw config mapping.

        Args:
            data: The mapping (e.g. parsed YAML).
            base_dir: Folder relative paths are resolved against (default: the folder of
                ``source``, else the current directory).
            source: The file the mapping came from (default name, messages).
            overrides: ``key=value`` strings applied before validation (``--set``).
            lines: Line of each key in ``source`` (``{("sim", "duration"): 12}``), so that
                messages say where a bad value was written.

        Returns:
            The experiment.

        Raises:
            ConfigError: A field is invalid (the message names it).
            InputError: An override is malformed.
        """
        src = None if source is None else Path(source)
        base = Path(base_dir) if base_dir is not None else (
            src.resolve().parent if src is not None else Path.cwd()
        )
        if not isinstance(data, Mapping):
            raise ConfigError("", f"expected a mapping of sections, got {type(data).__name__}")
        where = src.name if src is not None else "config"
        origins: dict[Path_, str] = {
            path: f"{where}, line {line}" for path, line in (lines or {}).items()
        }
        parsed = parse_overrides(overrides or ())
        raw = apply_overrides(data, parsed)
        _drop_other_controller_keys(raw, parsed)
        for path, _ in parsed:
            for p in list(origins):
                if p[: len(path)] == path:
                    del origins[p]
            origins[path] = "from --set"
        config = cls._validate(raw, origins)
        config = cls._resolve(config, base, src)
        return cls(config, source=src, base_dir=base, origins=origins)

    @staticmethod
    def _validate(raw: dict[str, Any], origins: Mapping[Path_, str]) -> ExperimentConfig:
        try:
            config = ExperimentConfig.model_validate(raw)
        except ValidationError as err:
            errors = err.errors(include_url=False)
            first = errors[0]
            path = _display_path(first["loc"], raw)
            if first["type"] in ("union_tag_invalid", "union_tag_not_found"):
                path = (*path, "type")
            message = _message(first)
            origin = _origin_of(origins, path)
            if origin:
                message += f" ({origin})"
            if len(errors) > 1:
                message += f" [+{len(errors) - 1} more error{'s' if len(errors) > 2 else ''}]"
            raise ConfigError(_dotted(path), message) from None
        _check_consistency(config)
        return config

    @staticmethod
    def _resolve(config: ExperimentConfig, base: Path, src: Path | None) -> ExperimentConfig:
        robot = config.robot
        updates: dict[str, Any] = {}
        if robot.urdf is not None:
            updates["urdf"] = _resolve_path(robot.urdf, base)
        updates["package_dirs"] = [_resolve_path(d, base) for d in robot.package_dirs]
        name = config.name
        if name is None:
            stem = src.stem if src is not None else "experiment"
            name = re.sub(r"[^A-Za-z0-9_.+-]", "_", stem) or "experiment"
            if not name[0].isalnum():
                name = "x" + name
        return config.model_copy(
            update={
                "name": name,
                "robot": robot.model_copy(update=updates),
                "initial": config.initial.resolved(),
            }
        )

    # ------------------------------------------------------------------- views
    @property
    def name(self) -> str:
        """The run name (``runs/<name>`` by default)."""
        return str(self.config.name)

    def to_dict(self) -> dict[str, Any]:
        """The resolved config as plain data (every default explicit)."""
        return self.config.model_dump(mode="python")

    def to_yaml(self) -> str:
        """The resolved config as YAML; running it reproduces this experiment bit for bit."""
        from impactpb import __version__

        header = f"# resolved by impactpb {__version__}"
        if self.source is not None:
            header += f" from {self.source.resolve()}"
        body = yaml.dump(
            self.to_dict(), Dumper=_ConfigDumper, sort_keys=False, width=100,
            allow_unicode=True,
        )
        return header + "\n" + body

    def with_overrides(self, overrides: Iterable[str]) -> Experiment:
        """A new experiment with ``key=value`` overrides applied to this resolved config."""
        return Experiment.from_dict(
            self.to_dict(), base_dir=self.base_dir, source=self.source, overrides=overrides
        )

    def __repr__(self) -> str:
        return f"Experiment(name={self.name!r}, source={self.source!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Experiment) and self.config == other.config

    __hash__ = None  # type: ignore[assignment]

    def _locate(self, err: ConfigError) -> ConfigError:
        """Append where a failing field was written, when known."""
        try:
            path = _split_key(err.field) if err.field else ()
        except InputError:
            return err
        origin = _origin_of(self._origins, path)
        if not origin or origin in err.message:
            return err
        return ConfigError(err.field, f"{err.message} ({origin})")

    # ------------------------------------------------------------------- build
    def build_robot(self) -> Robot:
        """Load the arm.

        Raises:
            URDFError: The URDF is missing or invalid, the tip frame or a locked joint is
                unknown, or the name is not an example-robot-data arm.
            ConfigError: The gravity, damping or armature vector does not fit the arm.
        """
        from impactpb.robot import Robot

        rc = self.config.robot
        locked: Any = rc.locked_joints
        kwargs: dict[str, Any] = {"gravity": tuple(rc.gravity), "locked_joints": locked}
        if rc.damping is not None:  # None: the URDF's <dynamics damping> (zero if absent)
            kwargs["damping"] = tuple(rc.damping)
        if rc.armature is not None:  # None: no armature
            kwargs["armature"] = tuple(rc.armature)
        try:
            if rc.urdf is not None:
                return Robot.from_urdf(
                    rc.urdf,
                    tip_frame=str(rc.tip_frame),
                    package_dirs=list(rc.package_dirs) or None,
                    **kwargs,
                )
            return Robot.from_example_robot_data(
                str(rc.example_robot_data), tip_frame=rc.tip_frame, **kwargs
            )
        except URDFError as err:
            mapped = _robot_field_error(err, rc.urdf is not None)
            if mapped is None:
                raise
            raise self._locate(mapped) from err

    def build_surface(self) -> Surface:
        """Build the surface.

        Raises:
            SurfaceError: A surface parameter is invalid.
        """
        from impactpb.surfaces import make_surface

        spec = self.config.model_dump(mode="python")["surface"]
        return make_surface(spec, "surface")

    def build(self) -> BuiltExperiment:
        """Build every part and check the config against the robot.

        Returns:
            The parts, ready to :meth:`BuiltExperiment.run`.

        Errors that one config field causes while the robot loads (unknown tip frame,
        unknown example-robot-data arm, damping of the wrong size, unknown locked joint,
        URDF file not found) are raised as :class:`ConfigError` naming that field; problems
        inside the URDF (negative mass, malformed XML) stay :class:`URDFError` naming the
        file. Reference-design errors are prefixed with the reference field at fault.

        Raises:
            ConfigError: A vector has the wrong number of joints, or a value does not fit
                the robot (the message names the field).
            URDFError: The robot cannot be loaded.
            SurfaceError: The surface is invalid.
            ReferenceError: The reference cannot be designed (IK onto the impact point
                fails, the impact point is not on the surface, the reference leaves the
                free side, ...).
            PenetrationError: The initial tip position is inside the surface.
        """
        try:
            return self._build()
        except ConfigError as err:
            located = self._locate(err)
            if located is err:
                raise
            raise located from err

    def _build(self) -> BuiltExperiment:
        from impactpb.sim import InitialState, Plant, SimSettings

        cfg = self.config
        robot = self.build_robot()
        n = int(robot.n)
        self._check_sizes(n)
        surface = self.build_surface()
        plant = Plant(robot, surface, cfg.impact.restitution)

        design: DesignedReference | None = None
        reference: Reference | None = None
        if cfg.reference is not None:
            design = self._design_reference(robot, surface, cfg.reference, n)
            reference = design.reference

        controller = self._build_controller(n)
        values = self._initial_values(n)
        if cfg.initial.is_absolute:
            initial = InitialState(values["q"], values["v"])
        else:
            assert reference is not None  # guaranteed by _check_consistency
            initial = InitialState.from_errors(reference, values["dq"], values["ddq"])
        q0 = np.atleast_2d(np.asarray(initial.q, dtype=float))
        distance = np.atleast_1d(np.asarray(plant.impact_law.signed_distance(q0), dtype=float))
        self._check_initial_outside(distance, q0)
        settings = SimSettings(**cfg.sim.model_dump())
        distance.setflags(write=False)
        return BuiltExperiment(
            experiment=self,
            robot=robot,
            surface=surface,
            plant=plant,
            design=design,
            reference=reference,
            controller=controller,
            initial=initial,
            settings=settings,
            initial_distance=distance,
        )

    def _check_sizes(self, n: int) -> None:
        cfg = self.config
        _check_lengths("robot.damping", cfg.robot.damping, n)
        _check_lengths("robot.armature", cfg.robot.armature, n)
        ref = cfg.reference
        if ref is not None:
            _check_lengths("reference.q_seed", ref.q_seed, n)
            if isinstance(ref.phi_hat, list):
                rows = ref.phi_hat
                if len(rows) != n or any(len(r) != n for r in rows):
                    shape = f"{len(rows)}x{len(rows[0]) if rows else 0}"
                    raise ConfigError(
                        "reference.phi_hat",
                        f"expected a {n}x{n} matrix for a {n}-joint robot, got {shape}",
                    )
        for key in ("dq", "ddq", "q", "v"):
            _check_lengths(f"initial.{key}", getattr(cfg.initial, key), n)
        if cfg.batch is not None:
            for key, dist in cfg.batch.vary.items():
                law = "uniform" if dist.uniform is not None else "normal"
                bounds = dist.uniform if dist.uniform is not None else dist.normal
                for i, b in enumerate(bounds or []):
                    if isinstance(b, list) and len(b) != n:
                        raise ConfigError(
                            f"batch.vary.{key}.{law}[{i}]",
                            f"expected a number or {n} values for a {n}-joint robot, "
                            f"got {len(b)}",
                        )

    def _design_reference(
        self, robot: Robot, surface: Surface, ref: CubicReferenceConfig, n: int
    ) -> DesignedReference:
        from impactpb.reference import design_cubic_reference

        phi_hat: Any
        if isinstance(ref.phi_hat, PhiHatRestitution):
            phi_hat = {"restitution": ref.phi_hat.restitution}
        elif isinstance(ref.phi_hat, list):
            phi_hat = np.asarray(ref.phi_hat, dtype=float)
        else:
            phi_hat = ref.phi_hat
        q_seed = (
            np.asarray(ref.q_seed, dtype=float) if ref.q_seed is not None else _neutral(robot)
        )
        try:
            return design_cubic_reference(
                robot,
                surface,
                impact_point=np.asarray(ref.impact_point, dtype=float),
                impact_velocity=np.asarray(ref.impact_velocity, dtype=float),
                period=ref.period,
                overrun=ref.overrun,
                q_seed=q_seed,
                restitution=self.config.impact.restitution,
                phi_hat=phi_hat,
            )
        except ReferenceError as err:
            text = str(err)
            if text.startswith("reference"):
                raise
            where = "reference"
            for key in ("impact_point", "impact_velocity"):
                if text.startswith(key.replace("_", " ")):
                    where = f"reference.{key}"
            raise ReferenceError(f"{where}: {text}") from err

    def _build_controller(self, n: int) -> Controller:
        from impactpb.control import PassivityPD, RepetitiveController, ZeroTorque

        cfg = self.config
        c = cfg.controller
        if isinstance(c, PDControllerConfig):
            return PassivityPD(np.asarray(c.kv, float), np.asarray(c.kp, float), n)
        if isinstance(c, RepetitiveControllerConfig):
            ref = cfg.reference
            assert ref is not None  # guaranteed by _check_consistency
            dt = 1.0 / cfg.sim.control_rate
            horizon = ref.period + ref.overrun
            if horizon < dt:
                raise ConfigError(
                    "sim.control_rate",
                    f"the repetitive controller needs at least one control period per "
                    f"reference cycle: 1/control_rate = {dt:g} s > Td + Ts = {horizon:g} s",
                )
            try:
                return RepetitiveController(
                    np.asarray(c.kv, float),
                    np.asarray(c.kp, float),
                    alpha=c.alpha,
                    beta=c.beta,
                    dt=dt,
                    horizon=horizon,
                    n=n,
                )
            except ConfigError as err:
                if err.field in ("controller.dt", "controller.horizon"):
                    # the learning memory's phase grid: (Td + Ts) * control_rate points
                    raise ConfigError("sim.control_rate", err.message) from err
                raise
        assert isinstance(c, NoControllerConfig)
        return ZeroTorque(n)

    def _initial_values(self, n: int) -> dict[str, FloatArray]:
        """The initial vectors of the config: ``(n,)``, or ``(B, n)`` with a batch section.

        Batch samples are drawn from ``numpy.random.default_rng(batch.seed)`` in the fixed
        key order of :data:`~impactpb.config_schema.BATCH_VARIABLE_KEYS`, each ``(B, n)``.
        """
        cfg = self.config
        init = cfg.initial
        keys = ("q", "v") if init.is_absolute else ("dq", "ddq")
        values = {k: np.asarray(getattr(init, k), dtype=float) for k in keys}
        if cfg.batch is None:
            return values
        size = cfg.batch.size
        values = {k: np.tile(x, (size, 1)) for k, x in values.items()}
        rng = np.random.default_rng(cfg.batch.seed)
        for full_key in BATCH_VARIABLE_KEYS:
            dist = cfg.batch.vary.get(full_key)
            if dist is None:
                continue
            key = full_key.split(".", 1)[1]
            if dist.uniform is not None:
                lo = np.broadcast_to(np.asarray(dist.uniform[0], float), (n,))
                hi = np.broadcast_to(np.asarray(dist.uniform[1], float), (n,))
                values[key] = rng.uniform(lo, hi, size=(size, n))
            else:
                assert dist.normal is not None
                mean = np.broadcast_to(np.asarray(dist.normal[0], float), (n,))
                std = np.broadcast_to(np.asarray(dist.normal[1], float), (n,))
                values[key] = rng.normal(mean, std, size=(size, n))
        return values

    def _check_initial_outside(self, distance: FloatArray, q0: FloatArray) -> None:
        inside = np.flatnonzero(~(distance >= 0.0))
        if inside.size == 0:
            return
        i = int(inside[0])
        init = self.config.initial
        what = "initial.q" if init.is_absolute else "initial.dq"
        how = "q(0)" if init.is_absolute else "q(0) = q_r(0) + dq"
        who = "" if distance.size == 1 else f" (robot {i} of the batch, {inside.size} inside)"
        q_txt = np.array2string(q0[i], precision=4, separator=", ")
        origin = _origin_of(self._origins, tuple(what.split(".")))
        raise PenetrationError(
            f"{what}: the initial tip is inside the surface{who}: f = {distance[i]:.6g} m < 0 "
            f"at {how} = {q_txt} rad" + (f" ({origin})" if origin else "")
        )

    # --------------------------------------------------------------------- run
    def run(self, progress: ProgressCallback | None = None) -> Trajectory:
        """Build and simulate.

        Args:
            progress: Forwarded to :func:`impactpb.sim.simulate`.

        Returns:
            The trajectory.

        Raises:
            InputError: See :meth:`build`.
            SimulationError: The simulation failed; ``err.trajectory`` is the partial run.
        """
        return self.build().run(progress)


def _drop_other_controller_keys(raw: dict[str, Any], parsed: Sequence[tuple[Path_, Any]]) -> None:
    """After ``--set controller.type=T``, drop the file's parameters that T does not take.

    So ``--set controller.type=pd`` works on a repetitive config (its ``alpha``, ``beta``
    are dropped). Keys given by ``--set`` themselves are kept, and so still checked.
    """
    if not any(path == ("controller", "type") for path, _ in parsed):
        return
    section = raw.get("controller")
    if not isinstance(section, dict) or not isinstance(section.get("type"), str):
        return
    types: dict[str, type[BaseModel]] = {
        "pd": PDControllerConfig,
        "repetitive": RepetitiveControllerConfig,
        "none": NoControllerConfig,
    }
    model = types.get(section["type"])
    if model is None:
        return
    explicit = {path[1] for path, _ in parsed if len(path) >= 2 and path[0] == "controller"}
    for key in list(section):
        if key not in model.model_fields and key not in explicit:
            del section[key]


def _origin_of(origins: Mapping[Path_, str], path: Path_) -> str | None:
    """Where the value at ``path`` (or its nearest written parent) came from."""
    for k in range(len(path), 0, -1):
        origin = origins.get(tuple(path[:k]))
        if origin is not None:
            return origin
    return None


def _robot_field_error(err: URDFError, from_urdf: bool) -> ConfigError | None:
    """Name the config field behind a robot-loading error, when one field is at fault.

    Problems inside the URDF itself (a negative mass, malformed XML) stay URDFErrors: their
    message names the file, which is what the user must fix.
    """
    msg = err.message
    for key in ("damping", "armature", "gravity", "locked_joints"):
        if msg.startswith(key + ":") or msg.startswith(key + "."):
            head, _, rest = msg.partition(": ")
            return ConfigError(f"robot.{head}", rest)
    if msg.startswith("unknown tip frame") or msg.startswith("tip frame"):
        return ConfigError("robot.tip_frame", msg)
    if msg.startswith("unknown example-robot-data arm"):
        known = msg.partition(";")[2].strip()
        return ConfigError("robot.example_robot_data",
                           f"unknown arm {err.path!r}" + (f" ({known})" if known else ""))
    if from_urdf and msg in ("file not found", "not a file"):
        return ConfigError("robot.urdf", f"{err.path}: {msg}")
    return None


def _neutral(robot: Robot) -> FloatArray:
    """The robot's neutral configuration (zeros for revolute/prismatic joints), clipped."""
    q = np.zeros(int(robot.n))
    lo = np.asarray(robot.lower_limits, dtype=float)
    hi = np.asarray(robot.upper_limits, dtype=float)
    return np.clip(q, lo, hi)


def _check_consistency(config: ExperimentConfig) -> None:
    """Cross-section rules the per-section schema cannot express."""
    controller_none = isinstance(config.controller, NoControllerConfig)
    absolute = config.initial.is_absolute
    if config.reference is None:
        if not controller_none:
            raise ConfigError(
                "reference", f"missing; required by controller type "
                             f"{config.controller.type!r} (only type none runs without one)"
            )
        if not absolute:
            raise ConfigError(
                "reference", "missing; required by initial {dq, ddq} (errors from the "
                             "reference); give an absolute initial {q, v} instead"
            )
    if config.batch is not None:
        for key in config.batch.vary:
            short = key.split(".", 1)[1]
            if absolute and short in ("dq", "ddq"):
                raise ConfigError(f"batch.vary.{key}", "the initial state is given as "
                                                       "{q, v}; vary initial.q or initial.v")
            if not absolute and short in ("q", "v"):
                raise ConfigError(f"batch.vary.{key}", "the initial state is given as "
                                                       "{dq, ddq}; vary initial.dq or initial.ddq")


def resolve_config(path: str | Path) -> Path:
    """The config file ``path`` names: the file itself, else a shipped config of that name.

    A shipped config (:mod:`impactpb.shipped`, e.g. ``paper_2link``) is used only when no
    file ``path`` exists and ``path`` is a bare name (no folder part, no suffix or
    ``.yaml``), so a file in the working directory always wins.

    Args:
        path: A config file, or the name of a shipped config.

    Returns:
        The file to read (``path`` unchanged when it is not a shipped name; reading it then
        reports a missing file).

    Raises:
        InputError: ``path`` is a bare name that is neither a file nor a shipped config
            (the message lists the shipped configs).
    """
    from impactpb import shipped

    p = Path(path)
    if p.exists() or len(p.parts) != 1 or p.suffix not in ("", shipped.CONFIG_SUFFIX):
        return p
    try:
        return shipped.config_path(p.name)
    except UnknownShippedFileError as err:
        listed = ", ".join(err.available) or "none"
        raise InputError(f"{p}: no such config file, nor a shipped config of that name "
                         f"(shipped configs: {listed})") from err


def load_experiment(
    path: str | Path,
    overrides: Iterable[str] | None = None,
) -> Experiment:
    """Read and validate a YAML experiment config.

    Args:
        path: The config file; relative paths inside it are relative to its folder. A bare
            name that is not a file (``"paper_2link"``) loads the shipped config of that
            name (:func:`resolve_config`).
        overrides: ``key=value`` overrides (``--set``), applied before validation.

    Returns:
        The validated experiment (not yet built).

    Raises:
        InputError: The file is missing or not valid YAML (the message names the file and
            line), or a field is invalid (a :class:`~impactpb.errors.ConfigError` naming it).
    """
    p = resolve_config(path)
    raw, lines = read_config_file(p)
    return Experiment.from_dict(raw, source=p, overrides=overrides, lines=lines)

