"""The axes of a sweep: which config keys each changes, and its values or law.

An axis either *sets* one key (``--grid controller.beta=0.5,1,2``) or *scales* the base
values of one or more keys by a factor (``--scale initial.dq+initial.ddq=linspace(0.25,2,5)``:
both initial errors multiplied by the same factor). Its values are a grid
(:func:`~impactpb.sweep.values.parse_grid`) or a random law
(:func:`~impactpb.sweep.values.parse_law`, ``--random KEY=uniform(a,b)``).

An axis is *batchable* when every key it changes is one a batch may vary
(:data:`~impactpb.config.schema_run.BATCH_VARIABLE_KEYS`, an element such as
``initial.dq[0]`` included): points that differ only along batchable axes share one
simulation of a batch of robots (:mod:`impactpb.sweep.grouping`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from impactpb.config.keys import split_key
from impactpb.config.schema_run import BATCH_VARIABLE_KEYS
from impactpb.config.schema_sweep import AxisConfig
from impactpb.errors import ConfigError, InputError
from impactpb.sweep.values import RandomLaw, parse_grid, parse_law

__all__ = ["Axis", "axes_from_cli", "axes_from_config", "is_batch_key", "unique_axes"]


def is_batch_key(key: str) -> bool:
    """True when a batch may vary ``key`` (``initial.dq``, ``initial.dq[1]``, ...)."""
    return any(key == k or key.startswith((f"{k}[", f"{k}.")) for k in BATCH_VARIABLE_KEYS)


@dataclass(frozen=True)
class Axis:
    """One axis of a sweep.

    Attributes:
        name: Its column in the summary.
        keys: The dotted config keys it changes.
        scale: True: the value multiplies the base values of ``keys``; False: it is set.
        grid: The values of a grid axis, else None.
        law: The law of a random axis, else None.
    """

    name: str
    keys: tuple[str, ...]
    scale: bool
    grid: tuple[Any, ...] | None
    law: RandomLaw | None

    @property
    def batchable(self) -> bool:
        """True when every key is one a batch may vary."""
        return all(is_batch_key(k) for k in self.keys)

    def describe(self) -> dict[str, Any]:
        """The axis as plain data (the manifest)."""
        return {
            "name": self.name, "keys": list(self.keys), "scale": self.scale,
            "grid": None if self.grid is None else list(self.grid),
            "random": None if self.law is None else self.law.describe(),
        }


def _checked_keys(field: str, keys: Sequence[str]) -> tuple[str, ...]:
    """The keys, each checked to be a well-formed ``--set`` key (not a batch key)."""
    out = []
    for key in keys:
        key = key.strip()
        try:
            split_key(key)
        except InputError as err:
            raise ConfigError(field, f"{key!r} is not a config key ({err})") from None
        if key == "batch" or key.startswith(("batch.", "batch[")):
            raise ConfigError(field, "a sweep cannot vary the batch section (the sweep "
                                     "makes its own batches)")
        out.append(key)
    return tuple(out)


def _axis(field: str, keys: Sequence[str], scale: bool, grid: Any, law: str | None,
          name: str | None) -> Axis:
    """Build one axis, every error naming ``field``."""
    checked = _checked_keys(field, keys)
    default = f"scale:{'+'.join(checked)}" if scale else checked[0]
    values = None if grid is None else tuple(parse_grid(field, grid))
    parsed_law = None if law is None else parse_law(field, law)
    if scale and values is not None and not all(isinstance(v, (int, float)) for v in values):
        raise ConfigError(field, "a scale axis takes numbers (factors)")
    return Axis(name or default, checked, scale, values, parsed_law)


def axes_from_config(configs: Sequence[AxisConfig]) -> list[Axis]:
    """The axes of a ``sweep.axes`` list.

    Raises:
        ConfigError: An axis is malformed (the message names ``sweep.axes[i]``).
    """
    axes = []
    for i, cfg in enumerate(configs):
        field = f"sweep.axes[{i}]"
        keys = [cfg.key] if cfg.key is not None else list(cfg.scale or [])
        if cfg.random is not None:
            axes.append(_axis(f"{field}.random", keys, cfg.scale is not None, None,
                              cfg.random, cfg.name))
        else:
            axes.append(_axis(f"{field}.grid", keys, cfg.scale is not None, cfg.grid, None,
                              cfg.name))
    return unique_axes(axes)


def _split(option: str, item: str) -> tuple[str, str]:
    """``KEY=SPEC`` of a command-line axis."""
    if "=" not in item:
        raise InputError(f"{option} {item}: expected KEY=VALUES, e.g. {option} "
                         "controller.beta=0.5,1,2")
    key, spec = item.split("=", 1)
    return key.strip(), spec.strip()


def axes_from_cli(grid: Sequence[str], random: Sequence[str], scale: Sequence[str]) -> list[Axis]:
    """The axes of ``--grid KEY=VALUES``, ``--random KEY=LAW`` and ``--scale KEY+KEY=VALUES``.

    Raises:
        InputError: An item is not ``KEY=SPEC``.
        ConfigError: A key or a spec is malformed (the message names the option and key).
    """
    axes = []
    for item in grid:
        key, spec = _split("--grid", item)
        axes.append(_axis(f"--grid {key}", [key], False, spec, None, None))
    for item in random:
        key, spec = _split("--random", item)
        axes.append(_axis(f"--random {key}", [key], False, None, spec, None))
    for item in scale:
        key, spec = _split("--scale", item)
        axes.append(_axis(f"--scale {key}", key.split("+"), True, spec, None, None))
    return unique_axes(axes)


def unique_axes(axes: list[Axis]) -> list[Axis]:
    """The axes, refusing two axes with one name or two axes changing one key."""
    names: set[str] = set()
    keys: set[str] = set()
    for axis in axes:
        if axis.name in names:
            raise ConfigError(axis.name, "two axes have this name")
        for key in axis.keys:
            if key in keys:
                raise ConfigError(key, "two axes change this key")
            keys.add(key)
        names.add(axis.name)
    return axes
