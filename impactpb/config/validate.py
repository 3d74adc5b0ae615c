"""A raw config mapping → a validated, resolved :class:`ExperimentConfig`.

Validation is the schema (one located message per failure, :mod:`impactpb.config.messages`)
plus the cross-section rules the schema cannot express (a reference is needed unless the
controller is ``none`` and the initial state absolute; a batch varies the keys of the
initial state's form). Resolution makes paths absolute (relative to the config file) and
defaults explicit (the run name, the initial state's missing partner), so that the resolved
config reproduces a run wherever it is read from.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from impactpb.config.keys import KeyPath
from impactpb.config.messages import schema_error
from impactpb.config.schema import ExperimentConfig
from impactpb.config.schema_control import NoControllerConfig
from impactpb.errors import ConfigError

__all__ = ["check_consistency", "resolve_paths_and_defaults", "validate_config"]


def validate_config(raw: dict[str, Any], origins: Mapping[KeyPath, str]) -> ExperimentConfig:
    """Validate a raw mapping against the schema and the cross-section rules.

    Args:
        raw: The raw config (overrides applied).
        origins: Where each key was written, for the messages.

    Returns:
        The validated config (paths not yet resolved).

    Raises:
        ConfigError: A field is invalid (the message names it and where it was written).
    """
    try:
        config = ExperimentConfig.model_validate(raw)
    except ValidationError as err:
        raise schema_error(err, raw, origins) from None
    check_consistency(config)
    return config


def _check_batch_form(config: ExperimentConfig) -> None:
    """A batch varies the keys of the initial state's form: dq/ddq or q/v."""
    if config.batch is None:
        return
    absolute = config.initial.is_absolute
    for key in config.batch.vary:
        short = key.split(".", 1)[1]
        if absolute and short in ("dq", "ddq"):
            raise ConfigError(f"batch.vary.{key}", "the initial state is given as "
                                                   "{q, v}; vary initial.q or initial.v")
        if not absolute and short in ("q", "v"):
            raise ConfigError(f"batch.vary.{key}", "the initial state is given as "
                                                   "{dq, ddq}; vary initial.dq or initial.ddq")


def check_consistency(config: ExperimentConfig) -> None:
    """Cross-section rules the per-section schema cannot express.

    Raises:
        ConfigError: The reference is missing but needed (by the controller or by an
            initial state relative to it), or a batch varies a key of the other form of
            the initial state.
    """
    if config.reference is None:
        if not isinstance(config.controller, NoControllerConfig):
            raise ConfigError(
                "reference", f"missing; required by controller type "
                             f"{config.controller.type!r} (only type none runs without one)"
            )
        if not config.initial.is_absolute:
            raise ConfigError(
                "reference", "missing; required by initial {dq, ddq} (errors from the "
                             "reference); give an absolute initial {q, v} instead"
            )
    _check_batch_form(config)


def _resolve_path(value: str, base_dir: Path) -> str:
    """``value`` as an absolute path (``~`` expanded; relative to ``base_dir``)."""
    p = Path(value).expanduser()
    return str(p if p.is_absolute() else (base_dir / p).resolve())


def _default_name(src: Path | None) -> str:
    """The run name of a config without one: its file's stem, made a valid name."""
    stem = src.stem if src is not None else "experiment"
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", stem) or "experiment"
    if not name[0].isalnum():
        name = "x" + name
    return name


def resolve_paths_and_defaults(
    config: ExperimentConfig, base: Path, src: Path | None
) -> ExperimentConfig:
    """Make the robot's paths absolute and the name and initial state explicit.

    Args:
        config: The validated config.
        base: Folder relative paths are resolved against.
        src: The config file (its stem is the default name), or None.

    Returns:
        The resolved config.
    """
    robot = config.robot
    updates: dict[str, Any] = {}
    if robot.urdf is not None:
        updates["urdf"] = _resolve_path(robot.urdf, base)
    updates["package_dirs"] = [_resolve_path(d, base) for d in robot.package_dirs]
    name = config.name if config.name is not None else _default_name(src)
    resolved: dict[str, Any] = {
        "name": name,
        "robot": robot.model_copy(update=updates),
        "initial": config.initial.resolved(),
    }
    plant = getattr(config, "plant", None)
    if plant is not None and plant.robot is not None and plant.robot.urdf is not None:
        arm = plant.robot.model_copy(update={"urdf": _resolve_path(plant.robot.urdf, base)})
        resolved["plant"] = plant.model_copy(update={"robot": arm})
    return config.model_copy(update=resolved)
