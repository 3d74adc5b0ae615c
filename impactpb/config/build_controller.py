"""Build the model-free controller of the ``controller`` section (eqs. (20), (32)-(33)).

The repetitive controller's learning memory is a phase grid of ``(Td + Ts) * control_rate``
points, so its errors about the grid name ``sim.control_rate``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from impactpb.config.controller_gains import ControllerGains, controller_gains
from impactpb.config.gains_from_arm import FloatArray
from impactpb.config.schema import ExperimentConfig
from impactpb.config.schema_control import (
    NoControllerConfig,
    PDControllerConfig,
    RepetitiveControllerConfig,
)
from impactpb.errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.control import Controller, RepetitiveController
    from impactpb.reference import Reference
    from impactpb.robot import Robot

__all__ = ["build_controller", "torque_limit"]


def _horizon_and_dt(config: ExperimentConfig) -> tuple[float, float]:
    """The memory's phase range ``Td + Ts`` and the control period [s].

    Raises:
        ConfigError: One control period is longer than the reference cycle
            (``sim.control_rate``).
    """
    ref = config.reference
    assert ref is not None  # guaranteed by check_consistency
    dt = 1.0 / config.sim.rate
    horizon = ref.period + ref.overrun
    if horizon < dt:
        raise ConfigError(
            "sim.control_rate",
            f"the repetitive controller needs at least one control period per "
            f"reference cycle: 1/control_rate = {dt:g} s > Td + Ts = {horizon:g} s",
        )
    return horizon, dt


def torque_limit(config: ExperimentConfig, robot: Robot | None) -> FloatArray | None:
    """``controller.torque_limit`` as ``τ_max`` (n,) [N·m], or None ('none').

    Raises:
        ConfigError: 'urdf' without a robot, or the URDF gives no effort limit.
    """
    c = config.controller
    value = getattr(c, "torque_limit", "none")
    if value == "none":
        return None
    if value != "urdf":
        return np.asarray(value, dtype=np.float64)
    limits = None if robot is None else np.asarray(robot.effort_limits)
    if limits is None or not np.any(np.isfinite(limits)):
        raise ConfigError("controller.torque_limit",
                          "'urdf': the robot's URDF gives no effort limit; give the values")
    return limits


def _repetitive(config: ExperimentConfig, gains: ControllerGains, n: int,
                limit: FloatArray | None) -> RepetitiveController:
    """The repetitive controller (32)-(33), its memory one reference cycle Td + Ts long.

    Raises:
        ConfigError: One control period is longer than the reference cycle, or the phase
            grid does not fit (both name ``sim.control_rate``), or a gain is invalid.
    """
    from impactpb.control import RepetitiveController

    horizon, dt = _horizon_and_dt(config)
    assert gains.alpha is not None and gains.beta is not None
    c = config.controller
    assert isinstance(c, RepetitiveControllerConfig)
    try:
        return RepetitiveController(
            gains.kv, gains.kp, alpha=gains.alpha, beta=gains.beta, dt=dt, horizon=horizon, n=n,
            torque_limit=limit, update=c.update, filter=c.filter,
            filter_cutoff=c.filter_cutoff, leakage=c.leakage,
        )
    except ConfigError as err:
        if err.field in ("controller.dt", "controller.horizon"):
            # the learning memory's phase grid: (Td + Ts) * control_rate points
            raise ConfigError("sim.control_rate", err.message) from err
        raise


def build_controller(
    config: ExperimentConfig,
    n: int,
    robot: Robot | None = None,
    reference: Reference | None = None,
) -> Controller:
    """The controller of the config, for an ``n``-joint robot.

    Args:
        config: The resolved config.
        n: Number of joints.
        robot: The arm; with ``reference``, derives omitted gains and checks explicit
            ones against the arm's inertia (docs/gains.md).
        reference: The designed reference.

    Returns:
        PassivityPD (20), RepetitiveController (32)-(33) or ZeroTorque.

    Raises:
        ConfigError: A gain does not fit the robot, explicit gains make the digital PD
            unstable at the control rate, or the control rate does not fit the repetitive
            controller's memory.
    """
    from impactpb.control import PassivityPD, ZeroTorque

    c = config.controller
    if isinstance(c, NoControllerConfig):
        return ZeroTorque(n)
    gains = controller_gains(config, robot, reference, with_margins=False)
    limit = torque_limit(config, robot)
    if isinstance(c, PDControllerConfig):
        return PassivityPD(gains.kv, gains.kp, n, torque_limit=limit)
    assert isinstance(c, RepetitiveControllerConfig)
    return _repetitive(config, gains, n, limit)
