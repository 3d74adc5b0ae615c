"""The simulation loop: digital control, RK4 steps, exact impact events (eqs. (3)-(8)).

``simulate(plant, controller, reference, initial, settings)`` integrates the hybrid system

* dynamics (3) between events: a :class:`~impactpb.sim.kernel.RobotKernel` call steps every
  robot of the ``(B, n)`` state (RK4; ETDRK4 with joint damping) and returns the tips;
* the controller sampled at ``control_rate`` with a zero-order hold: at every tick ``t_k``
  it receives the phases ``s = t_k − t_s(i−1)`` (eq. (8)), the measured states and
  ``q_d = q_r(s)``, ``q̇_d = q̇_r(s)``; its torque is held until the next tick;
* impacts located inside the step to ``event_tol`` and the impact law (6) applied there
  (:class:`~.hybrid.HybridStepper`, only for the robots whose step may hold an event); the
  controller is told the cycle ended (``end_cycle``) and the phase restarts;
* sustained contact with release (see :mod:`~.hybrid` and :mod:`~.contact`);
* an accuracy probe (:mod:`~.accuracy`) about every ``SAMPLE_EVERY`` steps.

A single run is a batch of one through the same loop, squeezed to the single layout (with
its event rows) when the trajectory is built; eligible runs hand their ticks to the
compiled kernel up to the event path (:mod:`~.native_ticks`).

Failures (see :func:`simulate`): a divergence or a failing impact stops that robot — and a
single run at once; a batch raises at its end, after the other robots finished.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impactpb.control import Controller
from impactpb.errors import SimulationError
from impactpb.reference import Reference
from impactpb.sim.accuracy import SAMPLE_EVERY, AccuracyMonitor, inaccuracy
from impactpb.sim.event_recording import EventRecording
from impactpb.sim.hermite import dip_margin, hermite_lower_bound, hermite_third
from impactpb.sim.hybrid import HybridStepper
from impactpb.sim.interrupts import execute_interruptible
from impactpb.sim.kernel import BACKEND, RobotKernel, TickLog, TickPlan
from impactpb.sim.kinematics import TipGap
from impactpb.sim.native_ticks import native_plan, native_refusal, native_ticks_end
from impactpb.sim.perturbations import start_run
from impactpb.sim.plant import Plant
from impactpb.sim.recorder import Recorder
from impactpb.sim.run_checks import (
    Failures,
    check_arguments,
    check_initial,
    check_output_shapes,
    divergences,
    log_rows,
)
from impactpb.sim.settings import InitialState, SimSettings
from impactpb.sim.trajectory import Trajectory
from impactpb.threads import resolve_threads

__all__ = ["ProgressCallback", "simulate"]

FloatArray = NDArray[np.float64]
ProgressCallback = Callable[[float, int], None]

def simulate(
    plant: Plant,
    controller: Controller,
    reference: Reference | None,
    initial: InitialState,
    settings: SimSettings,
    progress: ProgressCallback | None = None,
) -> Trajectory:
    """Simulate the controlled hybrid system.

    Args:
        plant: Robot, surface and impact law.
        controller: A model-free controller (``impactpb.control``); ``reset(B)`` is called
            first.
        reference: The reference motion of eq. (8), or None for a passive run (only with
            :class:`~impactpb.control.ZeroTorque`; ``q_d``, ``q̇_d`` are then logged as NaN).
        initial: Initial state, ``(n,)`` (single run) or ``(B, n)`` (batch).
        settings: Run settings.
        progress: Optional callback ``progress(t [s], impacts_so_far)`` called about every
            ``settings.progress_interval`` of simulated time.

    Returns:
        The trajectory (single or batch layout, see :mod:`impactpb.sim.trajectory`).

    Raises:
        ConfigError: Inconsistent arguments (joint counts, missing reference, bad types,
            wrong output shapes of the reference or the controller).
        PenetrationError: A robot starts with its tip inside the surface, or on it and
            moving into it.
        SimulationError: A robot diverged or an impact failed, or (``sim.accuracy: strict``)
            the run is inaccurate; ``.trajectory`` holds the trajectory up to there.
        SimulationInterrupted: KeyboardInterrupt (or :class:`~impactpb.errors.Terminated`)
            during the run; ``.trajectory`` holds the rows logged so far.
    """
    check_arguments(plant, controller, reference, initial, settings)
    return execute_interruptible(_Run(plant, controller, reference, initial, settings, progress))


def _read_only(a: FloatArray) -> FloatArray:
    view = a.view()
    view.setflags(write=False)
    return view


class _Run:
    """State of one simulation run (all robots)."""

    def __init__(
        self,
        plant: Plant,
        controller: Controller,
        reference: Reference | None,
        initial: InitialState,
        settings: SimSettings,
        progress: ProgressCallback | None,
    ) -> None:
        self.plant, self.controller, self.reference = plant, controller, reference
        self.settings, self.progress = settings, progress
        self.batched = initial.batched
        self.B, self.n = batch, n = initial.n_robots, initial.n
        self.kernel = RobotKernel(plant.robot)
        self.joint_names = plant.robot.joint_names  # q order, for the messages
        self.threads = resolve_threads(batch, settings.threads)
        self.gap = TipGap(self.kernel, plant.surface, batch)
        self.io, law = start_run(plant.perturbations, plant.impact_law, batch, n)
        self.stepper = HybridStepper(plant, settings, self.kernel, batch, law)
        self.accuracy = AccuracyMonitor(plant.robot, self.kernel, batch)
        self.next_probe = 0  # step count at which the next accuracy probe is due
        self.recorder = Recorder(n, batch, self.batched, log_rows(initial, settings))
        # the state, double-buffered; the controller sees read-only views
        self.state = [
            (np.array(initial.q), np.array(initial.v)),
            (np.empty((batch, n)), np.empty((batch, n))),
        ]
        self.read_only = [(_read_only(q), _read_only(v)) for q, v in self.state]
        self.tip = np.empty((batch, 6))
        self.tau = np.zeros((batch, n))
        self.force = np.zeros(batch)
        self.t_last = np.zeros(batch)
        self.failures = Failures(batch)
        self.nan = np.full((batch, n), np.nan)
        self.events = EventRecording(
            self.recorder, reference, controller, self.gap, self.stepper.contact, self.tau,
            self.t_last, self.batched, self.io,
        )
        self.vmax = float(np.max(np.abs(initial.v)))  # largest |q̇| of the state [rad/s]
        self.steps = self.event_steps = 0
        self.checked = False  # output shapes of the reference and the controller
        self.next_progress = 0.0  # simulated time of the next progress report [s]
        self.progress_tick = -1  # the tick of the latest report
        self.wall = time.perf_counter()
        self.f, self.fd = self.gap(*self.state[0])
        self.third = np.full(batch, np.nan)  # hermite_third of each robot's previous step
        # the native ticks' outputs: f, ḟ, third and dip margin of the latest step, need
        self.next_gap = tuple(np.empty(batch) for _ in range(4))
        self.need = np.zeros(batch, dtype=bool)
        self.stepper.armed[:] = check_initial(self.f, self.fd, settings, self.batched)

    # ------------------------------------------------------------------------ the loop

    def execute(self) -> Trajectory:
        st = self.settings
        self.controller.reset(self.B)
        ticks = st.n_ticks
        plan = native_plan(st, self.controller, self.reference, self.plant, self.n)
        k = 0
        while k < ticks:
            if plan is not None and k > 0 and self._native_ready():
                k, done = self._native_ticks(plan, k, ticks)
                if done:
                    continue
            self._tick(k, ticks)  # the first tick, a tick with events, other runs
            k += 1
        phase, q_d, v_d = self._control(st.duration)
        self._log_tick(st.duration, phase, q_d, v_d)
        if self.progress is not None:
            self.progress(st.duration, self.recorder.total_impacts)
        traj = self._build(st.duration)
        error = self.failures.error(traj)
        if error is not None:
            raise error
        accuracy = traj.meta["accuracy"]
        if st.accuracy == "strict" and not accuracy["ok"]:
            raise SimulationError(st.duration, inaccuracy(accuracy), None, traj)
        return traj

    def _tick(self, k: int, ticks: int) -> None:
        """Control tick ``k`` of ``ticks`` in Python: control, log, progress, steps, checks."""
        st = self.settings
        substeps = st.substeps
        t = k * st.dt
        t_end = st.duration if k == ticks - 1 else (k + 1) * st.dt
        phase, q_d, v_d = self._control(t)
        if k % st.log_every == 0:
            self._log_tick(t, phase, q_d, v_d)
        if k == 0:
            self._check_divergence(0.0)  # an initial state beyond max_speed fails at once
        self._report_progress(k, t)
        h = (t_end - t) / substeps
        self._probe(h)
        for j in range(substeps):
            self._substep(t + j * h, h)
        self.steps += substeps
        self._check_divergence(t_end)

    def _probe(self, h: float) -> None:
        """The accuracy probe of the state and torque of this tick (step ``h`` [s]), if due."""
        if self.steps >= self.next_probe:
            self.accuracy.probe(*self.state[0], self.tau, h)
            self.next_probe = self.steps + SAMPLE_EVERY

    def _report_progress(self, k: int, t: float) -> None:
        """The progress callback at tick ``k`` (time ``t``) when due, at most once a tick."""
        if self.progress is not None and k != self.progress_tick and t >= self.next_progress:
            self.progress(t, self.recorder.total_impacts)
            self.next_progress += self.settings.progress_interval
            self.progress_tick = k

    # ------------------------------------------------------------------------ native ticks

    def _native_ready(self) -> bool:
        """No robot failed or is in sustained contact (their ticks need the Python tick)."""
        return not self.failures.count and not bool(self.stepper.in_contact.any())

    def _native_ticks(self, plan: TickPlan, k: int, ticks: int) -> tuple[int, bool]:
        """Compiled ticks from ``k`` to the next progress report; returns ``(k, done)``.

        A tick the kernel leaves half done (a robot needs the event path) is finished here;
        ``done`` is False when tick ``k`` must run in Python (the reference rejects a phase).
        """
        st, rec = self.settings, self.recorder
        self._report_progress(k, k * st.dt)
        due = None if self.progress is None else self.next_progress
        k_end = native_ticks_end(k, ticks, st.dt, due, self.B)
        rec.reserve((k_end - k) // st.log_every + 1)
        log = TickLog(self.n, *rec.tick_buffers())  # after reserve: the buffers stay put
        (q, v), (q1, v1) = self.state
        self.force[:] = 0.0
        k_new, rows, vmax, partial, diverged = self.kernel.run_ticks(
            plan, log, k, k_end, (q, v, q1, v1), self.tip, self.tau, self.t_last,
            (self.f, self.fd, self.third, *self.next_gap), self.need,
            self.stepper.armed, rec.rows, self.threads,
        )
        rec.advance(rows)
        self.steps += k_new - k
        if k_new > k or partial:
            self.vmax = vmax
        if diverged:
            self._check_divergence(st.duration if k_new == ticks else k_new * st.dt)
            return k_new, True
        if not partial:
            return k_new, k_new == k_end
        t = k_new * st.dt  # tick k_new: control, row and step done; the event path is left
        t_end = st.duration if k_new == ticks - 1 else (k_new + 1) * st.dt
        self._probe(t_end - t)
        self.steps += 1
        f1, fd1, third1 = (a.copy() for a in self.next_gap[:3])  # they become the state
        self._events(t, t_end - t, self.tau, f1, fd1, third1, self.next_gap[3], self.need)
        self._check_divergence(t_end)
        return k_new + 1, True

    def _control(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Controller at tick ``t``: phases (B,), desired motion (B, n), held torque."""
        q, v = self.read_only[0] if self.io is None else self.io.measure(*self.state[0])
        phase = t - self.t_last
        if self.reference is None:
            q_d, v_d = self.nan, self.nan
        else:
            q_d, v_d, _ = self.reference.evaluate(phase)
        tau = self.controller.torque(phase, q, v, q_d, v_d)
        if not self.checked:
            check_output_shapes(q_d, v_d, tau, (self.B, self.n))
            self.checked = True
        self.tau[:] = tau if self.io is None else self.io.actuate(tau)
        if self.failures.count:
            self.tau[~self.failures.alive] = np.nan
        self.force[:] = 0.0
        if self.stepper.in_contact.any():
            for i in np.flatnonzero(self.stepper.in_contact & self.failures.alive):
                self.force[i] = self._contact_force(int(i), t)
        return phase, q_d, v_d

    def _contact_force(self, i: int, t: float) -> float:
        """Contact force under the new torque; a tensile one releases the contact now."""
        q, v = (a[i] for a in self.state[0])
        lam = self.stepper.contact.force(q, v, self.tau[i])
        if lam > 0.0:
            return lam
        self.events.record(i, [self.stepper.release(i, t, q, v)])
        return 0.0

    def _substep(self, t0: float, h: float) -> None:
        """One step of every robot, then the event path of those that may need it."""
        (q, v), (q1, v1) = self.state
        tau = self.tau if self.io is None else self.io.plant_torque(self.tau, v)
        self.vmax = self.kernel.step(q, v, tau, h, q1, v1, self.tip, self.threads)
        f1, fd1 = self.gap.from_tips(self.tip)
        st = self.stepper
        third = hermite_third(self.f, self.fd, f1, fd1, h)
        margin = dip_margin(third, self.third, h, self.settings.dip_margin)
        need = hermite_lower_bound(self.f, self.fd, f1, fd1, h) <= margin
        need |= st.in_contact
        need |= ~st.armed
        self._events(t0, h, tau, f1, fd1, third, margin, need)

    def _events(
        self, t0: float, h: float, tau: FloatArray, f1: FloatArray, fd1: FloatArray,
        third: FloatArray, margin: FloatArray, need: NDArray[np.bool_],
    ) -> None:
        """The event path of the robots in ``need``; then the step's end becomes the state.

        Every robot took the step from ``t0`` (``h`` [s], torque ``tau``) into ``state[1]``:
        end gaps ``f1``, ``fd1``, ``third``, dip ``margin``.
        """
        (q, v), (q1, v1) = self.state
        robots = np.flatnonzero(need & self.failures.alive)
        self.event_steps += robots.size
        outcomes = self.stepper.advance_robots(
            robots, t0, h, q, v, tau, q1, v1, (self.f, self.fd, f1, fd1), margin
        )
        for i in robots.tolist():
            outcome = outcomes[i]
            if isinstance(outcome, Exception):
                self._fail(i, t0, f"{type(outcome).__name__}: {outcome}")
                continue
            f1[i], fd1[i], events = outcome
            if events:
                third[i] = np.nan  # the step's end values are not one smooth path
            self.events.record(i, events)
            # the event path replaced this robot's end state: fold its speeds into the
            # bound (a NaN on either side stays NaN)
            vi = float(np.max(np.abs(v1[i])))
            if self.vmax == self.vmax and not vi <= self.vmax:
                self.vmax = vi
        self.f, self.fd, self.third = f1, fd1, third
        self.state.reverse()
        self.read_only.reverse()

    def _check_divergence(self, t: float) -> None:
        limit = self.settings.max_speed
        fsum = float(np.sum(self.f))  # a NaN/inf position shows in f
        if self.vmax <= limit and fsum - fsum == 0.0:
            return
        for i, cause in divergences(*self.state[0], self.failures.alive, limit, self.joint_names):
            self._fail(i, t, cause, diverged=True)

    def _fail(self, i: int, t: float, cause: str, diverged: bool = False) -> None:
        self.failures.mark(i, t, cause, diverged)
        for q, v in self.state:
            q[i] = np.nan
            v[i] = np.nan
        self.f[i] = np.nan
        self.fd[i] = np.nan
        if not self.batched:
            raise SimulationError(t, cause, None, self._build(t), diverged=diverged)

    # ------------------------------------------------------------------------ the log

    def _log_tick(self, t: float, phase: FloatArray, q_d: FloatArray, v_d: FloatArray) -> None:
        q, v = self.state[0]
        if self.failures.count:  # rows of a failed robot are NaN
            dead = ~self.failures.alive
            q_d, v_d, phase = np.array(q_d), np.array(v_d), np.array(phase)
            q_d[dead] = v_d[dead] = np.nan
            phase[dead] = np.nan
        self.recorder.row(t, q, v, self.tau, q_d, v_d, self.f, phase, self.stepper.in_contact,
                          self.force)

    def _build(self, t_final: float) -> Trajectory:
        meta: dict[str, Any] = {
            "robot": getattr(self.plant.robot, "name", "robot"),
            "n": self.n,
            "batch_size": self.B,
            "restitution": self.plant.restitution,
            "surface": self.plant.surface.describe(),
            "controller": type(self.controller).__name__,
            "reference": None if self.reference is None else type(self.reference).__name__,
            "settings": self.settings.as_dict(),
            "backend": BACKEND,
            "tick_loop": native_refusal(self.settings, self.controller, self.reference,
                                        self.plant) or "compiled",
            "threads": self.threads,
            "steps": self.steps,
            "event_steps": self.event_steps,
            "event_evaluations": self.stepper.evaluations,
            "forced_contacts": self.stepper.forced,
            "t_final": t_final,
            "accuracy": self.accuracy.report(self.steps),
            "wall_time": time.perf_counter() - self.wall,
        }
        return self.recorder.build(meta, t_final, self.failures.time, self.failures.cause)
