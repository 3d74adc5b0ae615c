"""Margins of a controller's gains against the arm (docs/gains.md), and the stability check.

Per joint ``j`` with ``m`` the smallest effective inertia ``1/(R⁻¹)_jj`` and ``M`` the
largest ``R_jj`` along the reference
(:class:`~impactpb.config.gains_from_arm.InertiaAlongReference`) and ``h`` the control
period, each margin is ``bound / value`` (> 1: the inequality holds, by that factor):

- ``pd``: sampled-data stability of the zero-order-hold PD on the joint's inertia,
  ``K_v h / m < 2`` and ``K_p h / K_v < 2`` (``K_v + d`` with the joint's damping ``d``;
  Jury's test of the discretised
  ``m q̈ = −K_v q̇ − K_p q``; ``K_v h / m < 2`` is necessary for the coupled arm too:
  ``λ_max(R⁻¹K_v) = λ_max(K_v^½ R⁻¹ K_v^½) ≥ K_v,j (R⁻¹)_jj``);
- ``coupled``: the control rate over the lowest rate at which the discretised coupled loop
  ``R q̈ + D q̇ = −K_v q̇ − K_p q`` is stable (spectral radius ≤ 1 at every sampled
  posture; inertia frozen, Coriolis and gravity left out, the damping ``D`` exact);
- ``v21``: V of eq. (21) positive definite, ``α < (K_v + √(K_v² + 4 M K_p)) / (2M)``;
- ``vdot``: ``K_v − α R ≻ 0`` of V's derivative, per joint ``α M < K_v`` (necessary) and
  for the coupled arm ``α < min_s λ_min(R⁻¹ K_v)`` (``vdot_coupled``, a scalar);
- ``c35_v``, ``c35_p``: condition (35), ``β < K_v + d`` (the arm's damping ``d`` adds to
  ``K_v``) and ``β α < K_p``;
- ``nyquist``: the growth per cycle of the update (33)'s fastest-growing mode on the joint
  alone (its damping exact): ``update: literal``, the Nyquist mode on ``m = R_jj``,
  ``|1 − β G(−1)| − 1`` (:func:`~impactpb.config.gains_from_arm.nyquist_gain`);
  ``update: causal``, ``max_θ |1 − β e^{jθ} G(e^{jθ})| − 1`` on the smallest effective
  inertia (:func:`~impactpb.config.gains_from_arm.learning_growth`); a rate per cycle,
  ≤ 0: every mode decays;
- ``learning``: the update's contraction per cycle of a slow error, ``β α / K_p``.

:func:`check_sampled_stability` raises a :class:`ConfigError` naming the joint, the bound
and the control rate that would make explicit gains stable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from impactpb.config.gains_from_arm import (
    FloatArray,
    InertiaAlongReference,
    learning_growth,
)
from impactpb.errors import ConfigError

__all__ = [
    "MIN_CYCLE_RATIO",
    "GainMargins",
    "alpha_max",
    "check_period_for_stroke",
    "check_sampled_stability",
    "coupled_margin_holds",
    "gain_margins",
    "lowest_stable_rate",
    "spectral_radius",
]

#: Highest control rate searched for the rate that makes explicit gains stable [Hz].
MAX_RATE = 1e7
#: Smallest ``ω_n Td / 2π`` of the slowest joint (``ω_n = √(K_p / M)``) that can follow the
#: stroke: below it the PD follows less than ``MIN_CYCLE_RATIO² ≈ 1.6 %`` of it.
MIN_CYCLE_RATIO = 0.125
#: Slack on the spectral radius 1 (a zero gain leaves an eigenvalue on the unit circle).
STABLE_TOL = 1e-9


@dataclass(frozen=True)
class GainMargins:
    """Per-joint margins of gains (module docstring); ``(n,)`` arrays unless noted.

    Attributes:
        pd_v: ``2 / (K_v h / m)``.
        pd_p: ``2 (K_v + d) / (K_p h)``.
        coupled: Control rate / lowest stable rate of the coupled loop (a scalar).
        v21: Positive definiteness of V (21): ``α_max / α``.
        vdot: ``K_v / (α M)``.
        vdot_coupled: ``min_s λ_min(R⁻¹ K_v) / α`` (a scalar).
        c35_v: ``(K_v + d) / β``.
        c35_p: ``K_p / (α β)``.
        nyquist: Growth per cycle of the update's Nyquist mode [-].
        learning: Contraction per cycle of a slow error by the update ``β α / K_p`` [-].
    """

    pd_v: FloatArray
    pd_p: FloatArray
    coupled: float
    v21: FloatArray
    vdot: FloatArray
    vdot_coupled: float
    c35_v: FloatArray
    c35_p: FloatArray
    nyquist: FloatArray
    learning: FloatArray


def _matrix(gain: ArrayLike, n: int) -> FloatArray:
    """A gain (scalar, ``(n,)`` or ``(n, n)``) as an ``(n, n)`` matrix."""
    g = np.asarray(gain, dtype=np.float64)
    if g.ndim == 0:
        return float(g) * np.eye(n)
    if g.ndim == 1:
        return np.diag(g)
    return g


def _alpha_r(inertia: InertiaAlongReference, kv: FloatArray) -> float:
    """``min_s λ_min(R⁻¹ K_v)`` [1/s] over the sampled postures."""
    return float(min(np.min(np.real(np.linalg.eigvals(np.linalg.solve(r, kv))))
                     for r in inertia.matrices))


def alpha_max(inertia: InertiaAlongReference, kv: ArrayLike, kp: ArrayLike) -> FloatArray:
    """Per joint, the largest α keeping V (21) positive definite [1/s], (n,).

    ``α_max = (K_v + √(K_v² + 4 M K_p)) / (2M)`` with the diagonal gains and M the joint's
    largest diagonal inertia along the reference.
    """
    n = inertia.n
    kv_d, kp_d = np.diag(_matrix(kv, n)), np.diag(_matrix(kp, n))
    m_max = inertia.diag_max
    return np.asarray((kv_d + np.sqrt(kv_d * kv_d + 4.0 * m_max * kp_d)) / (2.0 * m_max))


def _ratio(bound: FloatArray, value: FloatArray) -> FloatArray:
    """``bound / value`` with ``inf`` where the value is 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(value > 0.0, bound / np.where(value > 0.0, value, 1.0), np.inf)
    return np.asarray(out, dtype=np.float64)


