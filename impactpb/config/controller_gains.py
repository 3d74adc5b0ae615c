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

from impactpb.config.gain_margins import (
    GainMargins,
    check_period_for_stroke,
    check_sampled_stability,
    coupled_margin_holds,
    gain_margins,
)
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

__all__ = ["AUTO_RATES", "ControllerGains", "auto_control_rate", "controller_gains"]

#: The rates ``sim.control_rate: auto`` tries, lowest first [Hz].
AUTO_RATES = (1000.0, 1250.0, 1500.0, 2000.0, 2500.0, 3000.0, 4000.0, 5000.0, 6000.0,
              8000.0, 10000.0)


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
             restitution: float, update: str = "causal") -> DerivedGains:
    """The rule's gains, every ``m_j`` scaled down while the coupled PD's margin is low.

    The margin (control rate / lowest stable rate) is about proportional to ``1 / scale``,
    so each pass scales by ``0.95 · margin / COUPLED_MARGIN``.
    """
    scale = 1.0
    for _ in range(8):
        d = derive_gains(inertia, dt, period, restitution, scale, update)
        if coupled_margin_holds(inertia, d.kv, d.kp, 1.0 / dt, COUPLED_MARGIN):
            return d
        coupled = gain_margins(inertia, dt, d.kv, d.kp).coupled
        scale *= 0.95 * coupled / COUPLED_MARGIN
    return d  # pragma: no cover - the margin grows as 1 / scale


def _update(config: ExperimentConfig) -> str:
    """The repetitive controller's sampled form of (33) (``controller.update``)."""
    return str(getattr(config.controller, "update", "causal"))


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
        with_margins: Compute the margins (``impactpb check``; the coupled margin is a
            search over control rates). False (the build) only derives the gains, or checks
            that explicit ones are stable at the control rate.

    Returns:
        The gains, with their margins when the arm and the reference are given.

    Raises:
        ConfigError: Derived gains without an arm and reference (``controller.gains``),
            explicit gains whose digital PD is unstable at ``sim.control_rate``, or a
            reference period too short for the stroke the gains follow
            (``reference.period``).
    """
    c = config.controller
    assert isinstance(c, (PDControllerConfig, RepetitiveControllerConfig))
    dt = 1.0 / config.sim.rate
    inertia = None
    if robot is not None and reference is not None:
        inertia = inertia_along_reference(robot, reference)
    if c.auto:
        if inertia is None:
            raise ConfigError("controller.gains", "derived gains (gains: auto) need the arm "
                              "and a reference: give kv, kp (and alpha, beta) or a reference")
        ref = config.reference
        assert ref is not None
        d = _derived(inertia, dt, ref.period, config.impact.restitution, _update(config))
        check_period_for_stroke(inertia, d.kp, ref.period)
        if isinstance(c, RepetitiveControllerConfig):
            margins = (gain_margins(inertia, dt, d.kv, d.kp, d.alpha, d.beta, d.update)
                       if with_margins else None)
            return ControllerGains(d.kv, d.kp, d.alpha, d.beta, d, inertia, margins)
        margins = gain_margins(inertia, dt, d.kv, d.kp) if with_margins else None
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
            explicit_margins = gain_margins(inertia, dt, kv, kp, alpha, beta, _update(config))
        check_sampled_stability(inertia, dt, kv, kp, explicit_margins)
        if config.reference is not None:
            check_period_for_stroke(inertia, kp, config.reference.period)
    return ControllerGains(kv, kp, alpha, beta, None, inertia, explicit_margins)


def _explicit_rate(inertia: InertiaAlongReference, kv: FloatArray, kp: FloatArray) -> float:
    """Lowest rate [Hz] at which explicit gains keep the margins the rule keeps (2 on the PD).

    ``K_v h / m ≤ 1`` and ``K_p h / (K_v + d) ≤ 1`` per joint (margin 2 on Jury's bounds),
    and ``COUPLED_MARGIN`` × the coupled PD's lowest stable rate.
    """
    from impactpb.config.gain_margins import lowest_stable_rate

    kv_d = kv if kv.ndim == 1 else np.diag(kv)
    kp_d = kp if kp.ndim == 1 else np.diag(kp)
    need = max(float(np.max(kv_d / inertia.effective_min)),
               float(np.max(kp_d / np.maximum(kv_d + inertia.damping, 1e-300))))
    kv_m = np.diag(kv_d) if kv.ndim == 1 else kv
    kp_m = np.diag(kp_d) if kp.ndim == 1 else kp
    lowest = lowest_stable_rate(inertia, kv_m, kp_m, AUTO_RATES[0])
    return max(need, np.inf if lowest is None else COUPLED_MARGIN * lowest)


def auto_control_rate(config: ExperimentConfig, robot: Robot, reference: Reference | None
                      ) -> float:
    """The rate ``sim.control_rate: auto`` picks [Hz] (docs/gains.md, "The control rate").

    The lowest of :data:`AUTO_RATES` (1 to 10 kHz) at which the rule gives its full
    bandwidth (:attr:`~impactpb.config.gains_from_arm.DerivedGains.full_bandwidth`: the
    sampled-data cap on ``ω`` does not act, the coupled guard scales nothing, and the
    update's sampled-data bound leaves every β at its condition-(35) value); explicit gains:
    the lowest at which their PD keeps margin 2 (:func:`_explicit_rate`); no controller or
    no reference: the lowest. None of them: 10 kHz.
    """
    c = config.controller
    if reference is None or not isinstance(c, (PDControllerConfig, RepetitiveControllerConfig)):
        return AUTO_RATES[0]
    inertia = inertia_along_reference(robot, reference)
    if not c.auto:
        kv, kp = np.asarray(c.kv, float), np.asarray(c.kp, float)
        if not _fits(inertia.n, kv, kp):
            return AUTO_RATES[0]  # the build reports the sizes
        need = _explicit_rate(inertia, kv, kp)
        return next((r for r in AUTO_RATES if r >= need), AUTO_RATES[-1])
    ref = config.reference
    assert ref is not None
    update = _update(config) if isinstance(c, RepetitiveControllerConfig) else "causal"
    for rate in AUTO_RATES:
        d = _derived(inertia, 1.0 / rate, ref.period, config.impact.restitution, update)
        if d.full_bandwidth or (isinstance(c, PDControllerConfig) and d.omega >= d.omega_wanted
                                and d.scale == 1.0):
            return rate
    return AUTO_RATES[-1]
