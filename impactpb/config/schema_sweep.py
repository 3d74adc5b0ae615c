"""Schema of a sweep: the ``sweep:`` block of a sweep file (``impactpb sweep FILE``).

A sweep file is kept apart from the experiment schema (:class:`ExperimentConfig` is not
changed, so ``impactpb run`` and every resolved ``config.yaml`` stay as they are). It is
either an experiment config with one extra top-level ``sweep:`` block, or a file holding
only ``sweep:`` whose ``base`` names the experiment (a path relative to the sweep file, or
a shipped config name)::

    sweep:
      base: ../paper_2link.yaml        # or: paper_2link; omitted: the rest of this file
      set: [sim.duration=10]           # fixed overrides of the base, before the axes
      axes:
        - {key: controller.beta, grid: [0.25, 0.5, 1, 2]}
        - {key: controller.alpha, grid: "logspace(0, 1, 4)"}
        - {scale: [initial.dq, initial.ddq], grid: "linspace(0.25, 2, 5)",
           name: initial_scale}
        - {key: impact.restitution, random: "uniform(0.2, 0.8)"}
      samples: 8                       # draws of the random axes (crossed with the grid)
      seed: 0
      tolerance: 0.05                  # [rad] the convergence criterion (see below)

An axis sets one config ``key`` (any key ``--set`` accepts, ``initial.dq[0]`` included)
or multiplies the base values of the ``scale`` keys by a factor. Its values are a ``grid``
(a YAML list, or ``linspace(a, b, n)`` / ``logspace(a, b, n)``, exponents of 10) or a
``random`` law (``uniform(a, b)``, ``normal(mean, std)``). The strings are parsed by
:mod:`impactpb.sweep.values`, whose errors name the axis field.
"""

from __future__ import annotations

from typing import Any

from pydantic import Field, model_validator

from impactpb.config.schema_base import StrictModel

__all__ = ["AxisConfig", "SweepConfig", "SweepFileConfig"]


class AxisConfig(StrictModel):
    """One axis of a sweep: the key(s) it changes and its values."""

    key: str | None = Field(default=None, description="The config key the axis sets.")
    scale: list[str] | None = Field(
        default=None, min_length=1,
        description="Config keys whose base values the axis multiplies by its value [-].",
    )
    name: str | None = Field(
        default=None, min_length=1,
        description="Column name in the summary (default: the key, or scale:KEY+KEY).",
    )
    grid: list[Any] | str | None = Field(
        default=None,
        description="The values: a list, or linspace(a, b, n) / logspace(a, b, n).",
    )
    random: str | None = Field(
        default=None, description="A law sampled `samples` times: uniform(a, b), normal(m, s)."
    )

    @model_validator(mode="after")
    def _one_target_one_law(self) -> AxisConfig:
        if (self.key is None) == (self.scale is None):
            raise ValueError("give exactly one of key: (set a value) or scale: [keys] "
                             "(multiply base values)")
        if (self.grid is None) == (self.random is None):
            raise ValueError("give exactly one of grid: (values) or random: (a law)")
        if isinstance(self.grid, list) and not self.grid:
            raise ValueError("grid: needs at least one value")
        return self


class SweepConfig(StrictModel):
    """The ``sweep:`` block: the base experiment, the axes and the sampling of random axes."""

    base: str | None = Field(
        default=None,
        description="The experiment: a path relative to the sweep file or a shipped name; "
        "null: the rest of the sweep file is the experiment.",
    )
    set: list[str] = Field(
        default_factory=list, description="Fixed key=value overrides of the base experiment."
    )
    axes: list[AxisConfig] = Field(min_length=1, description="The axes of the sweep.")
    samples: int | None = Field(
        default=None, ge=1, description="Draws of the random axes (required with one) [-]."
    )
    seed: int = Field(default=0, ge=0, description="Seed of the random axes [-].")
    tolerance: float = Field(
        default=0.05, gt=0,
        description="Convergence tolerance on max |Δq| over the last second of a run [rad].",
    )

    @model_validator(mode="after")
    def _samples_with_random(self) -> SweepConfig:
        has_random = any(a.random is not None for a in self.axes)
        if has_random and self.samples is None:
            raise ValueError("samples: required when an axis is random")
        if not has_random and self.samples is not None:
            raise ValueError("samples: only meaningful with a random axis")
        return self


class SweepFileConfig(StrictModel):
    """A sweep file's ``sweep`` block (the other top-level keys are the experiment)."""

    sweep: SweepConfig
