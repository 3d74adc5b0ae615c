"""One robot through one RK4 step with all its events: the hybrid part of the simulator.

The loop steps every robot with one kernel call, then hands the robots that may have an
event in that step (end point inside, a Hermite dip, an unarmed or contact robot) to
:meth:`HybridStepper.advance_robots`. Each of them walks through the step ``[t0, t0 + h]``
alone until it is done; the impacts the walks reach are given to the law together, one
batched call per round (a walk pauses at its impact until the law's result comes back):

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
from collections.abc import Generator
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from impactpb.impact import ImpactLaw, ImpactResult
from impactpb.sim.contact import ContactDynamics
from impactpb.sim.events import find_first_crossing
from impactpb.sim.hermite import hermite_has_dip
from impactpb.sim.hybrid_outcomes import (
    FAILURES,
    ContactStart,
    Drift,
    Event,
    Impact,
    ImpactRequest,
    Outcome,
    Release,
)
from impactpb.sim.kernel import RobotKernel
from impactpb.sim.kinematics import TipGap
from impactpb.sim.perturbations import SampledRestitutionLaw
from impactpb.sim.plant import Plant
from impactpb.sim.roots import brent_root, grid_spacing, snap_root
from impactpb.sim.settings import SimSettings

__all__ = ["HybridStepper"]

FloatArray = NDArray[np.float64]


@dataclass
class _Walk:
    """One robot through one step: elapsed time, events, the current gap, its own buffers.

    ``q``, ``v``, ``tau`` (1, n) are the state and torque at the start of the sub-interval,
    ``qo``, ``vo`` the end of its free step, ``qs``, ``vs`` the samples of the event search.
    """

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
    q: FloatArray = field(init=False)
    v: FloatArray = field(init=False)
    tau: FloatArray = field(init=False)
    qo: FloatArray = field(init=False)
    vo: FloatArray = field(init=False)
    qs: FloatArray = field(init=False)
    vs: FloatArray = field(init=False)
    tip: FloatArray = field(init=False)

    def __post_init__(self) -> None:
        self.f0, self.fd0 = self.gaps[0], self.gaps[1]
        self.q, self.v, self.tau, self.qo, self.vo, self.qs, self.vs = np.zeros(
            (7, 1, self.q_out.shape[0])
        )
        self.tip = np.zeros((1, 6))

    def finish(
        self, q: FloatArray, v: FloatArray, gap: tuple[float, float]
    ) -> tuple[float, float]:
        """The step is done at state ``(q, v)``: copy it out, return its ``(f, ḟ)``."""
        self.q_out[:] = q
        self.v_out[:] = v
        return gap


WalkRun = Generator[ImpactRequest, ImpactResult, tuple[float, float, list[Event]]]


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
        self.law = plant.impact_law if law is None else law
        self.settings = settings
        self.kernel = kernel
        self.gap = TipGap(kernel, plant.surface, 1)
        self.contact = ContactDynamics(plant.robot, plant.surface)
        self.in_contact = np.zeros(batch_size, dtype=bool)
        self.armed = np.ones(batch_size, dtype=bool)
        self.evaluations = 0
        self.forced = 0

    def _step_into(
        self, walk: _Walk, length: float, q: FloatArray, v: FloatArray
    ) -> tuple[float, float]:
        """Free step of ``length`` [s] from the sub-interval start into ``q, v``; (f, ḟ)."""
        self.kernel.step(walk.q, walk.v, walk.tau, length, q, v, walk.tip)
        f, fd = self.gap.from_tips(walk.tip)
        return float(f[0]), float(fd[0])

    def advance_robots(
        self,
        robots: NDArray[np.intp],
        t0: float,
        h: float,
        q0: FloatArray,
        v0: FloatArray,
        tau: FloatArray,
        q_out: FloatArray,
        v_out: FloatArray,
        gaps: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
        margin: FloatArray,
    ) -> dict[int, Outcome]:
        """Integrate the robots ``robots`` over ``[t0, t0 + h]`` with their events.

        Each robot walks through its step alone; the impacts the walks reach are handed to
        the law together (one batched :meth:`ImpactLaw.apply` per round).

        Args:
            robots: Robot indices.
            t0: Step start [s].
            h: Step length [s].
            q0: Start positions (B, n) [rad] (not modified).
            v0: Start velocities (B, n) [rad/s] (not modified).
            tau: Torque held over the step (B, n) [N·m].
            q_out: On entry the free step of length ``h`` from ``(q0, v0)``; on exit, for
                ``robots``, the state at ``t0 + h`` [rad].
            v_out: Same for the velocities [rad/s].
            gaps: ``(f, ḟ)`` at the start and at the free end state (B,) [m], [m/s].
            margin: The step's dip margins (B,) [m] (:func:`~.hermite.dip_margin`).

        Returns:
            Per robot, ``(f [m], ḟ [m/s])`` at the end of the step and its events in time
            order, or the error (one of :data:`FAILURES`) that failed it.
        """
        outcomes: dict[int, Outcome] = {}
        pending: list[tuple[int, WalkRun, ImpactRequest]] = []
        for i in robots.tolist():
            walk = _Walk(t0, h, tuple(float(g[i]) for g in gaps),  # type: ignore[arg-type]
                         float(margin[i]), q_out[i], v_out[i])
            walk.q[0], walk.v[0], walk.tau[0] = q0[i], v0[i], tau[i]
            walk.qo[0], walk.vo[0] = q_out[i], v_out[i]
            self._resume(i, self._advance(i, walk), None, pending, outcomes)
        while pending:
            batch, pending = pending, []
            for (i, run, _), result in zip(batch, self._impacts([r for *_, r in batch]),
                                           strict=True):
                if isinstance(result, Exception):
                    outcomes[i] = result
                else:
                    self._resume(i, run, result, pending, outcomes)
        return outcomes

    @staticmethod
    def _resume(
        i: int, run: WalkRun, result: ImpactResult | None,
        pending: list[tuple[int, WalkRun, ImpactRequest]], outcomes: dict[int, Outcome],
    ) -> None:
        """Run robot ``i``'s walk on to its next impact (then ``pending``) or its end."""
        try:
            request = next(run) if result is None else run.send(result)
        except StopIteration as stop:
            outcomes[i] = stop.value
        except FAILURES as err:
            outcomes[i] = err
        else:
            pending.append((i, run, request))

    def _impacts(self, requests: list[ImpactRequest]) -> list[ImpactResult | Exception]:
        """The law at the impact states of several robots: one batched call.

        Should the batch fail, each robot's impact is applied alone, so the error fails
        only the robots it belongs to.
        """
        if len(requests) > 1:
            try:
                result = self.law.apply(np.array([q for q, _ in requests]),
                                        np.array([v for _, v in requests]))
            except FAILURES:
                pass
            else:
                return [result.robot(j) for j in range(len(requests))]
        out: list[ImpactResult | Exception] = []
        for q, v in requests:
            try:
                out.append(self.law.apply(q, v))
            except FAILURES as err:
                out.append(err)
        return out

    def _advance(self, i: int, walk: _Walk) -> WalkRun:
        """Robot ``i``'s walk through its step; yields at each impact for the law."""
        fresh = not self.in_contact[i]
        while True:
            if self.in_contact[i]:
                end = self._contact_part(i, walk)
            else:
                end = yield from self._free_part(i, walk, fresh)
            fresh = False
            if end is not None:
                return end[0], end[1], walk.events

    def _contact_part(self, i: int, walk: _Walk) -> tuple[float, float] | None:
        """Sustained contact from the walk's time on; ``(f, ḟ)`` when the step is done."""
        q, v = walk.q[0], walk.v[0]
        done, elapsed, gap = self._contact_step(
            i, walk, walk.t0 + walk.elapsed, walk.h - walk.elapsed, walk.forced
        )
        if not done:
            walk.elapsed += elapsed
            walk.count += 1
            walk.forced = walk.count >= self.settings.chatter_limit
            walk.f0, walk.fd0 = gap
        if done or walk.h - walk.elapsed <= 0.0:
            return walk.finish(q, v, gap)
        return None

    def _free_part(
        self, i: int, walk: _Walk, fresh: bool
    ) -> Generator[ImpactRequest, ImpactResult, tuple[float, float] | None]:
        """Free flight from the walk's time to its first event (handled) or the step end.

        ``fresh``: the loop's free step of the whole length is still valid (no event yet).
        Returns ``(f, ḟ)`` when the step is done.
        """
        st = self.settings
        rem = walk.h - walk.elapsed
        f1, fd1 = (walk.gaps[2], walk.gaps[3]) if fresh else self._step_into(
            walk, rem, walk.qo, walk.vo
        )
        armed = bool(self.armed[i])
        end = (walk.qo[0], walk.vo[0], (f1, fd1))
        if armed and f1 > 0.0 and not hermite_has_dip(walk.f0, walk.fd0, f1, fd1, rem, walk.margin):
            return walk.finish(*end)
        cross = find_first_crossing(
            lambda length: self._step_into(walk, length, walk.qs, walk.vs), rem, walk.f0,
            walk.fd0, f1, fd1, armed, margin=walk.margin, f_arm=st.arm_height,
            xtol=st.event_tol,
        )
        self.evaluations += cross.evaluations
        if cross.kind == "none":
            if not armed and f1 > st.arm_height:
                self.armed[i] = True
            return walk.finish(*end)
        q, v = walk.q[0], walk.v[0]
        fd_e = walk.fd0  # ḟ at the located state
        if cross.tau > 0.0:
            _, fd_e = self._step_into(walk, cross.tau, walk.qs, walk.vs)
            q[:] = walk.qs[0]
            v[:] = walk.vs[0]
        walk.count += 1
        limit = walk.forced or walk.count >= st.chatter_limit
        yield from self._event(i, walk, walk.t0 + walk.elapsed + cross.tau, cross.kind, fd_e,
                               limit)
        walk.elapsed += cross.tau
        walk.forced = limit
        walk.f0, walk.fd0 = self.gap.one(q, v)
        if walk.h - walk.elapsed <= 0.0:
            return walk.finish(q, v, (walk.f0, walk.fd0))
        return None

    def _event(
        self, i: int, walk: _Walk, t_e: float, kind: str, fd_e: float, limit: bool
    ) -> Generator[ImpactRequest, ImpactResult, None]:
        """Handle a located impact or landing (``ḟ = fd_e`` [m/s]) at the sub-interval start."""
        q, v, tau, events = walk.q[0], walk.v[0], walk.tau[0], walk.events
        if kind == "impact" and fd_e < 0.0:
            result = yield q, v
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
                self._enter_contact(i, walk, t_e, landing=False)
            else:
                self.armed[i] = False
            return
        # a landing (never got outside by arm_height) or a tangential touch
        if limit:
            self.forced += 1
        self._enter_contact(i, walk, t_e, landing=True)

    def _contact_step(
        self, i: int, walk: _Walk, t: float, rem: float, forced: bool
    ) -> tuple[bool, float, tuple[float, float]]:
        """Constrained step of robot ``i`` over ``rem`` [s] from the sub-interval start.

        Returns:
            ``(done, elapsed [s], (f, ḟ))``: done when the contact holds to the end of the
            step (the start state is then the end state); else the contact released after
            ``elapsed`` and the start state is the release state.
        """
        q, v, tau, events = walk.q[0], walk.v[0], walk.tau[0], walk.events
        qe, ve = walk.qo[0], walk.vo[0]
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

    def _enter_contact(self, i: int, walk: _Walk, t: float, landing: bool) -> None:
        q, v = walk.q[0], walk.v[0]
        self.contact.project(q, v)
        self.in_contact[i] = True
        self.armed[i] = False
        walk.events.append(ContactStart(t, q.copy(), v.copy(), landing))

    def release(self, i: int, t: float, q: FloatArray, v: FloatArray) -> Release:
        """Robot ``i`` leaves sustained contact at ``t`` [s] (free flight, unarmed)."""
        self.in_contact[i] = False
        self.armed[i] = False
        return Release(t, q.copy(), v.copy())

