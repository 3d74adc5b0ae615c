"""Impact event detection and location inside one integration sub-step.

An impact is the signed distance ``f`` of the tip going from ``> 0`` to ``<= 0``
with ``fdot = n . J qdot < 0``. Over one RK4 sub-step of length ``h``
the simulator knows ``f`` and ``fdot`` at both ends; this module

* bounds and evaluates the cubic Hermite interpolant of ``f`` built from those four
  numbers (:func:`hermite_lower_bound`, :func:`hermite_critical_points`,
  :func:`hermite_value`), which flags the *dip* case
  where both ends are outside but the path goes inside in between;
* finds roots with a bracketed Brent-Dekker solver (:func:`brent_root`) and snaps them to a
  canonical grid of spacing ``grid_spacing(event_tol)`` (a power of two, 4.5e-13 s for
  ``event_tol = 1e-12`` s) with :func:`snap_root`: the nearest grid point to the sign
  change, so an event time depends on the trajectory only, not on the iterations that
  found it (a batch and a single run agree even when round-off differs), with no bias
  that would accumulate over a sequence of impacts;
* locates the *first* event of a sub-step (:func:`find_first_crossing`) given a
  callback ``g(tau) -> (f, fdot)`` that re-integrates one RK4 step of length ``tau``
  from the sub-step start, so the located state is exactly what the integrator
  would produce for a step ending at the event.

Robots that just left the surface (after an impact or a release) start a sub-step
with ``f ~ 0``; their start is *unarmed*: an impact needs the path to have been
outside by more than ``f_arm`` first, so round-off around ``f = 0`` never produces
a spurious impact. An unarmed robot that goes back inside without ever exceeding
``f_arm`` never really left: that is reported as a *landing* (switch to contact
without an impact).

Everything here is plain float arithmetic on scalars, except the
:func:`hermite_lower_bound` pre-filter, which is elementwise over a batch.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

__all__ = [
    "HERMITE_H1_MAX",
    "Crossing",
    "brent_root",
    "find_first_crossing",
    "grid_spacing",
    "hermite_coefficients",
    "hermite_critical_points",
    "hermite_lower_bound",
    "hermite_value",
    "snap_root",
]

#: Largest value of the Hermite basis functions h10 = u(1-u)^2 and -h11 = u^2(1-u) on [0, 1].
HERMITE_H1_MAX = 4.0 / 27.0

GapFn = Callable[[float], tuple[float, float]]


# ---------------------------------------------------------------------------------------------
# Cubic Hermite interpolant of f over a step
# ---------------------------------------------------------------------------------------------


def hermite_coefficients(
    f0: float, fd0: float, f1: float, fd1: float, h: float
) -> tuple[float, float, float, float]:
    """Coefficients of the cubic Hermite interpolant of f on a step.

    With ``u = tau / h`` in ``[0, 1]`` the interpolant is
    ``p(u) = a u^3 + b u^2 + c u + d`` with ``p(0) = f0``, ``p(1) = f1``,
    ``p'(0) = h fd0``, ``p'(1) = h fd1``.

    Args:
        f0: Signed distance at the step start [m].
        fd0: Its rate at the step start [m/s].
        f1: Signed distance at the step end [m].
        fd1: Its rate at the step end [m/s].
        h: Step length [s], > 0.

    Returns:
        ``(a, b, c, d)`` [m].
    """
    m0 = h * fd0
    m1 = h * fd1
    a = 2.0 * f0 + m0 - 2.0 * f1 + m1
    b = -3.0 * f0 - 2.0 * m0 + 3.0 * f1 - m1
    return a, b, m0, f0


def hermite_value(f0: float, fd0: float, f1: float, fd1: float, h: float, tau: float) -> float:
    """Value of the cubic Hermite interpolant of f at ``tau`` in ``[0, h]``.

    Args:
        f0: Signed distance at the step start [m].
        fd0: Its rate at the step start [m/s].
        f1: Signed distance at the step end [m].
        fd1: Its rate at the step end [m/s].
        h: Step length [s], > 0.
        tau: Time from the step start [s].

    Returns:
        The interpolated signed distance [m].
    """
    a, b, c, d = hermite_coefficients(f0, fd0, f1, fd1, h)
    u = tau / h
    return ((a * u + b) * u + c) * u + d


def hermite_critical_points(
    f0: float, fd0: float, f1: float, fd1: float, h: float
) -> list[tuple[float, float, bool]]:
    """Interior critical points of the cubic Hermite interpolant of f.

    Args:
        f0: Signed distance at the step start [m].
        fd0: Its rate at the step start [m/s].
        f1: Signed distance at the step end [m].
        fd1: Its rate at the step end [m/s].
        h: Step length [s], > 0.

    Returns:
        Sorted list of ``(tau [s], p(tau) [m], is_minimum)`` for the zeros of
        ``p'`` strictly inside ``(0, h)``.
    """
    a, b, c, d = hermite_coefficients(f0, fd0, f1, fd1, h)
    # p'(u) = 3a u^2 + 2b u + c
    qa, qb, qc = 3.0 * a, 2.0 * b, c
    roots: list[float] = []
    scale = abs(qa) + abs(qb) + abs(qc)
    if scale == 0.0:
        return []
    if abs(qa) <= 1e-14 * scale:
        if qb != 0.0:
            roots.append(-qc / qb)
    else:
        disc = qb * qb - 4.0 * qa * qc
        if disc >= 0.0:
            sq = math.sqrt(disc)
            qq = -0.5 * (qb + math.copysign(sq, qb))
            if qq != 0.0:
                roots.extend((qq / qa, qc / qq))
            else:  # qb = 0 and qc = 0: double root at u = 0
                roots.append(0.0)
    out: list[tuple[float, float, bool]] = []
    for u in sorted(roots):
        if 0.0 < u < 1.0:
            curvature = 6.0 * a * u + 2.0 * b  # p''(u)
            value = ((a * u + b) * u + c) * u + d
            out.append((u * h, value, curvature > 0.0))
    return out


def hermite_lower_bound(f0: Any, fd0: Any, f1: Any, fd1: Any, h: float) -> Any:
    """A cheap lower bound of the cubic Hermite interpolant of f on the step.

    Uses ``0 <= h00, h01 <= 1`` with ``h00 + h01 = 1`` and ``0 <= h10, -h11 <= 4/27``:
    ``p >= min(f0, f1) - 4/27 (max(-h fd0, 0) + max(h fd1, 0))``. When the bound is
    above the dip margin, the step cannot hold a dip and no further work is needed.
    Elementwise: floats or (B,) arrays of a batch.

    Args:
        f0: Signed distance at the step start [m].
        fd0: Its rate at the step start [m/s].
        f1: Signed distance at the step end [m].
        fd1: Its rate at the step end [m/s].
        h: Step length [s], > 0.

    Returns:
        The lower bound [m] (NaN where an input is NaN).
    """
    slope = np.maximum(-h * np.asarray(fd0), 0.0) + np.maximum(h * np.asarray(fd1), 0.0)
    return np.minimum(f0, f1) - HERMITE_H1_MAX * slope


# ---------------------------------------------------------------------------------------------
# Bracketed root finding
# ---------------------------------------------------------------------------------------------


def brent_root(
    fun: Callable[[float], float],
    a: float,
    b: float,
    fa: float,
    fb: float,
    xtol: float,
    maxiter: int = 200,
) -> tuple[float, float, float, float]:
    """Bracketed root of a scalar function by the Brent-Dekker method.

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
    # Classic zeroin (Brent 1973): b is the best estimate, c the contrapoint.
    c, fc = a, fa
    d = e = b - a
    for _ in range(maxiter):
        if (fb > 0.0) == (fc > 0.0):
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, fa = b, fb
            b, fb = c, fc
            c, fc = a, fa
        tol = 0.5 * xtol
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            break
        if abs(e) >= tol and abs(fa) > abs(fb):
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
                e, d = d, p / qq
            else:
                d = e = m
        else:
            d = e = m
        a, fa = b, fb
        b = b + (d if abs(d) > tol else math.copysign(tol, m))
        fb = fun(b)
    if fb > 0.0:
        return b, fb, c, fc
    return c, fc, b, fb


