"""The values of an axis: a grid (list, ``linspace``, ``logspace``) or a random law.

Grammar (the same on the command line and in a ``sweep:`` block):

* a list ``v1,v2,...`` (each a YAML value: ``0.5``, ``[0.1, 0.2]``; commas inside
  brackets do not split) or, in YAML, a list;
* ``linspace(a, b, n)``: n values from a to b inclusive (numpy.linspace);
* ``logspace(a, b, n)``: n values from 10^a to 10^b (numpy.logspace);
* ``uniform(a, b)`` and ``normal(mean, std)``: random laws, sampled by the expansion.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np
import yaml

from impactpb.errors import ConfigError

__all__ = ["RandomLaw", "parse_grid", "parse_law", "split_top_level"]

_CALL_RE = re.compile(r"^\s*([a-z]+)\s*\((.*)\)\s*$")


@dataclass(frozen=True)
class RandomLaw:
    """A random law of an axis.

    Attributes:
        kind: ``uniform`` or ``normal``.
        a: Lower bound (uniform) or mean (normal), in the unit of the key.
        b: Upper bound (uniform) or standard deviation (normal), in the unit of the key.
    """

    kind: str
    a: float
    b: float

    def sample(self, rng: np.random.Generator, shape: tuple[int, ...]) -> Any:
        """Draw ``shape`` samples (a float for ``()``)."""
        if self.kind == "uniform":
            return rng.uniform(self.a, self.b, size=shape)
        return rng.normal(self.a, self.b, size=shape)

    def describe(self) -> str:
        """The law as written: ``uniform(0.2, 0.8)``."""
        return f"{self.kind}({self.a!r}, {self.b!r})"


def split_top_level(text: str) -> list[str]:
    """Split ``text`` at the commas outside brackets and parentheses."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch in "[({":
            depth += 1
        elif ch in "])}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return [p.strip() for p in parts]


def _numbers(field: str, args: str, count: int, call: str) -> list[float]:
    """The ``count`` numeric arguments of ``call(args)``."""
    try:
        values = [float(yaml.safe_load(a)) for a in split_top_level(args)]
    except (yaml.YAMLError, TypeError, ValueError):
        values = []
    if len(values) != count or not all(np.isfinite(values)):
        raise ConfigError(field, f"{call}(...) takes {count} finite numbers, got {args!r}")
    return values


def _space(field: str, call: str, args: str) -> list[float]:
    """The values of ``linspace(a, b, n)`` / ``logspace(a, b, n)``."""
    a, b, n = _numbers(field, args, 3, call)
    if n != int(n) or n < 1:
        raise ConfigError(field, f"{call}(a, b, n): n must be a positive integer, got {n:g}")
    fn = np.linspace if call == "linspace" else np.logspace
    return [float(x) for x in fn(a, b, int(n))]


def parse_grid(field: str, spec: Any) -> list[Any]:
    """The values of a grid: a list, a ``v1,v2`` string, ``linspace`` or ``logspace``.

    Args:
        field: The field the spec came from (``--grid controller.beta``,
            ``sweep.axes[0].grid``), named by the errors.
        spec: A list of values, or a string.

    Returns:
        The values (YAML values: numbers, lists, strings), at least one.

    Raises:
        ConfigError: The spec is malformed, or names a random law.
    """
    if isinstance(spec, list):
        values = list(spec)
    else:
        text = str(spec)
        call = _CALL_RE.match(text)
        if call is not None and call.group(1) in ("linspace", "logspace"):
            return _space(field, call.group(1), call.group(2))
        if call is not None and call.group(1) in ("uniform", "normal"):
            raise ConfigError(field, f"{call.group(1)}(...) is a random law: use --random "
                                     "(random: in YAML), not a grid")
        try:
            values = [yaml.safe_load(p) for p in split_top_level(text) if p]
        except yaml.YAMLError as err:
            raise ConfigError(field, f"{text!r} is not a list of YAML values "
                                     f"({getattr(err, 'problem', None) or err})") from None
    if not values:
        raise ConfigError(field, "no values")
    return values


def parse_law(field: str, spec: str) -> RandomLaw:
    """A random law ``uniform(a, b)`` (a <= b) or ``normal(mean, std)`` (std >= 0).

    Raises:
        ConfigError: The spec is not one of the two laws, or its arguments are invalid.
    """
    call = _CALL_RE.match(str(spec))
    if call is None or call.group(1) not in ("uniform", "normal"):
        raise ConfigError(field, f"expected uniform(a, b) or normal(mean, std), got {spec!r}")
    kind = call.group(1)
    a, b = _numbers(field, call.group(2), 2, kind)
    if kind == "uniform" and a > b:
        raise ConfigError(field, f"uniform(a, b): a must be <= b, got {a:g} > {b:g}")
    if kind == "normal" and b < 0:
        raise ConfigError(field, f"normal(mean, std): std must be >= 0, got {b:g}")
    return RandomLaw(kind, a, b)
