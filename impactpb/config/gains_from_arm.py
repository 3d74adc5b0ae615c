"""Gains from the arm: ``K_v``, ``K_p``, ``α``, ``β`` per joint from its inertia (docs/gains.md).

The reference is designed before the controller, so the joint postures the arm will pass
through are known: :func:`inertia_along_reference` samples the inertia matrix ``R(q_r(s))``
(armature included) over the reference cycle ``0 ≤ s ≤ Td + Ts``. :func:`derive_gains`
turns the smallest diagonal entry ``m_j = min_s R_jj`` of each joint, the control period
``h``, the
reference period ``Td`` and the restitution ``e`` into gains by the rule of
``docs/gains.md``, every factor of which comes from one inequality:

- one closed-loop natural frequency ``ω`` for every joint, ``K_p = ω² m``,
  ``K_v = 2ζω m`` with ``ζ = 1`` (critical damping); with the joint's URDF damping ``d``,
  ``K_p = ω² m + ω d`` keeps the slow pole of ``m s² + (K_v + d) s + K_p`` at ``ω``
  (a heavily damped joint would otherwise creep at ``K_p / (K_v + d)``);
- ``ω`` large enough that the error decays within a cycle
  (``ω ≥ 2π·CYCLES_PER_PERIOD / Td``) and that the impact's velocity jump, up to
  ``(1 + e)`` times the impact speed, decays by ``IMPACT_DECAY`` before the next impact;
- ``ω`` small enough for the sampled-data stability of the digital PD (zero-order hold):
  ``K_v h / m ≤ PD_BOUND`` (the bound of stability is 2);
- ``α = ω / 2``: per joint, ``V`` of eq. (21) is positive definite for
  ``α < (1 + √2) ω`` and its derivative needs ``K_v − α R_jj > 0``, i.e. ``α < 2ω``
  (the coupled form ``K_v − α R ≻ 0`` is reported by the margins, not imposed);
- ``β_j`` below ``LEARNING_FRACTION`` of both bounds of condition (35),
  ``β < K_v + d`` (the damping adds to ``K_v`` in V's derivative: ``u_d`` of (34) carries
  ``D q̇_d``) and ``β < K_p / α``, and below the sampled-data bound of the update (33),
  whose per-cycle gain at frequency θ is ``1 − β w(θ)``: with ``update: literal``
  (``w = G``) its Nyquist mode grows by ``|1 − β G(−1)| − 1`` per cycle
  (:func:`nyquist_gain`; ``≈ β h / (m (2 − K_v h / m))`` undamped), kept
  ``≤ NYQUIST_GROWTH``; with ``update: causal`` (``w = z G``, the default) no mode may grow
  by more than ``NYQUIST_GROWTH`` (:func:`learning_response`) on the joint's smallest
  effective inertia, and β takes ``LEARNING_FRACTION`` of that bound;
- the coupled loop: when the discretised coupled PD's margin (control rate over the lowest
  stable rate) is below ``COUPLED_MARGIN``, every ``m_j`` is scaled down until it is not.

Model-aware, like the reference design: it runs once, at build time; the controller it
configures stays model-free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from impactpb.errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.reference import Reference
    from impactpb.robot import Robot

__all__ = [
    "COUPLED_MARGIN",
    "CYCLES_PER_PERIOD",
    "DAMPING_RATIO",
    "IMPACT_DECAY",
    "LEARNING_FRACTION",
    "NYQUIST_GROWTH",
    "PD_BOUND",
    "DerivedGains",
    "InertiaAlongReference",
    "derive_gains",
    "inertia_along_reference",
    "learning_growth",
    "learning_response",
    "nyquist_gain",
    "nyquist_growth",
    "sampled_beta_bound",
]

FloatArray = NDArray[np.float64]

#: Damping ratio ζ of every joint's PD (critical damping).
DAMPING_RATIO = 1.0
#: Target of ``K_v h / m`` (sampled-data stability of the ZOH PD needs < 2: margin 4).
PD_BOUND = 0.5
#: Natural periods of the closed loop per reference period: ``ω ≥ 2π·5 / Td``.
CYCLES_PER_PERIOD = 5.0
#: Factor by which the error left by an impact decays before the next one.
IMPACT_DECAY = 1e-3
#: Fraction of the bounds of condition (35) taken by β (margin 1 / 0.5 = 2).
LEARNING_FRACTION = 0.5
#: Largest growth per cycle of a mode of the sampled update (33) (literal: the Nyquist mode).
NYQUIST_GROWTH = 0.01
#: Smallest margin of the coupled digital PD (control rate / lowest stable rate) the derived
#: gains keep; below it every ``m_j`` is scaled down (``controller_gains``).
COUPLED_MARGIN = 2.0
#: Reference phases at which the inertia is sampled.
SAMPLES = 65
#: Frequencies ``θ = ω h`` [rad/tick] at which the causal update's gain is checked:
#: log-spaced from 10⁻⁵ π to π (a slow error learns at ``θ → 0``, the tick's mode at π).
THETAS = np.pi * np.logspace(-5.0, 0.0, 400)


@dataclass(frozen=True)
class InertiaAlongReference:
    """The arm's inertia matrix sampled along the reference cycle.

    Attributes:
        joint_names: Joint names, ``(n,)``.
        phases: Sampled phases ``s`` ``(S,)`` [s] on ``[0, Td + Ts]``.
        matrices: ``R(q_r(s))`` ``(S, n, n)`` [kg·m²] (armature included).
        diag_min: Smallest ``R_jj`` along the reference ``(n,)`` [kg·m²].
        diag_max: Largest ``R_jj`` along the reference ``(n,)`` [kg·m²].
        effective_min: Smallest effective inertia ``1 / (R⁻¹)_jj`` along the reference
            ``(n,)`` [kg·m²]: what joint ``j`` feels when the other joints are free
            (``≤ R_jj``); the ``m`` of the sampled-data margins.
        damping: The arm's joint damping ``D`` ``(n,)`` [N·m·s/rad] (the URDF's or the
            config's).
    """

    joint_names: tuple[str, ...]
    phases: FloatArray
    matrices: FloatArray
    diag_min: FloatArray
    diag_max: FloatArray
    effective_min: FloatArray
    damping: FloatArray

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_names)


@dataclass(frozen=True)
class DerivedGains:
    """Gains of the rule of ``docs/gains.md`` (diagonal; β per joint).

    Attributes:
        kv: ``K_v`` per joint ``(n,)`` [N·m·s/rad].
        kp: ``K_p`` per joint ``(n,)`` [N·m/rad].
        alpha: ``α`` [1/s].
        beta: ``β`` per joint ``(n,)`` [N·m·s/rad].
        omega: Closed-loop natural frequency ``ω`` [rad/s].
        omega_wanted: ``ω`` the reference asks for before the sampled-data cap [rad/s].
        omega_cap: Largest ``ω`` the sampled-data bound allows at this rate [rad/s].
        scale: The factor on the inertias the coupled-loop guard applied (1: none).
        beta_35: ``β`` condition (35) alone allows (``LEARNING_FRACTION`` of its bounds)
            ``(n,)``; ``beta < beta_35`` where the update's sampled-data bound acts.
        update: The update (33)'s sampled form the β bound was computed for.
    """

    kv: FloatArray
    kp: FloatArray
    alpha: float
    beta: FloatArray
    omega: float
    omega_wanted: float
    omega_cap: float
    scale: float = 1.0
    beta_35: FloatArray | None = None
    update: str = "causal"

    @property
    def full_bandwidth(self) -> bool:
        """Whether the rule gave what it wants (``sim.control_rate: auto``).

        ``ω = ω_wanted``, no coupled scaling, and every β at its condition-(35) value (the
        sampled-data bounds do not act).
        """
        beta_ok = self.beta_35 is None or bool(
            np.all(self.beta >= self.beta_35 * (1.0 - 1e-9)))
        return self.omega >= self.omega_wanted * (1.0 - 1e-12) and self.scale == 1.0 and beta_ok


def inertia_along_reference(
    robot: Robot, reference: Reference, samples: int = SAMPLES
) -> InertiaAlongReference:
    """Sample ``R(q_r(s))`` at ``samples`` phases of ``[0, Td + Ts]``.

    Args:
        robot: The arm (its inertia matrix, armature included).
        reference: The designed reference.
        samples: Number of phases.

    Returns:
        The sampled inertia.
    """
    phases = np.linspace(0.0, float(reference.period) + float(reference.overrun), samples)
    q_r = np.asarray(reference.evaluate(phases)[0], dtype=np.float64)
    mats = np.asarray(robot.mass_matrix(q_r), dtype=np.float64).reshape(
        samples, robot.n, robot.n)
    diag = np.diagonal(mats, axis1=1, axis2=2)
    effective = 1.0 / np.diagonal(np.linalg.inv(mats), axis1=1, axis2=2)
    return InertiaAlongReference(
        joint_names=tuple(robot.joint_names), phases=phases, matrices=mats,
        diag_min=diag.min(axis=0), diag_max=diag.max(axis=0),
        effective_min=effective.min(axis=0),
        damping=np.array(robot.damping, dtype=np.float64))


def nyquist_gain(m: float, d: float, kv: float, kp: float, alpha: float, h: float) -> float:
    """``G(−1)``: the closed loop's gain from the held feedforward to ``q̇ + α q`` at Nyquist.

    One joint ``m q̈ + d q̇ = τ`` (``d`` exact), ``τ = −K_p q − K_v q̇ + u`` held over ``h``;
    the update (33) corrects ``u`` at tick ``k`` with ``e = q̇ + α q`` at tick ``k``, which
    ``u`` of tick ``k − 1`` produced, so ``G(z) = C (zI − Φ_cl)⁻¹ Γ``, ``C = [α, 1]``. The
    Nyquist mode of the update grows by ``|1 − β G(−1)|`` per cycle; undamped,
    ``G(−1) ≈ −h / (m (2 − K_v h / m))``.
    """
    from scipy.linalg import expm

    aug = np.array([[0.0, 1.0, 0.0], [0.0, -d / m, 1.0 / m], [0.0, 0.0, 0.0]]) * h
    e = expm(aug)
    phi, gam = e[:2, :2], e[:2, 2]
    closed = phi - np.outer(gam, [kp, kv])
    x = np.linalg.solve(-np.eye(2) - closed, gam)
    return float(alpha * x[0] + x[1])


def learning_response(m: float, d: float, kv: float, kp: float, alpha: float, h: float,
                      update: str = "causal", thetas: FloatArray = THETAS) -> NDArray[Any]:
    """``w(θ)``: the update's correction of ``e = q̇ + α q`` per unit of feedforward.

    The per-cycle gain of the update at frequency ``θ`` [rad/tick] is ``1 − β w(θ)``:
    ``w = G(e^{jθ})`` for ``update: literal`` (grid point ``k`` learns from the error of
    tick ``k``, which ``u(k)`` does not change through the hold) and ``w = e^{jθ} G``
    for ``update: causal`` (it learns from tick ``k + 1``, the first error ``u(k)`` acts on),
    ``G(z) = C (zI − Φ_cl)⁻¹ Γ`` the joint's closed loop of :func:`nyquist_gain`.

    Returns:
        ``w`` at ``thetas``, complex ``(len(thetas),)``.
    """
    from scipy.linalg import expm

    aug = np.array([[0.0, 1.0, 0.0], [0.0, -d / m, 1.0 / m], [0.0, 0.0, 0.0]]) * h
    e = expm(aug)
    a = e[:2, :2] - np.outer(e[:2, 2], [kp, kv])
    g1, g2 = e[:2, 2]
    z = np.exp(1j * np.asarray(thetas, dtype=np.float64))
    det = (z - a[0, 0]) * (z - a[1, 1]) - a[0, 1] * a[1, 0]
    with np.errstate(divide="ignore", invalid="ignore"):  # a pole on the circle: inf/nan
        x1 = ((z - a[1, 1]) * g1 + a[0, 1] * g2) / det  # (zI − A)⁻¹ Γ by the 2×2 adjugate
        x2 = (a[1, 0] * g1 + (z - a[0, 0]) * g2) / det
    w = alpha * x1 + x2
    return z * w if update == "causal" else w


def sampled_beta_bound(m: float, d: float, kv: float, kp: float, alpha: float, h: float,
                       update: str = "causal") -> float:
    """Largest ``β`` [N·m·s/rad] whose update grows no mode by more than NYQUIST_GROWTH.

    ``|1 − β w| ≤ 1 + g`` at each ``θ`` holds for ``β ≤ (Re w + √((Re w)² + |w|²((1+g)² −
    1))) / |w|²``; the bound is the smallest over the frequencies (literal: the Nyquist
    mode alone, ``0.01 / |G(−1)|`` when ``G(−1) < 0``).
    """
    if update == "literal":
        g = nyquist_gain(m, d, kv, kp, alpha, h)
        return float(NYQUIST_GROWTH / abs(g)) if g < 0.0 else 2.0 / max(g, 1e-300)
    w = learning_response(m, d, kv, kp, alpha, h, update)
    slack = (1.0 + NYQUIST_GROWTH) ** 2 - 1.0
    mag2 = np.abs(w) ** 2
    bound = (w.real + np.sqrt(w.real ** 2 + mag2 * slack)) / np.maximum(mag2, 1e-300)
    return float(np.min(bound))


def learning_growth(m: float, d: float, kv: float, kp: float, alpha: float, h: float,
                    beta: float, update: str = "causal") -> float:
    """Largest growth per cycle ``max_θ |1 − β w(θ)| − 1`` of the update (≤ 0: decays)."""
    if update == "literal":
        return nyquist_growth(nyquist_gain(m, d, kv, kp, alpha, h), beta)
    w = learning_response(m, d, kv, kp, alpha, h, update)
    return float(np.max(np.abs(1.0 - beta * w)) - 1.0)


def nyquist_growth(g: float, beta: float) -> float:
    """Growth per cycle ``|1 − β G(−1)| − 1`` of the update's Nyquist mode (≤ 0: decays)."""
    return abs(1.0 - beta * g) - 1.0