def grid_spacing(xtol: float) -> float:
    """The canonical grid of event times: the largest power of two <= xtol / 2 [s]."""
    return 2.0 ** math.floor(math.log2(0.5 * xtol))


def snap_root(
    fun: Callable[[float], float],
    x_pos: float,
    x_neg: float,
    spacing: float,
    limit: float = math.inf,
) -> float:
    """Canonical root: the grid point ``j * spacing`` nearest to the sign change of ``fun``.

    Given a bracket from :func:`brent_root` (``fun(x_pos) > 0 >= fun(x_neg)``, ``x_pos <
    x_neg``, a few grid steps wide), bisect on the grid indices to the two neighbours
    ``fun(j s) > 0 >= fun((j + 1) s)`` and return the one where ``|fun|`` is smaller. The
    result depends on the values of ``fun`` at grid points only, not on the path Brent's
    iterations took, so two runs whose functions differ by round-off return the same time
    (unless the root is within round-off of a grid point or of a cell midpoint), and the
    rounding is unbiased, so a sequence of events does not drift one way. The result is
    within ``spacing`` of the true root (half of it for a locally linear ``fun``).

    Args:
        fun: The function of ``tau`` [s].
        x_pos: Bracket end with ``fun > 0``, left of ``x_neg``.
        x_neg: Bracket end with ``fun <= 0``.
        spacing: Grid spacing [s] (see :func:`grid_spacing`).
        limit: Largest admissible result [s] (the end of the step).

    Returns:
        The grid point [s], or ``x_neg`` itself when the grid cannot be used: a reversed
        bracket, a sign pattern that is not a single crossing, or a grid point beyond
        ``limit``.
    """
    if not x_pos < x_neg:
        return x_neg
    lo = math.floor(x_pos / spacing)  # fun(lo * spacing) > 0 expected (left of x_pos)
    hi = math.ceil(x_neg / spacing)  # fun(hi * spacing) <= 0 expected (right of x_neg)
    if hi * spacing > limit or lo < 0:
        return x_neg
    f_lo = fun(lo * spacing)
    if lo * spacing > x_pos or f_lo <= 0.0:
        return x_neg
    f_hi = fun(hi * spacing)
    if hi * spacing < x_neg or f_hi > 0.0:
        return x_neg
    while hi - lo > 1:
        mid = (lo + hi) // 2
        f_mid = fun(mid * spacing)
        if f_mid > 0.0:
            lo, f_lo = mid, f_mid
        else:
            hi, f_hi = mid, f_mid
    return lo * spacing if abs(f_lo) < abs(f_hi) else hi * spacing


