"""The first impact event of one robot inside one integration step.

An impact is the signed distance ``f`` of the tip going from ``> 0`` to ``<= 0``
with ``fdot = n . J qdot < 0``. Over one step of length ``h`` the simulator knows ``f`` and
``fdot`` at both ends; :func:`find_first_crossing` locates the *first* event of the step
given a callback ``g(tau) -> (f, fdot)`` that re-integrates one step of length ``tau`` from
the step start, so the located state is exactly what the integrator would produce for a step
ending at the event. It splits the step at the critical points of the cubic Hermite
interpolant of ``f`` (:mod:`~.hermite`), samples the true path where the interpolant comes
within the step's dip margin of the surface (:func:`~.hermite.dip_margin`: the fixed margin
plus the interpolant's estimated error, so a dip both ends of the step miss is searched at
any step size) and finds roots with :func:`~.roots.brent_root`, snapped to the canonical
time grid (:func:`~.roots.snap_root`).

Robots that just left the surface (after an impact or a release) start a step
with ``f ~ 0``; their start is *unarmed*: an impact needs the path to have been
outside by more than ``f_arm`` first, so round-off around ``f = 0`` never produces
a spurious impact. An unarmed robot that goes back inside without ever exceeding
``f_arm`` never really left: that is reported as a *landing* (switch to contact
without an impact).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

from impactpb.sim.hermite import hermite_critical_points
from impactpb.sim.roots import brent_root, grid_spacing, snap_root

__all__ = ["Crossing", "find_first_crossing"]

GapFn = Callable[[float], tuple[float, float]]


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
        """Root of g on a bracket with g(a) > 0 >= g(b), on the canonical grid (snap_root)."""
        budget = max(self.max_evals - self.evals, 1)

        def fun(tau: float) -> float:
            self.evals += 1
            return self.g(tau)[0]

        bracket = brent_root(fun, a.tau, b.tau, a.f, b.f, 0.5 * self.xtol, maxiter=budget + 64)
        return snap_root(*bracket, grid_spacing(self.xtol), limit=b.tau)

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
                # critical points within xtol of an end would split off the same segment
                crit = [c for c in self.crit(a, b) if a.tau + self.xtol < c[0] < b.tau - self.xtol]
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
