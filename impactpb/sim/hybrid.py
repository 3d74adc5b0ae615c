"""One robot through one RK4 sub-step with all its events: the hybrid part of the simulator.

The simulator steps every robot of a batch with one vectorised RK4 step, then hands the
robots that may have an event in that step (end point inside, a Hermite dip, an unarmed or
contact robot) to :meth:`HybridStepper.advance`, one at a time. ``advance`` runs the
same single-robot arithmetic whether the robot is alone or part of a batch, which is what
makes a batch reproduce single runs to round-off.

Inside a sub-step ``[t0, t0 + h]`` of robot ``i`` it repeats, until the sub-step is done:

* **free flight** — the RK4 step of the remaining length; :func:`~.events.find_first_crossing`
  locates the first impact (or landing) by re-integrating one RK4 step of length ``tau``
  from the current start. At an impact the law ``q̇⁺ = Φ(q) q̇⁻`` (eq. (6)) is applied at the
  located state; the sink records it, tells the controller the cycle ended and restarts the
  phase (eq. (8)). If the post-impact normal speed is below ``contact_speed`` (e = 0, the
  end of a bouncing sequence) the robot switches to sustained contact; otherwise it leaves
  the surface *unarmed* (see :mod:`~.events`).
* **sustained contact** — RK4 on the constrained dynamics (:mod:`~.contact`) followed by the
  projection onto ``f = 0, Jn q̇ = 0``. If the contact force λ turns negative (tension) the
  release time is located by Brent's method on ``λ(tau)`` and the robot continues in free
  flight, unarmed.

Termination: each pass of the loop either finishes the sub-step or consumes an event; after
``chatter_limit`` events in one sub-step the robot is forced into contact for the rest of it
(no release), so at most ``chatter_limit + 2`` events happen per robot and sub-step.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from impactpb.impact import ImpactResult
from impactpb.sim.contact import ContactDynamics
from impactpb.sim.events import (
    brent_root,
    find_first_crossing,
    grid_spacing,
    hermite_critical_points,
    hermite_lower_bound,
    snap_root,
)
from impactpb.sim.integrate import RK4, SingleRK4, StateBuffer
from impactpb.sim.kinematics import TipGap
from impactpb.sim.native import NativeImpact, NativeRK4
from impactpb.sim.native import available as native_available
from impactpb.sim.plant import Plant
from impactpb.sim.settings import SimSettings

__all__ = ["EventSink", "HybridStepper"]

FloatArray = NDArray[np.float64]
GapFn = Callable[[float], tuple[float, float]]


class EventSink(Protocol):
    """Receiver of the events of :class:`HybridStepper` (the simulation run)."""

    def impact(
        self,
        robot: int,
        t: float,
        q: FloatArray,
        v_pre: FloatArray,
        result: ImpactResult,
        contact_after: bool,
    ) -> None:
        """An impact of ``robot`` at time ``t`` [s], configuration ``q`` [rad]."""
        ...

    def contact_start(
        self, robot: int, t: float, q: FloatArray, v: FloatArray, landing: bool
    ) -> None:
        """Sustained contact starts (``landing``: without an impact)."""
        ...

    def contact_end(self, robot: int, t: float, q: FloatArray, v: FloatArray) -> None:
        """The contact releases (the force would turn tensile)."""
        ...

    def contact_drift(self, robot: int, drift: float) -> None:
        """|f| [m] removed by the projection after a contact step."""
        ...


def _has_dip(f0: float, fd0: float, f1: float, fd1: float, h: float, margin: float) -> bool:
    """Whether the Hermite interpolant of f may come within ``margin`` inside the step."""
    if hermite_lower_bound(f0, fd0, f1, fd1, h) > margin:
        return False
    for _, value, is_min in hermite_critical_points(f0, fd0, f1, fd1, h):
        if is_min and value <= margin:
            return True
    return False


class HybridStepper:
    """Per-robot hybrid integration of one sub-step (see the module docstring).

    Args:
        plant: The plant.
        settings: Run settings.
        batch_size: Number of robots B.
        sink: Receiver of the events.

    Attributes:
        in_contact: (B,) robots in sustained contact.
        armed: (B,) free robots whose start counts as outside (see :mod:`~.events`).
        evaluations: Total RK4 re-integrations spent locating events.
        forced: Number of times a robot was forced into contact by the chatter limit.
    """

    def __init__(
        self, plant: Plant, settings: SimSettings, batch_size: int, sink: EventSink
    ) -> None:
        robot = plant.robot
        n = int(robot.n)
        self.n = n
        self.law = plant.impact_law
        self.settings = settings
        self.sink = sink
        # the free step of event location: the native back end when built (bitwise the
        # numpy SingleRK4, and its fused step + tip gap), so a single run, whose free
        # flight uses the same back end, and a batch re-integrate with the same numbers
        self.native: NativeRK4 | None = None
        self.free: SingleRK4 | NativeRK4
        # the impact law of the event path: in C++ with the native back end (the physics of
        # ImpactLaw.apply to round-off; a single run and a batch both use it)
        self.apply_impact: Callable[[StateBuffer], ImpactResult]
        if native_available():
            self.native = NativeRK4(robot, plant.surface)
            self.free = self.native
            self.apply_impact = NativeImpact(self.law).apply
        else:
            self.free = SingleRK4(robot)
            law = self.law
            self.apply_impact = lambda buf: law.apply(buf.q, buf.v)
        self.contact = ContactDynamics(robot, plant.surface)
        self.constrained = RK4((n,), self.contact)
        self.gap = TipGap(robot, plant.surface)
        self.in_contact = np.zeros(batch_size, dtype=bool)
        self.armed = np.ones(batch_size, dtype=bool)
        self.evaluations = 0
        self.forced = 0
        self._b = StateBuffer(n)  # start of the current sub-interval
        self._o = StateBuffer(n)  # end of the current sub-interval
        self._e = StateBuffer(n)  # located event / contact step
        self._s = StateBuffer(n)  # samples of the event search

    # --------------------------------------------------------------------------------------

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
        gaps: tuple[float, float, float, float] | None = None,
    ) -> tuple[float, float]:
        """Integrate robot ``i`` over ``[t0, t0 + h]`` with its events.

        Args:
            i: Robot index.
            t0: Sub-step start [s].
            h: Sub-step length [s].
            q0: Start positions (n,) [rad] (not modified).
            v0: Start velocities (n,) [rad/s] (not modified).
            tau: Torque held over the sub-step (n,) [N·m].
            q_out: On entry the free RK4 step of length ``h`` from ``(q0, v0)``; on exit the
                state at ``t0 + h`` [rad].
            v_out: Same for the velocities [rad/s].
            gaps: ``(f, ḟ)`` at the start and at the free end state, when the caller has
                them with :class:`~impactpb.sim.kinematics.TipGap`'s numbers (the native
                steps: bitwise); None evaluates them here.

        Returns:
            ``(f, ḟ)`` at the end of the sub-step [m], [m/s].
        """
        st = self.settings
        gap = self.gap
        b, o, e = self._b, self._o, self._e
        q, v = b.q, b.v
        q[:] = q0
        v[:] = v0
        o.q[:] = q_out
        o.v[:] = v_out
        elapsed = 0.0
        fresh = not self.in_contact[i]
        if gaps is None:
            f0, fd0 = gap(q, v)
        else:
            f0, fd0 = gaps[0], gaps[1]
        events = 0
        forced = False
        while True:
            rem = h - elapsed
            if self.in_contact[i]:
                self.constrained.step(q, v, tau, rem, e.q, e.v)
                lam0 = self.contact.force0  # at the step start (its first RK4 stage)
                if lam0 <= 0.0 and not forced:
                    self.release(i, t0 + elapsed, q, v)
                    events += 1
                    forced = events >= st.chatter_limit
                    fresh = False
                    f0, fd0 = gap(q, v)
                    continue
                self.sink.contact_drift(i, self.contact.project(e.q, e.v))
                lam1 = self.contact.force(e.q, e.v, tau)
                if lam1 > 0.0 or forced:
                    q_out[:] = e.q
                    v_out[:] = e.v
                    return gap(e.q, e.v)
                tau_r = self._release_time(q, v, tau, rem, lam0, lam1)
                self.constrained.step(q, v, tau, tau_r, e.q, e.v)
                self.contact.project(e.q, e.v)
                b.x[:] = e.x
                elapsed += tau_r
                self.release(i, t0 + elapsed, q, v)
                events += 1
                forced = events >= st.chatter_limit
                fresh = False
                f0, fd0 = gap(q, v)
                if h - elapsed <= 0.0:
                    q_out[:] = q
                    v_out[:] = v
                    return f0, fd0
                continue

            # ---- free flight
            if not fresh:
                self.free.step(b, tau, rem, o)
                f1, fd1 = gap(o.q, o.v)
            elif gaps is None:
                f1, fd1 = gap(o.q, o.v)
            else:
                f1, fd1 = gaps[2], gaps[3]
            fresh = False
            armed = bool(self.armed[i])
            if armed and f1 > 0.0 and not _has_dip(f0, fd0, f1, fd1, rem, st.dip_margin):
                q_out[:] = o.q
                v_out[:] = o.v
                return f1, fd1
            cross = find_first_crossing(
                self._sampler(b, tau),
                rem,
                f0,
                fd0,
                f1,
                fd1,
                armed,
                margin=st.dip_margin,
                f_arm=st.arm_height,
                xtol=st.event_tol,
            )
            self.evaluations += cross.evaluations
            if cross.kind == "none":
                if not armed and f1 > st.arm_height:
                    self.armed[i] = True
                q_out[:] = o.q
                v_out[:] = o.v
                return f1, fd1
            tau_e = cross.tau
            if tau_e > 0.0:
                self.free.step(b, tau, tau_e, e)
            else:
                e.x[:] = b.x
            qe, ve = e.q, e.v
            t_e = t0 + elapsed + tau_e
            events += 1
            _, fde = gap(qe, ve)
            if cross.kind == "impact" and fde < 0.0:
                result = self.apply_impact(e)
                limit = forced or events >= st.chatter_limit
                slow = bool(float(result.normal_speed_post) < st.contact_speed)
                contact_after = limit
                if slow and not limit:
                    # sustained contact only if the surface would have to push (λ > 0);
                    # otherwise the held torque already pulls the tip off: free flight
                    v_post = np.array(result.v_post)
                    contact_after = self.contact.force(qe, v_post, tau) > 0.0
                if limit and not slow:
                    self.forced += 1
                self.sink.impact(i, t_e, qe.copy(), ve.copy(), result, contact_after)
                ve[:] = result.v_post
                if contact_after:
                    self._enter_contact(i, t_e, qe, ve, landing=False)
                else:
                    self.armed[i] = False
            else:
                # a landing (never got outside by arm_height) or a tangential touch
                if forced or events >= st.chatter_limit:
                    self.forced += 1
                self._enter_contact(i, t_e, qe, ve, landing=True)
            b.x[:] = e.x
            elapsed += tau_e
            forced = forced or events >= st.chatter_limit
            f0, fd0 = gap(q, v)
            if h - elapsed <= 0.0:
                q_out[:] = q
                v_out[:] = v
                return f0, fd0

    # --------------------------------------------------------------------------------------

    def _sampler(self, b: StateBuffer, tau: FloatArray) -> GapFn:
        """``g(tau) -> (f, ḟ)`` at the end of one free RK4 step of length ``tau`` from ``b``."""
        out = self._s
        nat = self.native
        if nat is not None:
            # the extension function itself on cached addresses (NativeRK4.step_gap's
            # numbers, without its per-call copies and lookups)
            raw = nat.raw
            np.copyto(nat.tau_buffer, tau)
            _, z_b, a_b = nat.address(b)
            z_out = nat.address(out)[1]
            step_gap, cap, tau_address, tip_address = (
                raw.step_gap, raw.stepper, nat.tau_address, raw.tip_address
            )
            surface_gap = nat.surface_gap if nat.plane is None else None

            def g_native(length: float) -> tuple[float, float]:
                f, fd, _ = step_gap(cap, z_b, tau_address, length, z_out, a_b, tip_address)
                if surface_gap is not None:
                    return surface_gap()
                return f, fd

            return g_native
        step = self.free.step
        gap = self.gap

        def g(length: float) -> tuple[float, float]:
            step(b, tau, length, out)
            return gap(out.q, out.v)

        return g

    def _release_time(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, h: float, lam0: float, lam1: float
    ) -> float:
        """Time [s] from the step start at which the contact force turns tensile."""
        qa = np.empty_like(q)
        va = np.empty_like(v)
        contact = self.contact

        def force(length: float) -> float:
            self.evaluations += 1
            self.constrained.step(q, v, tau, length, qa, va)
            contact.project(qa, va)
            return contact.force(qa, va, tau)

        tol = self.settings.event_tol
        x_pos, _, x_neg, _ = brent_root(force, 0.0, h, lam0, lam1, 0.5 * tol)
        return snap_root(force, x_pos, x_neg, grid_spacing(tol), limit=h)

    def _enter_contact(
        self, i: int, t: float, q: FloatArray, v: FloatArray, landing: bool
    ) -> None:
        self.sink.contact_drift(i, self.contact.project(q, v))
        self.in_contact[i] = True
        self.armed[i] = False
        self.sink.contact_start(i, t, q, v, landing)

    def release(self, i: int, t: float, q: FloatArray, v: FloatArray) -> None:
        """Robot ``i`` leaves sustained contact at time ``t`` [s] (free flight, unarmed)."""
        self.in_contact[i] = False
        self.armed[i] = False
        self.sink.contact_end(i, t, q, v)