# ---------------------------------------------------------------------------------------------
# First event of a sub-step
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Crossing:
    """Result of :func:`find_first_crossing`.

    Attributes:
        kind: ``"none"`` (no event in the sub-step), ``"impact"`` (f crosses from
            > 0 to <= 0 at ``tau``) or ``"landing"`` (an unarmed robot never got
            outside by ``f_arm`` and is back at or inside the surface: contact from
            ``tau`` on, no impact).
        tau: Time of the event from the sub-step start [s] (``nan`` for ``"none"``).
        evaluations: Number of calls made to the callback.
    """

    kind: Literal["none", "impact", "landing"]
    tau: float
    evaluations: int


@dataclass(frozen=True)
class _Sample:
    tau: float
    f: float
    fd: float


class _Budget(Exception):
    """The evaluation budget is spent."""


class _Search:
    """State of one :func:`find_first_crossing` search."""

    def __init__(
        self, g: GapFn, margin: float, f_arm: float, xtol: float, max_evals: int
    ) -> None:
        self.g = g
        self.margin = margin
        self.f_arm = f_arm
        self.xtol = xtol
        self.max_evals = max_evals
        self.evals = 0

    def sample(self, tau: float) -> _Sample:
        if self.evals >= self.max_evals:
            raise _Budget
        self.evals += 1
        f, fd = self.g(tau)
        return _Sample(tau, f, fd)

    def root(self, a: _Sample, b: _Sample) -> float:
        """Root of g on a bracket with g(a) > 0 >= g(b); the <= 0 side is returned."""
        budget = max(self.max_evals - self.evals, 1)

        def fun(tau: float) -> float:
            self.evals += 1
            return self.g(tau)[0]

        x_pos, _, x_neg, _ = brent_root(
            fun, a.tau, b.tau, a.f, b.f, 0.5 * self.xtol, maxiter=budget + 64
        )
        return snap_root(fun, x_pos, x_neg, grid_spacing(self.xtol), limit=b.tau)

    def crit(self, a: _Sample, b: _Sample) -> list[tuple[float, float, bool]]:
        pts = hermite_critical_points(a.f, a.fd, b.f, b.fd, b.tau - a.tau)
        return [(a.tau + t, v, is_min) for t, v, is_min in pts]

    def segment(self, a: _Sample, b: _Sample, a_out: bool) -> Crossing | None:
        """First event in (a.tau, b.tau], or None. ``a_out``: a counts as outside."""
        if not a_out and a.f > self.f_arm:
            a_out = True
        width = b.tau - a.tau
        if width <= self.xtol:
            if a_out and b.f <= 0.0:
                return Crossing("impact", b.tau, self.evals)
            return None
        if a_out:
            if b.f <= 0.0:
                crit = self.crit(a, b)
                if crit:
                    # Non-monotone interpolant: split at its critical points so the root
                    # found is the first one.
                    return self.split(a, b, [t for t, _, _ in crit], a_out=True)
                return Crossing("impact", self.root(a, b), self.evals)
            # Both ends outside: dip test on the interpolant.
            for tau_m, value, is_min in self.crit(a, b):
                if is_min and value <= self.margin:
                    return self.dip(a, b, tau_m)
            return None
        # Unarmed start: look for the first point outside by more than f_arm.
        for tau_m, value, is_min in self.crit(a, b):
            if not is_min and value > self.f_arm:
                c = self.sample(tau_m)
                if c.f > self.f_arm:
                    return self.segment(c, b, a_out=True)
                return self.segment(c, b, a_out=False)
        if b.f <= 0.0:
            return Crossing("landing", a.tau, self.evals)
        return None

    def split(self, a: _Sample, b: _Sample, taus: list[float], a_out: bool) -> Crossing | None:
        samples = [a] + [self.sample(t) for t in taus] + [b]
        for left, right in zip(samples[:-1], samples[1:], strict=True):
            res = self.segment(left, right, a_out)
            if res is not None:
                return res
        return None

    def dip(self, a: _Sample, b: _Sample, tau_m: float) -> Crossing | None:
        """Both ends outside, interpolant dips to <= margin near tau_m."""
        c = self.sample(tau_m)
        if c.f <= 0.0:
            return self.segment(a, c, a_out=True)
        # True minimum: zero of fdot, bracketed around c.
        if c.fd < 0.0 and b.fd > 0.0:
            lo, hi = c, b
        elif c.fd > 0.0 and a.fd < 0.0:
            lo, hi = a, c
        else:
            return None  # c is the minimum (fdot = 0) and f(c) > 0
        best = [lo]  # last sample left of the minimum with f > 0

        class _Inside(Exception):
            def __init__(self, s: _Sample) -> None:
                self.s = s

        def fdot(tau: float) -> float:
            s = self.sample(tau)
            if s.f <= 0.0:
                raise _Inside(s)
            if s.fd < 0.0 and s.tau > best[0].tau:
                best[0] = s
            return s.fd

        tol = max(self.xtol, 1e-9 * (b.tau - a.tau))
        try:
            # fdot(lo) < 0 < fdot(hi): brent_root wants (f > 0) on one side only.
            brent_root(fdot, hi.tau, lo.tau, hi.fd, lo.fd, tol, maxiter=64)
        except _Inside as inside:
            left = best[0] if best[0].tau < inside.s.tau else a
            return self.segment(left, inside.s, a_out=True)
        return None


