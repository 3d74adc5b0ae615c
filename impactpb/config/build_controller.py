"""Build the model-free controller of the ``controller`` section (eqs. (20), (32)-(33)).

The repetitive controller's learning memory is a phase grid of ``(Td + Ts) * control_rate``
points, so its errors about the grid name ``sim.control_rate``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from impactpb.config.schema import ExperimentConfig
from impactpb.config.schema_control import (
    NoControllerConfig,
    PDControllerConfig,
    RepetitiveControllerConfig,
)
from impactpb.errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.control import Controller, RepetitiveController

__all__ = ["build_controller"]


def _repetitive(
    config: ExperimentConfig, c: RepetitiveControllerConfig, n: int
) -> RepetitiveController:
    """The repetitive controller (32)-(33), its memory one reference cycle Td + Ts long.

    Raises:
        ConfigError: One control period is longer than the reference cycle, or the phase
            grid does not fit (both name ``sim.control_rate``), or a gain is invalid.
    """
    from impactpb.control import RepetitiveController

    ref = config.reference
    assert ref is not None  # guaranteed by check_consistency
    dt = 1.0 / config.sim.control_rate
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


def build_controller(config: ExperimentConfig, n: int) -> Controller:
    """The controller of the config, for an ``n``-joint robot.

    Args:
        config: The resolved config.
        n: Number of joints.

    Returns:
        PassivityPD (20), RepetitiveController (32)-(33) or ZeroTorque.

    Raises:
        ConfigError: A gain does not fit the robot, or the control rate does not fit the
            repetitive controller's memory.
    """
    from impactpb.control import PassivityPD, ZeroTorque

    c = config.controller
    if isinstance(c, PDControllerConfig):
        return PassivityPD(np.asarray(c.kv, float), np.asarray(c.kp, float), n)
    if isinstance(c, RepetitiveControllerConfig):
        return _repetitive(config, c, n)
    assert isinstance(c, NoControllerConfig)
    return ZeroTorque(n)
