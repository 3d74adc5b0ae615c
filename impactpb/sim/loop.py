"""The simulation loop: digital control, RK4 steps, exact impact events (eqs. (3)-(8)).

``simulate(plant, controller, reference, initial, settings)`` integrates the hybrid system

* dynamics (3) between events: one :class:`~impactpb.sim.kernel.RobotKernel` call steps
  every robot of the ``(B, n)`` state (RK4 with the joint damping split off and solved
  exactly, ``substeps`` steps per control period) and returns the tips;
* the controller sampled at ``control_rate`` with a zero-order hold: at every tick ``t_k``
  it receives the phases ``s = t_k − t_s(i−1)`` (eq. (8)), the measured states and
  ``q_d = q_r(s)``, ``q̇_d = q̇_r(s)``; its torque is held until the next tick;
* impacts located inside the step to ``event_tol`` and the impact law (6) applied there
  (:class:`~.hybrid.HybridStepper`, only for the robots whose step may hold an event); the
  controller is told the cycle ended (``end_cycle``) and the phase restarts;
* sustained contact with release (see :mod:`~.hybrid` and :mod:`~.contact`).

Native ticks (``settings.native_ticks``, on by default): for one robot with one step per
tick, the shipped :class:`~impactpb.control.PassivityPD` or
:class:`~impactpb.control.RepetitiveController` with diagonal gains, a
:class:`~impactpb.reference.CubicImpactReference` and a :class:`~impactpb.surfaces.Plane`,
the loop hands each run of ticks in free flight (armed, not in contact) up to the next
progress report to one :meth:`~impactpb.sim.kernel.RobotKernel.run_ticks` call, which does
per tick what :meth:`_Run._tick` does, with the same float operations, and stops before a
tick whose step may hold an event; that tick runs here. The first tick always runs here
(the output shape checks). Other runs take the Python tick throughout.

A single run is a batch of one through the same loop; its trajectory is squeezed to the
single layout (which also holds event rows) when it is built. The reference's and the
controller's output shapes are checked on the first tick.

Event order in a batch: the robots flagged in a step are handled one after the other in
index order, each over the whole step at its own event times; ``end_cycle`` calls of
different robots are therefore not sorted by time across robots (each robot's own calls
are), which is all a row-independent batched controller needs.

Failures: an initial state with the tip inside the surface raises
:class:`~impactpb.errors.PenetrationError` before any step; a divergence (NaN/inf state, a
joint speed above ``max_speed``) or a failing impact stops that robot and raises
:class:`~impactpb.errors.SimulationError` with the trajectory up to there attached —
immediately for a single run, at the end of the run for a batch (the other robots finish).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impactpb.control import Controller, PassivityPD, RepetitiveController, ZeroTorque
from impactpb.errors import (
    ConfigError,
    ImpactPBError,
    PenetrationError,
    SimulationError,
    SimulationInterrupted,
    Terminated,
)
from impactpb.reference import PHASE_TOL, CubicImpactReference, Reference
from impactpb.sim.events import hermite_lower_bound
from impactpb.sim.hybrid import ContactStart, Drift, Event, HybridStepper, Impact, Release
from impactpb.sim.kernel import RobotKernel, TickLog, TickPlan
from impactpb.sim.kinematics import TipGap
from impactpb.sim.plant import Plant
from impactpb.sim.recorder import Recorder
from impactpb.sim.settings import InitialState, SimSettings
from impactpb.sim.trajectory import (
    ROW_IMPACT_POST,
    ROW_IMPACT_PRE,
    ROW_LANDING,
    ROW_RELEASE,
    Trajectory,
)
from impactpb.surfaces import Plane
from impactpb.threads import resolve_threads

__all__ = ["MAX_LOG_BYTES", "PENETRATION_TOL", "ProgressCallback", "simulate"]

FloatArray = NDArray[np.float64]
ProgressCallback = Callable[[float, int], None]

#: An initial tip this far inside the surface [m] is still accepted as on the surface.
PENETRATION_TOL = 1e-9
#: Largest trajectory log a run may allocate [bytes]; beyond it ``sim.log_every`` must grow.
MAX_LOG_BYTES = 4e9
#: Most control ticks of one native-ticks kernel call (about 30 ms of a 2-link arm): the
#: GIL-free call delays signal handlers (Ctrl-C) at most that long.
NATIVE_TICKS_MAX = 10_000
#: ``Trajectory.meta["backend"]``: what integrated the free flight.
BACKEND = "impactpb.sim._kernel (RK4, exact damping half-flows)"

_FAILURES = (ImpactPBError, ArithmeticError, ValueError, RuntimeError, np.linalg.LinAlgError)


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
        SimulationError: A robot diverged or an impact failed; ``.trajectory`` holds the
            trajectory up to the failure (all robots for a batch).
        SimulationInterrupted: KeyboardInterrupt (or :class:`~impactpb.errors.Terminated`)
            during the run; ``.trajectory`` holds the rows logged so far.
    """
    _check_arguments(plant, controller, reference, initial, settings)
    run = _Run(plant, controller, reference, initial, settings, progress)
    try:
        return run.execute()
    except KeyboardInterrupt as err:  # Ctrl-C, or SIGTERM raised as Terminated
        name = err.signal_name if isinstance(err, Terminated) else "SIGINT"
        t = run.recorder.last_time
        raise SimulationInterrupted(t, run._build(t), name) from err