def find_first_crossing(
    g: GapFn,
    h: float,
    f0: float,
    fd0: float,
    f1: float,
    fd1: float,
    armed: bool,
    *,
    margin: float,
    f_arm: float,
    xtol: float,
    max_evals: int = 96,
) -> Crossing:
    """Locate the first impact (or landing) of one robot in a sub-step.

    Args:
        g: ``g(tau) -> (f, fdot)``: signed distance [m] and its rate [m/s] at the end
            of one integration step of length ``tau`` [s] from the sub-step start.
        h: Sub-step length [s].
        f0: ``f`` at the sub-step start [m].
        fd0: ``fdot`` at the sub-step start [m/s].
        f1: ``f`` at the sub-step end (``g(h)[0]``) [m].
        fd1: ``fdot`` at the sub-step end [m/s].
        armed: Whether the start counts as outside (``False`` right after an impact
            or a release, see the module docstring).
        margin: Dip margin [m]: a Hermite minimum at or below it triggers a search.
        f_arm: Height above the surface [m] that arms an unarmed robot.
        xtol: Event time tolerance [s].
        max_evals: Cap on callback evaluations (the search then reports what it has).

    Returns:
        The first event, see :class:`Crossing`.
    """
    search = _Search(g, margin, f_arm, xtol, max_evals)
    a = _Sample(0.0, f0, fd0)
    b = _Sample(h, f1, fd1)
    a_out = armed and f0 > 0.0
    try:
        res = search.segment(a, b, a_out=a_out)
    except _Budget:
        # Out of evaluations on a pathological path: never miss an end-point crossing.
        res = None
        if f1 <= 0.0:
            if a_out:
                search.max_evals += 2 * max_evals
                res = Crossing("impact", search.root(a, b), search.evals)
            else:
                res = Crossing("landing", 0.0, search.evals)
    if res is None:
        return Crossing("none", math.nan, search.evals)
    return Crossing(res.kind, res.tau, search.evals)