def spectral_radius(inertia: InertiaAlongReference, kv: FloatArray, kp: FloatArray,
                    dt: float) -> float:
    """Largest spectral radius of the ZOH-discretised ``R q̈ + D q̇ = −K_v q̇ − K_p q``.

    Over the sampled postures; the plant ``(q, q̇)' = A (q, q̇) + B τ`` with
    ``A = [[0, I], [0, −R⁻¹D]]``, ``B = [[0], [R⁻¹]]`` is discretised exactly over one
    control period (``expm`` of the augmented matrix, as the integrator treats the damping
    exactly) and closed by the held ``τ = −K_p q − K_v q̇``.
    """
    from scipy.linalg import expm

    n = inertia.n
    mats = inertia.matrices
    r_inv = np.linalg.inv(mats)
    aug = np.zeros((len(mats), 3 * n, 3 * n))
    aug[:, :n, n:2 * n] = np.eye(n)
    aug[:, n:2 * n, n:2 * n] = -r_inv * inertia.damping[None, None, :]
    aug[:, n:2 * n, 2 * n:] = r_inv
    e = expm(aug * dt)
    closed = e[:, :2 * n, :2 * n] - e[:, :2 * n, 2 * n:] @ np.hstack([kp, kv])
    if not np.all(np.isfinite(closed)):  # an absurd damping or gain overflows: not stable
        return float("inf")
    return float(np.max(np.abs(np.linalg.eigvals(closed))))


