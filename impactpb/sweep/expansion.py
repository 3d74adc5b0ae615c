"""The points of a sweep: the Cartesian product of the grid axes, crossed with the draws.

Order (fixed, so that point ``i`` is the same point on every run of the same sweep): the
grid axes form a product in axis order (the first axis varies slowest); the random axes
are drawn ``samples`` times from ``numpy.random.default_rng(seed)`` (draw by draw, axis by
axis; a key whose base value is a list gets one sample per element), and every grid point
is combined with every draw (the draw varies fastest). So each grid point sees the same
random draws, and the points of a grid point differ only in the random axes.

A point is a list of ``--set`` overrides of the base experiment: a set axis writes its
value, a scale axis writes the base value times its factor.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from impactpb.config.keys import split_key
from impactpb.errors import ConfigError
from impactpb.sweep.axes import Axis
from impactpb.sweep.spec import SweepSpec

__all__ = ["Point", "expand", "point_id"]


def point_id(index: int) -> str:
    """The directory name of point ``index``: ``p00042``."""
    return f"p{index:05d}"


@dataclass(frozen=True)
class Point:
    """One point of a sweep.

    Attributes:
        index: Its position in the expansion order.
        values: Axis name -> value (a number, or a list for a per-joint draw).
        overrides: ``key=value`` strings applied to the base experiment.
        group: The overrides of the non-batchable axes: points with equal groups may share
            one batched simulation.
    """

    index: int
    values: dict[str, Any]
    overrides: tuple[str, ...]
    group: tuple[str, ...]

    @property
    def id(self) -> str:
        """The directory name (:func:`point_id`)."""
        return point_id(self.index)


def _base_value(base: dict[str, Any], key: str, field: str) -> Any:
    """The resolved base config's value at ``key`` (an axis needs it to scale or draw)."""
    node: Any = base
    for part in split_key(key):
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            raise ConfigError(field, f"{key}: the base experiment has no such key") from None
    return node


def _plain(x: Any) -> Any:
    """Numbers as Python floats/ints, arrays and tuples as lists (JSON / YAML data)."""
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


def _scaled(value: Any, factor: float, field: str, key: str) -> Any:
    """``value * factor`` for a number or a list of numbers."""
    if isinstance(value, bool) or not isinstance(value, (int, float, list)):
        raise ConfigError(field, f"{key}: cannot scale a {type(value).__name__}")
    if isinstance(value, list):
        return [_scaled(v, factor, field, key) for v in value]
    return float(value) * float(factor)


def _draws(spec: SweepSpec, random_axes: Sequence[Axis], base: dict[str, Any]) -> list[dict]:
    """The ``samples`` draws of the random axes: ``[{axis name: value}, ...]``."""
    if not random_axes:
        return [{}]
    rng = np.random.default_rng(spec.seed)
    shapes = []
    for axis in random_axes:
        value = None if axis.scale else _base_value(base, axis.keys[0], axis.name)
        shapes.append((len(value),) if isinstance(value, list) else ())
    draws = []
    for _ in range(int(spec.samples or 1)):
        draw = {}
        for axis, shape in zip(random_axes, shapes):
            assert axis.law is not None
            draw[axis.name] = _plain(axis.law.sample(rng, shape))
        draws.append(draw)
    return draws


def _overrides(axis: Axis, value: Any, base: dict[str, Any]) -> list[str]:
    """The ``key=value`` overrides of one axis at one value."""
    out = []
    for key in axis.keys:
        v = _scaled(_base_value(base, key, axis.name), value, axis.name, key) if axis.scale \
            else value
        out.append(f"{key}={json.dumps(_plain(v))}")
    return out


def expand(spec: SweepSpec) -> list[Point]:
    """Every point of the sweep, in the expansion order (see the module docstring).

    Raises:
        ConfigError: A scale or per-joint axis names a key the base experiment lacks, or
            scales a value that is not a number.
    """
    base = spec.base.to_dict()
    grid_axes = [a for a in spec.axes if a.grid is not None]
    random_axes = [a for a in spec.axes if a.law is not None]
    draws = _draws(spec, random_axes, base)
    points: list[Point] = []
    combos = itertools.product(*(a.grid or () for a in grid_axes))
    for combo, draw in itertools.product(list(combos), draws):
        values = {a.name: _plain(v) for a, v in zip(grid_axes, combo)} | draw
        overrides: list[str] = []
        group: list[str] = []
        for axis in spec.axes:
            items = _overrides(axis, values[axis.name], base)
            overrides += items
            if not axis.batchable:
                group += items
        ordered = {a.name: values[a.name] for a in spec.axes}
        points.append(Point(len(points), ordered, tuple(overrides), tuple(group)))
    return points