def _check_arguments(
    plant: object, controller: object, reference: object, initial: object, settings: object
) -> None:
    if not isinstance(plant, Plant):
        raise ConfigError("plant", f"expected an impactpb.sim.Plant, got {type(plant).__name__}")
    if not isinstance(settings, SimSettings):
        raise ConfigError(
            "sim", f"expected an impactpb.sim.SimSettings, got {type(settings).__name__}"
        )
    if not isinstance(initial, InitialState):
        raise ConfigError(
            "initial", f"expected an impactpb.sim.InitialState, got {type(initial).__name__}"
        )
    n = plant.n
    if initial.n != n:
        raise ConfigError(
            "initial.q", f"expected {n} values per robot for the {n}-joint robot, got {initial.n}"
        )
    for name in ("n", "reset", "torque", "end_cycle"):
        if not hasattr(controller, name):
            raise ConfigError(
                "controller", f"{type(controller).__name__} lacks '{name}' of the Controller API"
            )
    if int(getattr(controller, "n")) != n:
        raise ConfigError(
            "controller",
            f"the controller is for {getattr(controller, 'n')} joints, the robot has {n}",
        )
    if reference is None:
        if not isinstance(controller, ZeroTorque):
            raise ConfigError(
                "reference",
                f"a reference is required with controller {type(controller).__name__} "
                "(only ZeroTorque runs without one)",
            )
        return
    if not hasattr(reference, "evaluate"):
        raise ConfigError("reference", f"{type(reference).__name__} has no evaluate(s)")
    ref_n = getattr(reference, "n", n)
    if int(ref_n) != n:
        raise ConfigError("reference", f"the reference is for {ref_n} joints, the robot has {n}")