def gain_margins(inertia: InertiaAlongReference, dt: float, kv: ArrayLike, kp: ArrayLike,
                 alpha: float | None = None, beta: ArrayLike | None = None,
                 update: str = "causal") -> GainMargins:
    """The margins of gains on the arm at control period ``dt`` [s] (module docstring).

    Args:
        inertia: The inertia along the reference.
        dt: Control period ``h`` [s].
        kv: ``K_v`` (scalar, ``(n,)`` or ``(n, n)``) [N·m·s/rad].
        kp: ``K_p`` [N·m/rad].
        alpha: ``α`` [1/s], or None (a PD: the learning margins are ``inf`` / 0).
        beta: ``β`` [N·m·s/rad], or None.
        update: The update (33)'s sampled form, ``"causal"`` or ``"literal"``.
    """
    n = inertia.n
    kv_m, kp_m = _matrix(kv, n), _matrix(kp, n)
    kv_d, kp_d = np.diag(kv_m).copy(), np.diag(kp_m).copy()
    m, m_max = inertia.effective_min, inertia.diag_max
    b = kv_d * dt / m
    a = 0.0 if alpha is None else float(alpha)
    beta_d = np.zeros(n) if beta is None else np.diag(_matrix(beta, n)).copy()
    m_learn = inertia.diag_min if update == "literal" else inertia.effective_min
    nyquist = np.array([learning_growth(m_learn[j], inertia.damping[j], kv_d[j], kp_d[j], a,
                                        dt, beta_d[j], update)
                        if b[j] < 2.0 else np.inf for j in range(n)])
    with np.errstate(divide="ignore", invalid="ignore"):
        learning = np.where(kp_d > 0.0, beta_d * a / np.where(kp_d > 0, kp_d, 1.0), 0.0)
    lowest = lowest_stable_rate(inertia, kv_m, kp_m, 1.0 / dt)
    return GainMargins(
        pd_v=_ratio(np.full(n, 2.0), b), pd_p=_ratio(2.0 * (kv_d + inertia.damping), kp_d * dt),
        coupled=0.0 if lowest is None else 1.0 / (dt * lowest),
        v21=_ratio(alpha_max(inertia, kv_m, kp_m), np.full(n, a)), vdot=_ratio(kv_d, a * m_max),
        vdot_coupled=np.inf if a == 0.0 else _alpha_r(inertia, kv_m) / a,
        c35_v=_ratio(kv_d + inertia.damping, beta_d), c35_p=_ratio(kp_d, a * beta_d),
        nyquist=np.asarray(nyquist, dtype=np.float64),
        learning=np.asarray(learning, dtype=np.float64))


def _stable(inertia: InertiaAlongReference, kv: FloatArray, kp: FloatArray,
            rate: float) -> bool:
    """Whether the coupled digital PD is stable at ``rate`` [Hz] (a zero gain: |z| = 1)."""
    return spectral_radius(inertia, kv, kp, 1.0 / rate) <= 1.0 + STABLE_TOL


def coupled_margin_holds(inertia: InertiaAlongReference, kv: ArrayLike, kp: ArrayLike,
                         rate: float, margin: float) -> bool:
    """Whether the coupled PD's margin (rate / lowest stable rate) is at least ``margin``.

    One spectral radius, at ``rate / margin``, instead of the search of
    :func:`lowest_stable_rate` (the loop is stable above its lowest stable rate).
    """
    n = inertia.n
    return _stable(inertia, _matrix(kv, n), _matrix(kp, n), rate / margin)


def lowest_stable_rate(inertia: InertiaAlongReference, kv: FloatArray, kp: FloatArray,
                       rate: float) -> float | None:
    """Lowest control rate [Hz] (to 1 %) at which the coupled digital PD is stable.

    Searched by bisection below ``rate`` (down to ``rate / 1000``) when stable there, else
    above it up to :data:`MAX_RATE`; None when not even that rate is stable.
    """
    if _stable(inertia, kv, kp, rate):
        lo, hi = rate * 1e-3, rate
        if _stable(inertia, kv, kp, lo):
            return lo
    else:
        lo, hi = rate, MAX_RATE
        if not _stable(inertia, kv, kp, hi):
            return None
    while hi > 1.01 * lo:
        mid = float(np.sqrt(lo * hi))
        if _stable(inertia, kv, kp, mid):
            hi = mid
        else:
            lo = mid
    return hi


def _round_up(x: float) -> float:
    """``x`` rounded up to 4 significant digits (a rate that is still stable)."""
    step = 10.0 ** (np.floor(np.log10(x)) - 3)
    return float(np.ceil(x / step) * step)


