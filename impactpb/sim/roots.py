"""Bracketed root finding for event times: Brent-Dekker and the canonical time grid.

:func:`brent_root` keeps a bracket of the sign change throughout; :func:`snap_root` then
rounds the root it brackets to the nearest point of a grid of spacing
``grid_spacing(event_tol)`` (a power of two, 4.5e-13 s for ``event_tol = 1e-12`` s), so an
event time depends on the trajectory only, not on the iterations that found it (a batch and
a single run agree even when round-off differs), with no bias that would accumulate over a
sequence of impacts.
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["brent_root", "grid_spacing", "snap_root"]


def brent_root(
    fun: Callable[[float], float],
    a: float,
    b: float,
    fa: float,
    fb: float,
    xtol: float,
    maxiter: int = 200,
) -> tuple[float, float, float, float]:
    """Bracketed root of a scalar function by the Brent-Dekker method (zeroin, Brent 1973).

    The bracket is kept throughout: the result is the two final bracket ends, one
    with ``fun > 0`` and one with ``fun <= 0``, at most ``xtol`` apart (or a point
    where ``fun == 0`` exactly, returned on the ``<= 0`` side).

    Args:
        fun: The function, evaluated at ``tau`` [s].
        a: One bracket end.
        b: The other bracket end.
        fa: ``fun(a)``.
        fb: ``fun(b)``; ``fa`` and ``fb`` must have opposite signs in the sense
            ``(fa > 0) != (fb > 0)``.
        xtol: Absolute tolerance on the bracket width [s], > 0.
        maxiter: Iteration cap (bisection guarantees ``log2(|b-a|/xtol)`` suffice).

    Returns:
        ``(x_pos, f_pos, x_neg, f_neg)``: the bracket end with ``fun > 0`` and the one
        with ``fun <= 0``, with their values.

    Raises:
        ValueError: If ``fa`` and ``fb`` do not bracket a sign change or ``xtol <= 0``.
    """
    if (fa > 0.0) == (fb > 0.0):
        raise ValueError(f"brent_root: no sign change, f({a}) = {fa}, f({b}) = {fb}")
    if not xtol > 0.0:
        raise ValueError(f"brent_root: xtol must be > 0, got {xtol}")
    # b is the best estimate, c the contrapoint, a the previous b; d the last step, e the
    # one before
    c, fc = a, fa
    d = e = b - a
    tol = 0.5 * xtol
    for _ in range(maxiter):
        if (fb > 0.0) == (fc > 0.0):
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, fa, b, fb, c, fc = b, fb, c, fc, b, fb
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            break
        d, e = _brent_step(a, b, c, fa, fb, fc, d, e, m, tol)
        a, fa = b, fb
        b = b + (d if abs(d) > tol else math.copysign(tol, m))
        fb = fun(b)
    if fb > 0.0:
        return b, fb, c, fc
    return c, fc, b, fb


def _brent_step(
    a: float, b: float, c: float, fa: float, fb: float, fc: float,
    d: float, e: float, m: float, tol: float,
) -> tuple[float, float]:
    """The next step ``d`` (and the previous one, ``e``): interpolation when it is safe.

    Secant (``a == c``) or inverse quadratic interpolation through ``a, b, c``, accepted
    when it stays inside the bracket and shrinks fast enough; bisection (``m``) otherwise.
    """
    if not (abs(e) >= tol and abs(fa) > abs(fb)):
        return m, m
    s = fb / fa
    if a == c:  # secant
        p = 2.0 * m * s
        qq = 1.0 - s
    else:  # inverse quadratic interpolation
        qa_ = fa / fc
        r = fb / fc
        p = s * (2.0 * m * qa_ * (qa_ - r) - (b - a) * (r - 1.0))
        qq = (qa_ - 1.0) * (r - 1.0) * (s - 1.0)
    if p > 0.0:
        qq = -qq
    else:
        p = -p
    if 2.0 * p < min(3.0 * m * qq - abs(tol * qq), abs(e * qq)):
        return p / qq, d
    return m, m


def grid_spacing(xtol: float) -> float:
    """The canonical grid of event times: the largest power of two <= xtol / 2 [s]."""
    return 2.0 ** math.floor(math.log2(0.5 * xtol))


def snap_root(
    x_pos: float,
    f_pos: float,
    x_neg: float,
    f_neg: float,
    spacing: float,
    limit: float = math.inf,
) -> float:
    """Canonical root: the grid point ``j * spacing`` nearest to the root in a bracket.

    Given the final bracket of :func:`brent_root` (``f_pos = fun(x_pos) > 0 >= f_neg =
    fun(x_neg)``, ``x_pos < x_neg``, at most a grid cell or two wide), the root is
    interpolated linearly between the two ends and rounded to the nearest grid point. Over
    so narrow a bracket the interpolation error (``fun'' w² / fun'`` for a width ``w``
    ≈ 5e-13 s) and the round-off of ``fun`` shift the estimate far less than a grid step,
    so two runs whose iterations took different paths, or whose functions differ by
    round-off, return the same time unless the root lies within that shift of a cell
    midpoint; and the rounding is unbiased, so a sequence of events does not drift one
    way. The result is within half a ``spacing`` (plus that shift) of the true root. No
    function evaluation: the caller evaluates the state at the returned time.

    Args:
        x_pos: Bracket end with ``fun > 0``, left of ``x_neg``.
        f_pos: ``fun(x_pos)``.
        x_neg: Bracket end with ``fun <= 0``.
        f_neg: ``fun(x_neg)``.
        spacing: Grid spacing [s] (see :func:`grid_spacing`).
        limit: Largest admissible result [s] (the end of the step).

    Returns:
        The grid point [s], or ``x_neg`` itself when the grid cannot be used: a reversed
        bracket, values that do not bracket a sign change, or a grid point beyond ``limit``.
    """
    if not (x_pos < x_neg and f_pos > 0.0 >= f_neg):
        return x_neg
    root = x_pos + (x_neg - x_pos) * (f_pos / (f_pos - f_neg))
    grid = round(root / spacing) * spacing
    return grid if 0.0 <= grid <= limit else x_neg
