"""The cubic Hermite interpolant of the signed distance over one step, and its error margin.

Over a step of length ``h`` the simulator knows the signed distance ``f`` and its rate ``ḟ``
at both ends. The cubic Hermite interpolant ``p`` of those four numbers is the cheap model
of ``f`` inside the step: its minimum says whether the path may *dip* into the surface
although both ends are outside (then :mod:`~.events` samples the true path).

The interpolant is only as good as its error. For a smooth ``f`` on the step,

    f(t0 + τ) − p(τ) = f⁗(ξ) / 24 · τ² (h − τ)²,   so   |f − p| ≤ max|f⁗| h⁴ / 384,

which at a coarse step is far above any fixed margin (about ``L (ω h)⁴ / 384`` for a tip
at radius ``L`` turning at ω: 5e-6 m at 20 Hz for L = 0.5 m, ω = 5 rad/s). A dip shallower
than that error can hide behind an interpolant that stays outside. :func:`dip_margin`
therefore widens the fixed ``sim.dip_margin`` by an estimate of that bound: ``f⁗`` is
estimated from the change of the interpolant's (constant) third derivative between the
previous step and this one, ``f⁗ ≈ (p‴_k − p‴_{k−1}) / h``, with a safety factor
``DIP_SAFETY``. Without a usable previous step (the first step, a step after an event) the
third derivative of this step alone sets the scale, ``f⁗ ≈ |p‴_k| / h``. Torque changes at
control ticks only make the estimate larger (a wider margin costs a search, never an
event). The searches this triggers sample the true path, so a dip of any depth whose
interpolant comes within the margin is found.

Every function takes the step's end values: ``f0``, ``f1`` the signed distance at its start
and end [m], ``fd0``, ``fd1`` its rate there [m/s], ``h`` the step length [s] (> 0).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "DIP_SAFETY",
    "dip_margin",
    "hermite_coefficients",
    "hermite_critical_points",
    "hermite_has_dip",
    "hermite_lower_bound",
    "hermite_third",
]

#: Largest value of the Hermite basis functions h10 = u(1-u)^2 and -h11 = u^2(1-u) on [0, 1].
HERMITE_H1_MAX = 4.0 / 27.0
#: Safety factor on the estimated interpolation error h⁴ max|f⁗| / 384 (see the module doc).
DIP_SAFETY = 4.0


def hermite_coefficients(
    f0: float, fd0: float, f1: float, fd1: float, h: float
) -> tuple[float, float, float, float]:
    """Coefficients ``(a, b, c, d)`` [m] of the cubic Hermite interpolant of f on a step.

    With ``u = tau / h`` in ``[0, 1]`` the interpolant is ``p(u) = a u^3 + b u^2 + c u + d``
    with ``p(0) = f0``, ``p(1) = f1``, ``p'(0) = h fd0``, ``p'(1) = h fd1``.
    """
    m0 = h * fd0
    m1 = h * fd1
    a = 2.0 * f0 + m0 - 2.0 * f1 + m1
    b = -3.0 * f0 - 2.0 * m0 + 3.0 * f1 - m1
    return a, b, m0, f0


def hermite_critical_points(
    f0: float, fd0: float, f1: float, fd1: float, h: float
) -> list[tuple[float, float, bool]]:
    """Interior critical points of the cubic Hermite interpolant of f.

    Returns:
        Sorted list of ``(tau [s], p(tau) [m], is_minimum)`` for the zeros of
        ``p'`` strictly inside ``(0, h)``.
    """
    a, b, c, d = hermite_coefficients(f0, fd0, f1, fd1, h)
    out: list[tuple[float, float, bool]] = []
    for u in _quadratic_roots(3.0 * a, 2.0 * b, c):  # p'(u) = 3a u^2 + 2b u + c
        if 0.0 < u < 1.0:
            curvature = 6.0 * a * u + 2.0 * b  # p''(u)
            value = ((a * u + b) * u + c) * u + d
            out.append((u * h, value, curvature > 0.0))
    return out


def _quadratic_roots(qa: float, qb: float, qc: float) -> list[float]:
    """Sorted real roots of ``qa u² + qb u + qc`` (the stable form of the formula)."""
    scale = abs(qa) + abs(qb) + abs(qc)
    if scale == 0.0:
        return []
    if abs(qa) <= 1e-14 * scale:
        return [-qc / qb] if qb != 0.0 else []
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        return []
    qq = -0.5 * (qb + math.copysign(math.sqrt(disc), qb))
    if qq == 0.0:  # qb = 0 and qc = 0: double root at u = 0
        return [0.0]
    return sorted((qq / qa, qc / qq))


def hermite_lower_bound(f0: Any, fd0: Any, f1: Any, fd1: Any, h: float) -> Any:
    """A cheap lower bound [m] of the cubic Hermite interpolant of f on the step.

    Uses ``0 <= h00, h01 <= 1`` with ``h00 + h01 = 1`` and ``0 <= h10, -h11 <= 4/27``:
    ``p >= min(f0, f1) - 4/27 (max(-h fd0, 0) + max(h fd1, 0))``. When the bound is
    above the dip margin, the step cannot hold a dip and no further work is needed.
    Elementwise: floats or (B,) arrays of a batch (NaN where an input is NaN).
    """
    slope = np.maximum(-h * np.asarray(fd0), 0.0) + np.maximum(h * np.asarray(fd1), 0.0)
    return np.minimum(f0, f1) - HERMITE_H1_MAX * slope


def hermite_has_dip(f0: float, fd0: float, f1: float, fd1: float, h: float, margin: float) -> bool:
    """Whether the Hermite interpolant of f may come within ``margin`` inside the step."""
    if hermite_lower_bound(f0, fd0, f1, fd1, h) > margin:
        return False
    return any(
        is_min and value <= margin
        for _, value, is_min in hermite_critical_points(f0, fd0, f1, fd1, h)
    )


def hermite_third(f0: Any, fd0: Any, f1: Any, fd1: Any, h: float) -> Any:
    """One sixth of the interpolant's constant third derivative, ``p‴ / 6 = a / h³`` [m/s³].

    Elementwise: floats or (B,) arrays of a batch.
    """
    return (2.0 * (np.asarray(f0) - f1) + h * (np.asarray(fd0) + fd1)) / (h * h * h)


def dip_margin(third: Any, third_prev: Any, h: float, base: float) -> Any:
    """The dip margin of a step: ``base`` plus the estimated interpolation error [m].

    ``error = DIP_SAFETY · h⁴ |f⁗| / 384`` with ``f⁗ ≈ 6 (third − third_prev) / h``, i.e.
    ``DIP_SAFETY · h³ |third − third_prev| / 64``; where ``third_prev`` is NaN (no usable
    previous step) ``|third|`` replaces the difference (see the module docstring).
    Elementwise: floats or (B,) arrays of a batch.

    Args:
        third: :func:`hermite_third` of this step [m/s³].
        third_prev: The same of the robot's previous step, or NaN [m/s³].
        h: Step length [s].
        base: The fixed margin ``sim.dip_margin`` [m].

    Returns:
        The margin [m] (NaN where ``third`` is NaN).
    """
    change = np.where(np.isnan(third_prev), np.abs(third), np.abs(third - third_prev))
    return base + (DIP_SAFETY * (h * h * h) / 64.0) * change
