"""One robot through one RK4 step with all its events: the hybrid part of the simulator.

The loop steps every robot with one kernel call, then hands the robots that may have an
event in that step (end point inside, a Hermite dip, an unarmed or contact robot) to
:meth:`HybridStepper.advance`, one at a time. ``advance`` integrates the step ``[t0, t0 + h]``
of robot ``i`` until it is done:

* **free flight** — the kernel's step of the remaining length;
  :func:`~.events.find_first_crossing` locates the first impact (or landing) by
  re-integrating one step of length ``tau`` from the current start. At an impact the law
  ``q̇⁺ = Φ(q) q̇⁻`` (eq. (6)) is applied at the located state. If the post-impact normal
  speed is below ``contact_speed`` (e = 0, the end of a bouncing sequence) the robot switches
  to sustained contact; otherwise it leaves the surface *unarmed* (see :mod:`~.events`).
* **sustained contact** — RK4 on the constrained dynamics (:mod:`~.contact`) followed by the
  projection onto ``f = 0, Jn q̇ = 0``. If the contact force λ turns negative (tension) the
  release time is located by Brent's method on ``λ(tau)`` and the robot continues in free
  flight, unarmed.

The events come back as values (:class:`Impact`, :class:`ContactStart`, :class:`Release`,
:class:`Drift`), in the order they happened; the loop records them and tells the controller.

Termination: each pass of the loop either finishes the step or consumes an event; after
``chatter_limit`` events in one step the robot is forced into contact for the rest of it
(no release), so at most ``chatter_limit + 2`` events happen per robot and step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from impactpb.impact import ImpactLaw, ImpactResult
from impactpb.sim.contact import ContactDynamics
from impactpb.sim.events import find_first_crossing
from impactpb.sim.hermite import hermite_critical_points, hermite_lower_bound
from impactpb.sim.kernel import RobotKernel
from impactpb.sim.kinematics import TipGap
from impactpb.sim.perturbations import SampledRestitutionLaw
from impactpb.sim.plant import Plant
from impactpb.sim.roots import brent_root, grid_spacing, snap_root
from impactpb.sim.settings import SimSettings

__all__ = ["ContactStart", "Drift", "Event", "HybridStepper", "Impact", "Release"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Impact:
    """An impact at ``t`` [s], configuration ``q`` [rad], velocity ``v_pre`` [rad/s] before."""

    t: float
    q: FloatArray
    v_pre: FloatArray
    result: ImpactResult
    contact_after: bool


@dataclass(frozen=True)
class ContactStart:
    """Sustained contact starts at ``t`` [s] (``landing``: without an impact)."""

    t: float
    q: FloatArray
    v: FloatArray
    landing: bool


@dataclass(frozen=True)
class Release:
    """The contact releases at ``t`` [s] (the force would turn tensile)."""

    t: float
    q: FloatArray
    v: FloatArray


@dataclass(frozen=True)
class Drift:
    """|f| [m] removed by the projection after a contact step."""

    drift: float


Event = Impact | ContactStart | Release | Drift


def _has_dip(f0: float, fd0: float, f1: float, fd1: float, h: float, margin: float) -> bool:
    """Whether the Hermite interpolant of f may come within ``margin`` inside the step."""
    if hermite_lower_bound(f0, fd0, f1, fd1, h) > margin:
        return False
    return any(
        is_min and value <= margin
        for _, value, is_min in hermite_critical_points(f0, fd0, f1, fd1, h)
    )


@dataclass
class _Walk:
    """Progress of one robot through one step: elapsed time, events, the current gap."""

    t0: float
    h: float
    gaps: tuple[float, float, float, float]
    margin: float
    q_out: FloatArray
    v_out: FloatArray
    events: list[Event] = field(default_factory=list)
    elapsed: float = 0.0
    count: int = 0  # events so far in this step
    forced: bool = False  # the chatter limit forces contact for the rest of the step
    f0: float = math.nan
    fd0: float = math.nan

    def __post_init__(self) -> None:
        self.f0, self.fd0 = self.gaps[0], self.gaps[1]

    def finish(
        self, q: FloatArray, v: FloatArray, gap: tuple[float, float]
    ) -> tuple[float, float]:
        """The step is done at state ``(q, v)``: copy it out, return its ``(f, ḟ)``."""
        self.q_out[:] = q
        self.v_out[:] = v
        return gap


class HybridStepper:
    """Per-robot hybrid integration of one step (see the module docstring).

    Args:
        plant: The plant.
        settings: Run settings.
        kernel: The robot's kernel (free RK4 step with damping, tip kinematics).
        batch_size: Number of robots B.
        law: The run's impact law (default ``plant.impact_law``; a per-impact restitution
            draws its e, :mod:`~.perturbations`).

    Attributes:
        in_contact: (B,) robots in sustained contact.
        armed: (B,) free robots whose start counts as outside (see :mod:`~.events`).
        evaluations: Total step re-integrations spent locating events.
        forced: Number of times a robot was forced into contact by the chatter limit.
    """

    def __init__(
        self, plant: Plant, settings: SimSettings, kernel: RobotKernel, batch_size: int,
        law: ImpactLaw | SampledRestitutionLaw | None = None,
    ) -> None:
        n = int(plant.robot.n)
        self.law = plant.impact_law if law is None else law
        self.settings = settings
        self.kernel = kernel
        self.gap = TipGap(kernel, plant.surface, 1)
        self.contact = ContactDynamics(plant.robot, plant.surface)
        self.in_contact = np.zeros(batch_size, dtype=bool)
        self.armed = np.ones(batch_size, dtype=bool)
        self.evaluations = 0
        self.forced = 0
        self._q, self._v = np.zeros((1, n)), np.zeros((1, n))  # start of the sub-interval
        self._tau = np.zeros((1, n))
        self._qo, self._vo = np.zeros((1, n)), np.zeros((1, n))  # end of the free step
        self._qs, self._vs = np.zeros((1, n)), np.zeros((1, n))  # samples of the search
        self._tip = np.zeros((1, 6))

    def _step_into(self, length: float, q: FloatArray, v: FloatArray) -> tuple[float, float]:
        """Free step of ``length`` [s] from the sub-interval start into ``q, v``; (f, ḟ)."""
        self.kernel.step(self._q, self._v, self._tau, length, q, v, self._tip)
        f, fd = self.gap.from_tips(self._tip)
        return float(f[0]), float(fd[0])

    def _free(self, length: float) -> tuple[float, float]:
        """Free step of ``length`` [s] into the end buffers; ``(f [m], ḟ [m/s])`` there."""
        return self._step_into(length, self._qo, self._vo)

    def _sample(self, length: float) -> tuple[float, float]:
        """``(f [m], ḟ [m/s])`` after a free step of ``length`` [s] (the event search)."""
        return self._step_into(length, self._qs, self._vs)

    def advance(
        self,
        i: int,
        t0: float,
        h: float,
        q0: FloatArray,
        v0: FloatArray,
        tau: FloatArray,
        q_out: FloatArray,
        v_out: FloatArray,
        gaps: tuple[float, float, float, float],
        margin: float,
    ) -> tuple[float, float, list[Event]]:
        """Integrate robot ``i`` over ``[t0, t0 + h]`` with its events.

        Args:
            i: Robot index.
            t0: Step start [s].
            h: Step length [s].
            q0: Start positions (n,) [rad] (not modified).
            v0: Start velocities (n,) [rad/s] (not modified).
            tau: Torque held over the step (n,) [N·m].
            q_out: On entry the free step of length ``h`` from ``(q0, v0)``; on exit the
                state at ``t0 + h`` [rad].
            v_out: Same for the velocities [rad/s].
            gaps: ``(f, ḟ)`` at the start and at the free end state [m], [m/s].
            margin: The step's dip margin [m] (:func:`~.hermite.dip_margin`).

        Returns:
            ``(f [m], ḟ [m/s])`` at the end of the step and the events, in time order.
        """
        self._q[0] = q0
        self._v[0] = v0
        self._tau[0] = tau
        self._qo[0] = q_out
        self._vo[0] = v_out
        walk = _Walk(t0, h, gaps, margin, q_out, v_out)
        fresh = not self.in_contact[i]
        while True:
            if self.in_contact[i]:
                end = self._contact_part(i, walk)
            else:
                end = self._free_part(i, walk, fresh)
            fresh = False
            if end is not None:
                return end[0], end[1], walk.events

    def _contact_part(self, i: int, walk: _Walk) -> tuple[float, float] | None:
        """Sustained contact from the walk's time on; ``(f, ḟ)`` when the step is done."""
        q, v = self._q[0], self._v[0]
        done, elapsed, gap = self._contact_step(
            i, walk.t0 + walk.elapsed, walk.h - walk.elapsed, walk.forced, walk.events
        )
        if not done:
            walk.elapsed += elapsed
            walk.count += 1
            walk.forced = walk.count >= self.settings.chatter_limit
            walk.f0, walk.fd0 = gap
        if done or walk.h - walk.elapsed <= 0.0:
            return walk.finish(q, v, gap)
        return None

    def _free_part(self, i: int, walk: _Walk, fresh: bool) -> tuple[float, float] | None:
        """Free flight from the walk's time to its first event (handled) or the step end.

        ``fresh``: the loop's free step of the whole length is still valid (no event yet).
        Returns ``(f, ḟ)`` when the step is done.
        """
        st = self.settings
        rem = walk.h - walk.elapsed
        f1, fd1 = (walk.gaps[2], walk.gaps[3]) if fresh else self._free(rem)
        armed = bool(self.armed[i])
        end = (self._qo[0], self._vo[0], (f1, fd1))
        if armed and f1 > 0.0 and not _has_dip(walk.f0, walk.fd0, f1, fd1, rem, walk.margin):
            return walk.finish(*end)
        cross = find_first_crossing(
            self._sample, rem, walk.f0, walk.fd0, f1, fd1, armed,
            margin=walk.margin, f_arm=st.arm_height, xtol=st.event_tol,
        )
        self.evaluations += cross.evaluations
        if cross.kind == "none":
            if not armed and f1 > st.arm_height:
                self.armed[i] = True
            return walk.finish(*end)
        q, v = self._q[0], self._v[0]
        if cross.tau > 0.0:
            self._sample(cross.tau)
            q[:] = self._qs[0]
            v[:] = self._vs[0]
        walk.count += 1
        limit = walk.forced or walk.count >= st.chatter_limit
        self._event(i, walk.t0 + walk.elapsed + cross.tau, cross.kind, limit, walk.events)
        walk.elapsed += cross.tau
        walk.forced = limit
        walk.f0, walk.fd0 = self.gap.one(q, v)
        if walk.h - walk.elapsed <= 0.0:
            return walk.finish(q, v, (walk.f0, walk.fd0))
        return None

    def _event(self, i: int, t_e: float, kind: str, limit: bool, events: list[Event]) -> None:
        """Handle a located impact or landing at the sub-interval start state (in place)."""
        q, v, tau = self._q[0], self._v[0], self._tau[0]
        _, fde = self.gap.one(q, v)
        if kind == "impact" and fde < 0.0:
            result = self.law.apply(q, v)
            slow = bool(float(result.normal_speed_post) < self.settings.contact_speed)
            contact_after = limit
            if slow and not limit:
                # sustained contact only if the surface would have to push (λ > 0);
                # otherwise the held torque already pulls the tip off: free flight
                v_post = np.array(result.v_post)
                contact_after = self.contact.force(q, v_post, tau) > 0.0
            if limit and not slow:
                self.forced += 1
            events.append(Impact(t_e, q.copy(), v.copy(), result, contact_after))
            v[:] = result.v_post
            if contact_after:
                self._enter_contact(i, t_e, landing=False, events=events)
            else:
                self.armed[i] = False
            return
        # a landing (never got outside by arm_height) or a tangential touch
        if limit:
            self.forced += 1
        self._enter_contact(i, t_e, landing=True, events=events)

    def _contact_step(
        self, i: int, t: float, rem: float, forced: bool, events: list[Event]
    ) -> tuple[bool, float, tuple[float, float]]:
        """Constrained step of robot ``i`` over ``rem`` [s] from the sub-interval start.

        Returns:
            ``(done, elapsed [s], (f, ḟ))``: done when the contact holds to the end of the
            step (the start state is then the end state); else the contact released after
            ``elapsed`` and the start state is the release state.
        """
        q, v, tau = self._q[0], self._v[0], self._tau[0]
        qe, ve = self._qo[0], self._vo[0]
        lam0 = self.contact.step(q, v, tau, rem, qe, ve)
        if lam0 <= 0.0 and not forced:
            events.append(self.release(i, t, q, v))
            return False, 0.0, self.gap.one(q, v)
        events.append(Drift(self.contact.project(qe, ve)))
        lam1 = self.contact.force(qe, ve, tau)
        if lam1 > 0.0 or forced:
            q[:] = qe
            v[:] = ve
            return True, rem, self.gap.one(q, v)
        tau_r = self._release_time(q, v, tau, rem, lam0, lam1)
        self.contact.step(q, v, tau, tau_r, qe, ve)
        self.contact.project(qe, ve)
        q[:] = qe
        v[:] = ve
        events.append(self.release(i, t + tau_r, q, v))
        return False, tau_r, self.gap.one(q, v)

    def _release_time(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, h: float, lam0: float, lam1: float
    ) -> float:
        """Time [s] from the step start at which the contact force turns tensile."""
        qa = np.empty_like(q)
        va = np.empty_like(v)
        contact = self.contact

        def force(length: float) -> float:
            self.evaluations += 1
            contact.step(q, v, tau, length, qa, va)
            contact.project(qa, va)
            return contact.force(qa, va, tau)

        tol = self.settings.event_tol
        bracket = brent_root(force, 0.0, h, lam0, lam1, 0.5 * tol)
        return snap_root(*bracket, grid_spacing(tol), limit=h)

    def _enter_contact(self, i: int, t: float, landing: bool, events: list[Event]) -> None:
        q, v = self._q[0], self._v[0]
        self.contact.project(q, v)
        self.in_contact[i] = True
        self.armed[i] = False
        events.append(ContactStart(t, q.copy(), v.copy(), landing))

    def release(self, i: int, t: float, q: FloatArray, v: FloatArray) -> Release:
        """Robot ``i`` leaves sustained contact at ``t`` [s] (free flight, unarmed)."""
        self.in_contact[i] = False
        self.armed[i] = False
        return Release(t, q.copy(), v.copy())

