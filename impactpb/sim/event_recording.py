"""Recording a robot's events: the log, the event rows, the controller's cycle end (eq. (8)).

The hybrid stepper returns a robot's events of one step as values (:class:`~.hybrid.Impact`,
:class:`~.hybrid.ContactStart`, :class:`~.hybrid.Release`, :class:`~.hybrid.Drift`);
:class:`EventRecording` turns them into what the run keeps: the recorder's impact list and
contact intervals, the extra rows of a single run at each event, and at an impact the end of
the controller's cycle and the restart of the phase ``s = t − t_s(i)`` (eq. (8)). A
reference that adapts between cycles (``observe_impact``, e.g.
:class:`~impactpb.reference.AdaptiveCubicReference`) is started with the run and told each
impact's measured velocities before the phase restarts, so its new cycle starts with them.

Event order in a batch: the robots flagged in a step are handled one after the other in
index order, each over the whole step at its own event times; ``end_cycle`` calls of
different robots are therefore not sorted by time across robots (each robot's own calls
are), which is all a row-independent batched controller needs.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from impactpb.control import Controller
from impactpb.reference import Reference
from impactpb.sim.contact import ContactDynamics
from impactpb.sim.hybrid_outcomes import ContactStart, Drift, Event, Impact, Release
from impactpb.sim.kinematics import TipGap
from impactpb.sim.perturbations import PerturbedIO
from impactpb.sim.recorder import Recorder
from impactpb.sim.trajectory import ROW_IMPACT_POST, ROW_IMPACT_PRE, ROW_LANDING, ROW_RELEASE

__all__ = ["EventRecording"]

FloatArray = NDArray[np.float64]


class EventRecording:
    """Records the events of the robots of one run.

    Args:
        recorder: The run's log.
        reference: The reference (for ``q_d`` of the event rows), or None.
        controller: Told the end of each cycle (``end_cycle``).
        gap: Tip gap of one robot (the event rows' signed distance).
        contact: Constrained dynamics (the contact force of an event row in contact).
        tau: The run's held torque (B, n) [N·m]; read when a row is written (shared).
        t_last: The run's times of the latest impact (B,) [s]; updated at each impact
            (shared: the phase of the next ticks starts there).
        batched: Batch layout: no event rows (only tick rows).
        io: The run's perturbed measurements (noisy impact velocities), or None.
    """

    def __init__(
        self, recorder: Recorder, reference: Reference | None, controller: Controller,
        gap: TipGap, contact: ContactDynamics, tau: FloatArray, t_last: FloatArray,
        batched: bool, io: PerturbedIO | None = None,
    ) -> None:
        self.recorder, self.reference, self.controller = recorder, reference, controller
        self.gap, self.contact = gap, contact
        self.tau, self.t_last, self.batched = tau, t_last, batched
        self._nan = np.full(tau.shape[1], np.nan)
        self.io = io
        self._observe = getattr(reference, "observe_impact", None)
        start = getattr(reference, "start", None)
        if start is not None:
            start(tau.shape[0])

    def record(self, i: int, events: list[Event]) -> None:
        """Record robot ``i``'s events; an impact ends the controller's cycle (eq. (8))."""
        rec = self.recorder
        for ev in events:
            if isinstance(ev, Impact):
                cycle = ev.t - float(self.t_last[i])
                v_post = np.asarray(ev.result.v_post)
                self._row(i, ev.t, ev.q, ev.v_pre, ROW_IMPACT_PRE, False)
                rec.impact(i, ev, cycle)
                if cycle > 0.0:
                    self.controller.end_cycle(np.array([i]), np.array([cycle]))
                if self._observe is not None:
                    self._tell_reference(i, cycle, ev.q, ev.v_pre, v_post)
                self.t_last[i] = ev.t
                self._row(i, ev.t, ev.q, v_post, ROW_IMPACT_POST, ev.contact_after)
            elif isinstance(ev, ContactStart):
                rec.contact_start(i, ev.t)
                if ev.landing:
                    self._row(i, ev.t, ev.q, ev.v, ROW_LANDING, True)
            elif isinstance(ev, Release):
                rec.contact_end(i, ev.t)
                self._row(i, ev.t, ev.q, ev.v, ROW_RELEASE, False)
            elif isinstance(ev, Drift):
                rec.contact_drift(i, ev.drift)

    def _tell_reference(
        self, i: int, cycle: float, q: FloatArray, v_pre: FloatArray, v_post: FloatArray
    ) -> None:
        """Robot ``i``'s cycle time [s] and measured impact posture and velocities."""
        if self.io is not None:
            q, v_pre, v_post = self.io.measure_impact(q, v_pre, v_post)
        assert self._observe is not None
        self._observe(i, cycle, q, v_pre, v_post)

    def _row(
        self, i: int, t: float, q: FloatArray, v: FloatArray, kind: int, contact: bool
    ) -> None:
        """A row at an event of a single run, at the phase of time ``t`` [s]."""
        if self.batched:
            return
        phase = t - float(self.t_last[i])
        if self.reference is None:
            q_d = v_d = self._nan
        else:
            q_d, v_d, _ = self.reference.evaluate(np.array([phase]))
        f, _ = self.gap.one(q, v)
        force = self.contact.force(q, v, self.tau[i]) if contact else 0.0
        self.recorder.row(t, q, v, self.tau[i], q_d, v_d, f, phase, contact, force, kind)