def _log_rows(initial: InitialState, settings: SimSettings) -> int:
    """Tick rows of the log (ticks 0, k, 2k, ... and the final row), within MAX_LOG_BYTES."""
    batch, n = initial.n_robots, initial.n
    rows = (settings.n_ticks - 1) // settings.log_every + 2
    log_bytes = batch * rows * (5 * n + 4) * 8
    if log_bytes > MAX_LOG_BYTES:
        every = math.ceil(settings.log_every * log_bytes / MAX_LOG_BYTES)
        raise ConfigError(
            "sim.log_every",
            f"logging {batch} robots every {settings.log_every} tick(s) for "
            f"{settings.duration:g} s would take {log_bytes / 1e9:.1f} GB (limit "
            f"{MAX_LOG_BYTES / 1e9:.0f} GB); use sim.log_every >= {every}",
        )
    return rows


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
        self.threads = resolve_threads(batch, settings.threads)
        self.gap = TipGap(self.kernel, plant.surface, batch)
        self.stepper = HybridStepper(plant, settings, self.kernel, batch)
        self.recorder = Recorder(n, batch, self.batched, _log_rows(initial, settings))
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
        self.alive = np.ones(batch, dtype=bool)
        self.failed = 0  # number of failed robots
        self.fail_time = np.full(batch, np.nan)
        self.fail_cause = [""] * batch
        self.fail_diverged = np.zeros(batch, dtype=bool)
        self.nan = np.full((batch, n), np.nan)
        self.vmax = float(np.max(np.abs(initial.v)))  # largest |q̇| of the state [rad/s]
        self.steps = 0
        self.event_steps = 0
        self.checked = False  # output shapes of the reference and the controller
        self.next_progress = 0.0  # simulated time of the next progress report [s]
        self.progress_tick = -1  # the tick of the latest report
        self.wall = time.perf_counter()
        self.f, self.fd = self.gap(*self.state[0])
        self._check_initial()

    def _check_initial(self) -> None:
        """Tips inside the surface (or on it, moving in) are a PenetrationError."""
        for b in range(self.B):
            f, fd = float(self.f[b]), float(self.fd[b])
            who = f"robot {b}" if self.batched else "the robot"
            if not f >= -PENETRATION_TOL:
                raise PenetrationError(
                    f"initial state: {who} has its tip inside the surface, signed distance "
                    f"f = {f:.6g} m < 0 (tolerance {PENETRATION_TOL:g} m)"
                )
            if f <= self.settings.arm_height:
                if fd < 0.0:
                    raise PenetrationError(
                        f"initial state: {who} starts on the surface (f = {f:.3g} m) moving "
                        f"into it (ḟ = {fd:.6g} m/s); start outside or with ḟ >= 0"
                    )
                self.stepper.armed[b] = False

    # ------------------------------------------------------------------------ the loop

    def execute(self) -> Trajectory:
        st = self.settings
        self.controller.reset(self.B)
        ticks = st.n_ticks
        plan = self._native_plan()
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
        failed = np.flatnonzero(~self.alive)
        if failed.size:
            i = int(failed[np.argmin(self.fail_time[failed])])
            more = f" ({failed.size} of {self.B} robots failed)" if failed.size > 1 else ""
            raise SimulationError(float(self.fail_time[i]), self.fail_cause[i] + more, i, traj,
                                  diverged=bool(self.fail_diverged[i]))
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
        for j in range(substeps):
            self._substep(t + j * h, h)
        self.steps += substeps
        self._check_divergence(t_end)

    def _report_progress(self, k: int, t: float) -> None:
        """The progress callback at tick ``k`` (time ``t``) when due, at most once a tick."""
        if self.progress is not None and k != self.progress_tick and t >= self.next_progress:
            self.progress(t, self.recorder.total_impacts)
            self.next_progress += self.settings.progress_interval
            self.progress_tick = k

    # ------------------------------------------------------------------------ native ticks

    def _native_plan(self) -> TickPlan | None:
        """The kernel's plan when the compiled ticks can run this run, else None.

        Eligible: ``SimSettings.native_ticks``, one robot, one step per tick, exactly the shipped
        PassivityPD or RepetitiveController with diagonal gains, a CubicImpactReference and
        a Plane (what :meth:`RobotKernel.run_ticks` reproduces operation for operation).
        """
        st, ctrl, ref, surface = self.settings, self.controller, self.reference, self.plant.surface
        if not (st.native_ticks and self.B == 1 and st.substeps == 1):
            return None
        if type(ref) is not CubicImpactReference or type(surface) is not Plane:
            return None
        if type(ctrl) is not PassivityPD and type(ctrl) is not RepetitiveController:
            return None
        kv, kp = ctrl.kv.diagonal, ctrl.kp.diagonal
        if kv is None or kp is None:
            return None
        plan = TickPlan(
            self.n, st.dt, st.duration, st.n_ticks, st.log_every, st.dip_margin,
            st.max_speed, -PHASE_TOL, np.ascontiguousarray(kv, dtype=np.float64),
            np.ascontiguousarray(kp, dtype=np.float64),
            np.ascontiguousarray(ref.coefficients, dtype=np.float64), ref.duration,
            np.ascontiguousarray(surface.normal_vector), np.ascontiguousarray(surface.point),
        )
        if isinstance(ctrl, RepetitiveController):
            mem = ctrl.cycle_memory
            plan.set_memory(ctrl.alpha, ctrl.beta, mem.dt, mem.horizon, *mem.robot_buffers)
        return plan

    def _native_ready(self) -> bool:
        """The robot is alive, armed and in free flight (no event path needed up front)."""
        st = self.stepper
        return not self.failed and bool(st.armed[0]) and not bool(st.in_contact[0])

    def _native_ticks(self, plan: TickPlan, k: int, ticks: int) -> tuple[int, bool]:
        """Compiled ticks from ``k`` to the next progress report; returns ``(k, done)``.

        At most ``NATIVE_TICKS_MAX`` ticks a call. ``done`` is False when tick ``k`` (the
        returned one) must run in Python: its step may hold an event, or its phase is
        rejected by the reference.
        """
        st, rec = self.settings, self.recorder
        dt = st.dt
        self._report_progress(k, k * dt)
        limit = min(ticks, k + NATIVE_TICKS_MAX)  # Python sees signals between calls
        k_end = limit
        if self.progress is not None:  # the first tick after k with a report due
            due = self.next_progress
            k_end = min(limit, max(k + 1, math.ceil(due / dt)))
            while k_end > k + 1 and (k_end - 1) * dt >= due:
                k_end -= 1
            while k_end < limit and k_end * dt < due:
                k_end += 1
        rec.reserve((k_end - k) // st.log_every + 1)
        log = TickLog(self.n, *rec.tick_buffers())  # after reserve: the buffers stay put
        (q, v), (q1, v1) = self.state
        self.force[:] = 0.0
        k_new, rows, vmax, f, fd, diverged = self.kernel.run_ticks(
            plan, log, k, k_end, (q, v, q1, v1), self.tip, self.tau,
            float(self.t_last[0]), (float(self.f[0]), float(self.fd[0])), rec.rows,
        )
        rec.advance(rows)
        if k_new > k:
            self.steps += k_new - k
            self.vmax = vmax
            self.f[0], self.fd[0] = f, fd
        if diverged:
            self._check_divergence(st.duration if k_new == ticks else k_new * dt)
            return k_new, True
        return k_new, k_new == k_end

    def _control(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Controller at tick ``t``: phases (B,), desired motion (B, n), held torque."""
        q, v = self.read_only[0]
        phase = t - self.t_last
        if self.reference is None:
            q_d, v_d = self.nan, self.nan
        else:
            q_d, v_d, _ = self.reference.evaluate(phase)
        tau = self.controller.torque(phase, q, v, q_d, v_d)
        if not self.checked:
            self._check_shapes(q_d, v_d, tau)
        self.tau[:] = tau
        if self.failed:
            self.tau[~self.alive] = np.nan
        self.force[:] = 0.0
        if self.stepper.in_contact.any():
            for i in np.flatnonzero(self.stepper.in_contact & self.alive):
                self.force[i] = self._contact_force(int(i), t)
        return phase, q_d, v_d

    def _check_shapes(self, q_d: Any, v_d: Any, tau: Any) -> None:
        shape = (self.B, self.n)
        if np.shape(q_d) != shape or np.shape(v_d) != shape:
            raise ConfigError(
                "reference",
                f"evaluate returned shapes {np.shape(q_d)}, {np.shape(v_d)} for {self.B} "
                f"phases, expected {shape}",
            )
        if np.shape(tau) != shape:
            raise ConfigError("controller", f"torque returned shape {np.shape(tau)}, "
                                            f"expected {shape}")
        self.checked = True

    def _contact_force(self, i: int, t: float) -> float:
        """Contact force under the new torque; a tensile one releases the contact now."""
        q, v = (a[i] for a in self.state[0])
        lam = self.stepper.contact.force(q, v, self.tau[i])
        if lam > 0.0:
            return lam
        self._record(i, [self.stepper.release(i, t, q, v)])
        return 0.0

    def _substep(self, t0: float, h: float) -> None:
        """One step of every robot, then the event path of those that may need it."""
        (q, v), (q1, v1) = self.state
        self.vmax = self.kernel.step(q, v, self.tau, h, q1, v1, self.tip, self.threads)
        f1, fd1 = self.gap.from_tips(self.tip)
        st = self.stepper
        need = hermite_lower_bound(self.f, self.fd, f1, fd1, h) <= self.settings.dip_margin
        need |= st.in_contact
        need |= ~st.armed
        need &= self.alive
        for i in np.flatnonzero(need):
            self.event_steps += 1
            gaps = (float(self.f[i]), float(self.fd[i]), float(f1[i]), float(fd1[i]))
            try:
                f1[i], fd1[i], events = st.advance(
                    int(i), t0, h, q[i], v[i], self.tau[i], q1[i], v1[i], gaps
                )
            except _FAILURES as err:
                self._fail(int(i), t0, f"{type(err).__name__}: {err}")
                continue
            self._record(int(i), events)
            # the event path replaced this robot's end state: fold its speeds into the
            # bound (a NaN on either side stays NaN)
            vi = float(np.max(np.abs(v1[i])))
            if self.vmax == self.vmax and not vi <= self.vmax:
                self.vmax = vi
        self.f, self.fd = f1, fd1
        self.state.reverse()
        self.read_only.reverse()

    def _check_divergence(self, t: float) -> None:
        limit = self.settings.max_speed
        fsum = float(np.sum(self.f))  # a NaN/inf position shows in f
        if self.vmax <= limit and fsum - fsum == 0.0:
            return
        q, v = self.state[0]
        ok = np.abs(v).max(axis=1) <= limit
        ok &= np.isfinite(q).all(axis=1)
        for i in np.flatnonzero(~ok & self.alive):
            if not np.all(np.isfinite(q[i])) or not np.all(np.isfinite(v[i])):
                cause = "the state became NaN/inf (divergence)"
            else:
                j = int(np.argmax(np.abs(v[i])))
                cause = (
                    f"divergence: joint {j} speed |q̇| = {abs(float(v[i, j])):.6g} rad/s "
                    f"exceeds sim.max_speed = {limit:g} rad/s"
                )
            self._fail(int(i), t, cause, diverged=True)

    def _fail(self, i: int, t: float, cause: str, diverged: bool = False) -> None:
        self.alive[i] = False
        self.failed += 1
        self.fail_time[i] = t
        self.fail_cause[i] = cause
        self.fail_diverged[i] = diverged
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
        if self.failed:  # rows of a failed robot are NaN
            dead = ~self.alive
            q_d, v_d, phase = np.array(q_d), np.array(v_d), np.array(phase)
            q_d[dead] = v_d[dead] = np.nan
            phase[dead] = np.nan
        self.recorder.row(t, q, v, self.tau, q_d, v_d, self.f, phase, self.stepper.in_contact,
                          self.force)

    def _event_row(
        self, i: int, t: float, q: FloatArray, v: FloatArray, kind: int, contact: bool
    ) -> None:
        """A row at an event of a single run, at the phase of time ``t`` [s]."""
        if self.batched:
            return
        phase = t - float(self.t_last[i])
        if self.reference is None:
            q_d = v_d = self.nan[0]
        else:
            q_d, v_d, _ = self.reference.evaluate(np.array([phase]))
        f, _ = self.gap.one(q, v)
        force = self.stepper.contact.force(q, v, self.tau[i]) if contact else 0.0
        self.recorder.row(t, q, v, self.tau[i], q_d, v_d, f, phase, contact, force, kind)

    def _record(self, i: int, events: list[Event]) -> None:
        """Record robot ``i``'s events; an impact ends the controller's cycle (eq. (8))."""
        rec = self.recorder
        for ev in events:
            if isinstance(ev, Impact):
                cycle = ev.t - float(self.t_last[i])
                v_post = np.asarray(ev.result.v_post)
                self._event_row(i, ev.t, ev.q, ev.v_pre, ROW_IMPACT_PRE, False)
                rec.impact(i, ev, cycle)
                if cycle > 0.0:
                    self.controller.end_cycle(np.array([i]), np.array([cycle]))
                self.t_last[i] = ev.t
                self._event_row(i, ev.t, ev.q, v_post, ROW_IMPACT_POST, ev.contact_after)
            elif isinstance(ev, ContactStart):
                rec.contact_start(i, ev.t)
                if ev.landing:
                    self._event_row(i, ev.t, ev.q, ev.v, ROW_LANDING, True)
            elif isinstance(ev, Release):
                rec.contact_end(i, ev.t)
                self._event_row(i, ev.t, ev.q, ev.v, ROW_RELEASE, False)
            elif isinstance(ev, Drift):
                rec.contact_drift(i, ev.drift)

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
            "threads": self.threads,
            "steps": self.steps,
            "event_steps": self.event_steps,
            "event_evaluations": self.stepper.evaluations,
            "forced_contacts": self.stepper.forced,
            "t_final": t_final,
            "wall_time": time.perf_counter() - self.wall,
        }
        return self.recorder.build(meta, t_final, self.fail_time, self.fail_cause)