def check_sampled_stability(inertia: InertiaAlongReference, dt: float, kv: ArrayLike,
                            kp: ArrayLike, margins: GainMargins | None = None) -> None:
    """Refuse explicit gains whose digital PD is unstable at the control period ``dt``.

    Raises:
        ConfigError: ``K_v h / R_jj ≥ 2`` or ``K_p h / K_v ≥ 2`` on a joint, or the coupled
            loop's spectral radius is ≥ 1 (field ``controller.kv`` or ``controller.kp``);
            the message names the joint, the bound and the rate that would be stable.
    """
    n = inertia.n
    kv_m, kp_m = _matrix(kv, n), _matrix(kp, n)
    rate = 1.0 / dt
    kv_d, kp_d = np.diag(kv_m), np.diag(kp_m)
    pd_v = _ratio(np.full(n, 2.0), kv_d * dt / inertia.effective_min)
    pd_p = _ratio(2.0 * (kv_d + inertia.damping), kp_d * dt)
    coupled_ok = (margins.coupled >= 1.0 if margins is not None
                  else _stable(inertia, kv_m, kp_m, rate))  # one spectral radius, not a search
    if np.all(pd_v > 1.0) and np.all(pd_p > 1.0) and coupled_ok:
        return
    marg = gain_margins(inertia, dt, kv_m, kp_m) if margins is None else margins
    stable = lowest_stable_rate(inertia, kv_m, kp_m, rate)
    fix = ("no control rate up to 1e7 Hz makes them stable" if stable is None
           else f"stable from sim.control_rate = {_round_up(stable):g} Hz")
    names = inertia.joint_names
    if np.any(marg.pd_v <= 1.0):
        j = int(np.argmin(marg.pd_v))
        kvj, mj = float(kv_m[j, j]), float(inertia.effective_min[j])
        raise ConfigError("controller.kv", (
            f"joint {names[j]}: Kv·h/m = {kvj:g} × {dt:g} / {mj:.3g} = {kvj * dt / mj:.3g} "
            f"≥ 2 (m = 1/(R⁻¹)_jj, its smallest effective inertia along the reference), the "
            f"digital PD diverges on this joint at {rate:g} Hz; {fix}, "
            f"or Kv ≤ {2.0 * mj / dt:.3g} N·m·s/rad at this rate (gains: auto derives them, "
            "docs/gains.md)"))
    if np.any(marg.pd_p <= 1.0):
        j = int(np.argmin(marg.pd_p))
        raise ConfigError("controller.kp", (
            f"joint {names[j]}: Kp·h/Kv = {kp_m[j, j] * dt / kv_m[j, j]:.3g} ≥ 2, the digital "
            f"PD diverges at {rate:g} Hz; {fix} (gains: auto derives them, docs/gains.md)"))
    raise ConfigError("controller.kv", (
        f"the coupled digital PD diverges at {rate:g} Hz (spectral radius > 1 at a "
        f"posture of the reference); {fix} "
        "(gains: auto derives them, docs/gains.md)"))


def check_period_for_stroke(inertia: InertiaAlongReference, kp: ArrayLike,
                            period: float) -> None:
    """Refuse a reference period too short for the stroke the gains can follow.

    A joint's PD (20) follows the reference like ``M q̈ + K_v q̇ + K_p q = K_p q_r + …``: at
    the cycle's fundamental ``2π / Td`` far above its natural frequency
    ``ω_n = √(K_p / M)`` (``M = max_s R_jj``) it follows the fraction
    ``≈ (ω_n Td / 2π)²`` of the stroke. Below :data:`MIN_CYCLE_RATIO` (1 %) an arm started
    off the reference settles at the stroke's mean, on the free side, and never strikes.
    Measured on the paper arm with its own gains and initial error (``Ts = 0.3 Td``, 15 s):
    0 impacts for ``Td ≤ 0.085`` s (ratio ≤ 0.133), ≥ 150 for ``Td ≥ 0.09`` s (≥ 0.141);
    the bound 0.125 refuses ``Td < 0.079`` s there, the runs in between strike nothing.

    Raises:
        ConfigError: ``reference.period``, naming the slowest joint, its ``ω_n`` and the
            shortest period the gains can follow.
    """
    n = inertia.n
    kp_d = np.diag(_matrix(kp, n))
    omega_n = np.sqrt(np.maximum(kp_d, 0.0) / inertia.diag_max)
    j = int(np.argmin(omega_n))
    ratio = float(omega_n[j]) * period / (2.0 * np.pi)
    if ratio >= MIN_CYCLE_RATIO:
        return
    shortest = 2.0 * np.pi * MIN_CYCLE_RATIO / float(omega_n[j]) if omega_n[j] > 0 else np.inf
    raise ConfigError("reference.period", (
        f"Td = {period:g} s is too short for the stroke: joint {inertia.joint_names[j]}'s "
        f"closed-loop natural frequency sqrt(Kp/M) = {omega_n[j]:.3g} rad/s gives "
        f"omega_n·Td/2pi = {ratio:.3g} < {MIN_CYCLE_RATIO:g}, so the PD follows about "
        f"{100.0 * ratio * ratio:.2g} % of the stroke and the arm would not strike; lengthen "
        f"reference.period to >= {shortest:.3g} s or raise the gains (gains: auto with "
        "sim.control_rate: auto, docs/gains.md)"))
