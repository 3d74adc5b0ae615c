"""The gains a controller is built with: the config's own, or derived from the arm.

``controller.gains: auto`` (or every gain omitted) derives ``K_v``, ``K_p``, ``α``, ``β``
from the arm's inertia along the designed reference by the rule of ``docs/gains.md``
(:mod:`impactpb.config.gains_from_arm`). Explicit gains are used as written (the paper's
config is unchanged bit for bit) and refused when their digital PD is unstable at the
control rate (:func:`~impactpb.config.gain_margins.check_sampled_stability`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from impactpb.config.gain_margins import GainMargins, check_sampled_stability, gain_margins
from impactpb.config.gains_from_arm import (
    COUPLED_MARGIN,
    DerivedGains,
    FloatArray,
    InertiaAlongReference,
    derive_gains,
    inertia_along_reference,
)
from impactpb.config.schema import ExperimentConfig
from impactpb.config.schema_control import PDControllerConfig, RepetitiveControllerConfig
from impactpb.errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.reference import Reference
    from impactpb.robot import Robot

__all__ = ["ControllerGains", "controller_gains"]


@dataclass(frozen=True)
class ControllerGains:
    """The gains of a PD (20) or repetitive (32)-(33) controller, and their provenance.

    Attributes:
        kv: ``K_v`` ``(n,)`` or ``(n, n)`` [N·m·s/rad].
        kp: ``K_p`` ``(n,)`` or ``(n, n)`` [N·m/rad].
        alpha: ``α`` [1/s] (None for a PD).
        beta: ``β`` [N·m·s/rad]: a float (the paper), ``(n,)`` or ``(n, n)`` (None for a PD).
        derived: The rule's output when the gains are derived (``gains: auto``), else None.
        inertia: The inertia along the reference, when the arm and reference were given.
        margins: The gains' margins on the arm (``docs/gains.md``), likewise.
    """

    kv: FloatArray
    kp: FloatArray
    alpha: float | None
    beta: float | FloatArray | None
    derived: DerivedGains | None
    inertia: InertiaAlongReference | None
    margins: GainMargins | None


def _derived(inertia: InertiaAlongReference, dt: float, period: float,
             restitution: float) -> DerivedGains:
    """The rule's gains, every ``m_j`` scaled down while the coupled PD's margin is low.

    The margin (control rate / lowest stable rate) is about proportional to ``1 / scale``,
    so each pass scales by ``0.95 · margin / COUPLED_MARGIN``.
    """
    scale = 1.0
    for _ in range(8):
        d = derive_gains(inertia, dt, period, restitution, scale)
        coupled = gain_margins(inertia, dt, d.kv, d.kp).coupled
        if coupled >= COUPLED_MARGIN:
            return d
        scale *= 0.95 * coupled / COUPLED_MARGIN
    return d  # pragma: no cover - the margin grows as 1 / scale


def _fits(n: int, *gains: FloatArray) -> bool:
    """Whether every gain is ``(n,)`` or ``(n, n)``."""
    return all(g.shape in ((n,), (n, n)) for g in gains)


def controller_gains(
    config: ExperimentConfig, robot: Robot | None = None, reference: Reference | None = None,
    with_margins: bool = True,
) -> ControllerGains:
    """The gains of the config's PD or repetitive controller.

    Args:
        config: The resolved config (its controller is ``pd`` or ``repetitive``).
        robot: The arm, needed for derived gains and for the checks of explicit ones.
        reference: The designed reference, likewise.
        with_margins: Compute the margins of explicit gains (``impactpb check``; their coupled
            margin is a search over control rates). False (the build) only checks that
            explicit gains are stable at the control rate.

    Returns:
        The gains, with their margins when the arm and the reference are given.

    Raises:
        ConfigError: Derived gains without an arm and reference (``controller.gains``), or
            explicit gains whose digital PD is unstable at ``sim.control_rate``.
    """
    c = config.controller
    assert isinstance(c, (PDControllerConfig, RepetitiveControllerConfig))
    dt = 1.0 / config.sim.control_rate
    inertia = None
    if robot is not None and reference is not None:
        inertia = inertia_along_reference(robot, reference)
    if c.auto:
        if inertia is None:
            raise ConfigError("controller.gains", "derived gains (gains: auto) need the arm "
                              "and a reference: give kv, kp (and alpha, beta) or a reference")
        ref = config.reference
        assert ref is not None
        d = _derived(inertia, dt, ref.period, config.impact.restitution)
        if isinstance(c, RepetitiveControllerConfig):
            margins = gain_margins(inertia, dt, d.kv, d.kp, d.alpha, d.beta)
            return ControllerGains(d.kv, d.kp, d.alpha, d.beta, d, inertia, margins)
        margins = gain_margins(inertia, dt, d.kv, d.kp)
        return ControllerGains(d.kv, d.kp, None, None, d, inertia, margins)
    kv, kp = np.asarray(c.kv, float), np.asarray(c.kp, float)
    alpha: float | None = None
    beta: float | FloatArray | None = None
    if isinstance(c, RepetitiveControllerConfig):
        alpha = c.alpha
        beta = c.beta if isinstance(c.beta, float) else np.asarray(c.beta, float)
    explicit_margins: GainMargins | None = None
    if inertia is not None and _fits(inertia.n, kv, kp):  # the controller reports sizes
        if with_margins:
            explicit_margins = gain_margins(inertia, dt, kv, kp, alpha, beta)
        check_sampled_stability(inertia, dt, kv, kp, explicit_margins)
    return ControllerGains(kv, kp, alpha, beta, None, inertia, explicit_margins)
