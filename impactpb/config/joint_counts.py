"""Check that every joint-space vector of a config has one value per joint of the robot.

The schema cannot check these sizes: the number of joints ``n`` is known only once the
robot is loaded. Gains are checked by the controllers themselves.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from impactpb.config.schema import ExperimentConfig
from impactpb.errors import ConfigError

__all__ = ["check_joint_counts", "check_length"]


def check_length(field_name: str, values: Sequence[Any] | None, n: int) -> None:
    """Check that ``values`` (if given) has ``n`` entries.

    Raises:
        ConfigError: It has not; the message names ``field_name``.
    """
    if values is not None and len(values) != n:
        raise ConfigError(field_name, f"expected {n} values for a {n}-joint robot, "
                                      f"got {len(values)}")


def _check_phi_hat(rows: list[list[float]], n: int) -> None:
    """Check that a ``reference.phi_hat`` matrix is ``n x n``."""
    if len(rows) != n or any(len(r) != n for r in rows):
        shape = f"{len(rows)}x{len(rows[0]) if rows else 0}"
        raise ConfigError(
            "reference.phi_hat",
            f"expected a {n}x{n} matrix for a {n}-joint robot, got {shape}",
        )


def _check_batch_bounds(config: ExperimentConfig, n: int) -> None:
    """Check that every per-joint bound of ``batch.vary`` has ``n`` values."""
    if config.batch is None:
        return
    for key, dist in config.batch.vary.items():
        law = "uniform" if dist.uniform is not None else "normal"
        bounds = dist.uniform if dist.uniform is not None else dist.normal
        for i, b in enumerate(bounds or []):
            if isinstance(b, list) and len(b) != n:
                raise ConfigError(
                    f"batch.vary.{key}.{law}[{i}]",
                    f"expected a number or {n} values for a {n}-joint robot, "
                    f"got {len(b)}",
                )


def check_joint_counts(config: ExperimentConfig, n: int) -> None:
    """Check every joint-space vector of the config against an ``n``-joint robot.

    Args:
        config: The resolved config.
        n: Number of joints of the loaded robot.

    Raises:
        ConfigError: A vector (damping, armature, q_seed, phi_hat, an initial vector, a
            batch bound) has the wrong size; the message names it.
    """
    check_length("robot.damping", config.robot.damping, n)
    check_length("robot.armature", config.robot.armature, n)
    ref = config.reference
    if ref is not None:
        check_length("reference.q_seed", ref.q_seed, n)
        if isinstance(ref.phi_hat, list):
            _check_phi_hat(ref.phi_hat, n)
    for key in ("dq", "ddq", "q", "v"):
        check_length(f"initial.{key}", getattr(config.initial, key), n)
    _check_batch_bounds(config, n)