def wanted_frequency(period: float, restitution: float) -> float:
    """``ω`` [rad/s] the reference asks for: settle within a cycle and forget an impact.

    ``2π·CYCLES_PER_PERIOD / Td``, and, for the impact: a critically damped error decays
    at least as ``e^{−ωt/2}`` (``(1 + ωt) e^{−ωt} ≤ e^{−ωt/2}``), and the velocity error an
    impact leaves is up to ``(1 + e)`` times the impact speed, so
    ``(1 + e) e^{−ω Td / 2} ≤ IMPACT_DECAY`` gives ``ω ≥ 2 ln((1 + e)/IMPACT_DECAY) / Td``.

    Args:
        period: Reference period ``Td`` [s].
        restitution: Coefficient of restitution ``e`` [-].
    """
    settle = 2.0 * math.pi * CYCLES_PER_PERIOD / period
    impact = 2.0 * math.log((1.0 + restitution) / IMPACT_DECAY) / period
    return max(settle, impact)


def derive_gains(
    inertia: InertiaAlongReference, dt: float, period: float, restitution: float,
    scale: float = 1.0, update: str = "causal",
) -> DerivedGains:
    """The gains of the rule (module docstring, ``docs/gains.md``).

    Args:
        inertia: The inertia along the reference.
        dt: Control period ``h`` [s].
        period: Reference period ``Td`` [s].
        restitution: Coefficient of restitution ``e`` [-].
        scale: Factor ``≤ 1`` on every ``m_j`` (the coupled-loop guard of
            :func:`~impactpb.config.controller_gains.controller_gains`).
        update: The sampled form of the update (33), ``"causal"`` or ``"literal"``
            (``controller.update``).

    Returns:
        The derived gains.

    Raises:
        ConfigError: A joint has no inertia along the reference (``robot``).
    """
    m = scale * inertia.diag_min
    bad = np.flatnonzero(~(m > 0.0))
    if bad.size:
        raise ConfigError("robot", f"joint {inertia.joint_names[bad[0]]} has no inertia "
                          f"along the reference (R_jj = {m[bad[0]]:g} kg·m²): no gain rule")
    zeta = DAMPING_RATIO
    omega_wanted = wanted_frequency(period, restitution)
    omega_cap = PD_BOUND / (2.0 * zeta * dt)  # K_v h / m = 2ζωh ≤ PD_BOUND
    omega = min(omega_wanted, omega_cap)
    kv = 2.0 * zeta * omega * m
    # m s² + (K_v + d) s + K_p has its slow pole at ω: the joint's damping d does not slow it
    kp = omega * omega * m + omega * inertia.damping
    alpha = 0.5 * omega
    # the arm's damping adds to K_v in V's derivative (u_d of (34) carries D q̇_d)
    beta_35 = LEARNING_FRACTION * np.minimum(kv + inertia.damping, kp / alpha)
    if update == "literal":  # the Nyquist mode on R_jj, as the rule always did
        beta_sampled = np.array([sampled_beta_bound(m[j], inertia.damping[j], kv[j], kp[j],
                                                    alpha, dt, update)
                                 for j in range(inertia.n)])
    else:  # every mode, on the smallest effective inertia, with a margin of 2
        m_eff = scale * inertia.effective_min
        beta_sampled = LEARNING_FRACTION * np.array([
            sampled_beta_bound(m_eff[j], inertia.damping[j], kv[j], kp[j], alpha, dt, update)
            for j in range(inertia.n)])
    beta = np.minimum(beta_35, beta_sampled)
    return DerivedGains(kv=kv, kp=kp, alpha=float(alpha), beta=beta, omega=float(omega),
                        omega_wanted=float(omega_wanted), omega_cap=float(omega_cap),
                        scale=float(scale), beta_35=beta_35, update=update)
