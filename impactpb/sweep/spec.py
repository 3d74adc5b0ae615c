"""A sweep's definition: the base experiment, the axes, the draws; read from a file and the CLI.

``impactpb sweep CONFIG`` takes an experiment config (a file or a shipped name) whose
optional top-level ``sweep:`` block (:mod:`impactpb.config.schema_sweep`) gives the axes;
command-line axes (``--grid``, ``--random``, ``--scale``) are added to those of the file,
``--set`` overrides come after the block's ``set``, and ``--samples`` / ``--seed`` /
``--tolerance`` replace the block's values. The base experiment must not have a ``batch``
section: the sweep makes its own batches.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from impactpb.config import Experiment, load_experiment, read_config_file, resolve_config
from impactpb.config.schema_sweep import SweepConfig, SweepFileConfig
from impactpb.config.yaml_io import dump_yaml
from impactpb.errors import ConfigError, InputError
from impactpb.sweep.axes import Axis, axes_from_cli, axes_from_config, unique_axes

__all__ = ["CliAxes", "SweepSpec", "load_sweep"]


@dataclass(frozen=True)
class CliAxes:
    """What the command line adds to a sweep file (every field optional).

    Attributes:
        grid: ``--grid KEY=VALUES`` items.
        random: ``--random KEY=LAW`` items.
        scale: ``--scale KEY+KEY=VALUES`` items.
        overrides: ``--set KEY=VALUE`` items (after the block's ``set``).
        samples: ``--samples N``, or None for the block's.
        seed: ``--seed S``, or None for the block's.
        tolerance: ``--tolerance TOL`` [rad], or None for the block's.
    """

    grid: Sequence[str] = ()
    random: Sequence[str] = ()
    scale: Sequence[str] = ()
    overrides: Sequence[str] = ()
    samples: int | None = None
    seed: int | None = None
    tolerance: float | None = None


@dataclass(frozen=True)
class SweepSpec:
    """A sweep, fully defined: expanding it gives the same points on every machine.

    Attributes:
        base: The base experiment (fixed overrides applied, resolved).
        axes: The axes, in order (the first grid axis varies slowest).
        samples: Draws of the random axes (None without random axis).
        seed: Seed of the random axes.
        tolerance: Convergence tolerance [rad] (the summary's ``converged``).
        source: The sweep file.
    """

    base: Experiment
    axes: tuple[Axis, ...]
    samples: int | None
    seed: int
    tolerance: float = 0.05
    source: Path | None = field(default=None, compare=False)

    def config_text(self) -> str:
        """The resolved base config as YAML (without the header naming its file)."""
        return dump_yaml(self.base.to_dict())

    def describe(self) -> dict[str, Any]:
        """The definition as plain data: what makes the points (not the tolerance)."""
        return {
            "config_sha256": hashlib.sha256(self.config_text().encode()).hexdigest(),
            "axes": [a.describe() for a in self.axes],
            "samples": self.samples,
            "seed": self.seed,
        }

    def digest(self) -> str:
        """The hash of :meth:`describe`: equal digests, equal points."""
        text = json.dumps(self.describe(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()


def _block(raw: dict[str, Any], lines: Mapping[Any, int], source: Path) -> SweepConfig | None:
    """Pop and validate the ``sweep:`` block of a raw file (None when it has none)."""
    if "sweep" not in raw:
        return None
    data = {"sweep": raw.pop("sweep")}
    try:
        return SweepFileConfig.model_validate(data).sweep
    except ValidationError as err:
        first = err.errors(include_url=False)[0]
        loc = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in first["loc"])
        path = loc.lstrip(".")
        line = lines.get(tuple(first["loc"][:2]))
        where = f" ({source.name}, line {line})" if line else f" ({source.name})"
        msg = str(first["msg"]).removeprefix("Value error, ")
        raise ConfigError(path, msg + where) from None


def _experiment(raw: dict[str, Any], lines: Mapping[Any, int], source: Path,
                block: SweepConfig | None, overrides: Sequence[str]) -> Experiment:
    """The base experiment: the rest of the file, or the block's ``base``."""
    if block is None or block.base is None:
        return Experiment.from_dict(raw, source=source, overrides=overrides, lines=lines)
    if raw:
        raise ConfigError("sweep.base", f"the file also has experiment sections "
                                        f"({', '.join(raw)}): give the experiment either in "
                                        "the file or by base:, not both")
    local = source.parent / block.base
    return load_experiment(local if local.exists() else resolve_config(block.base), overrides)


def load_sweep(config: str | Path, cli: CliAxes | None = None) -> SweepSpec:
    """Read a sweep: the experiment config, its ``sweep:`` block and the command line.

    Args:
        config: An experiment config or sweep file, or a shipped config name.
        cli: Axes and options of the command line.

    Returns:
        The sweep.

    Raises:
        ConfigError: The block, an axis or the experiment is invalid (names the field).
        InputError: The file is missing or unreadable, or the sweep has no axis.
    """
    cli = cli or CliAxes()
    source = resolve_config(config)
    raw, lines = read_config_file(source)
    block = _block(raw, lines, source)
    overrides = [*(block.set if block else []), *cli.overrides]
    base = _experiment(raw, lines, source, block, overrides)
    if base.config.batch is not None:
        raise ConfigError("batch", "a sweep makes its own batches: remove the batch section "
                                   "of the base experiment")
    axes = unique_axes((axes_from_config(block.axes) if block else [])
                       + axes_from_cli(cli.grid, cli.random, cli.scale))
    if not axes:
        raise InputError(f"{source}: no axes: give --grid / --random / --scale or a sweep: "
                         "block")
    samples = cli.samples if cli.samples is not None else (block.samples if block else None)
    has_random = any(a.law is not None for a in axes)
    if has_random and samples is None:
        raise ConfigError("--samples", "required with a random axis")
    seed = cli.seed if cli.seed is not None else (block.seed if block else 0)
    tol = cli.tolerance if cli.tolerance is not None else (block.tolerance if block else 0.05)
    return SweepSpec(base, tuple(axes), samples if has_random else None, seed, tol, source)
