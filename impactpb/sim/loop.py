"""The simulation loop: digital control, batched RK4, exact impact events (DESIGN §4).

``simulate(plant, controller, reference, initial, settings)`` integrates the hybrid system

* dynamics (3) between events, RK4 with ``substeps`` steps per control period;
* the controller sampled at ``control_rate`` with a zero-order hold: at every tick
  ``t_k`` it receives the phase ``s = t_k − t_s(i−1)`` (eq. (8)), the measured state and
  ``q_d = q_r(s)``, ``q̇_d = q̇_r(s)``, and its torque is held until the next tick;
* impacts located inside the step to ``event_tol`` and the impact law (6) applied there;
  the controller is told the cycle ended (``end_cycle``) and the phase restarts;
* sustained contact with release (see :mod:`~.hybrid` and :mod:`~.contact`).

Array convention: the state is ``(B, n)``. A single robot (``InitialState`` given as
``(n,)``) runs the lean path: one call of the native back end per step
(:class:`~impactpb.sim.native.NativeRK4`: the RK4 step, the tip gap ``(f, ḟ)`` and the
largest joint speed, in C++; the numpy :class:`~.integrate.SingleRK4` and
:class:`~.kinematics.TipGap` when it is not built, same numbers), the reference's
``evaluate_stacked`` and the controller's ``torque_unchecked``
(:data:`~impactpb.control.base.UNCHECKED_TORQUE`) when they have them, one divergence test
on numbers the step already returned; ``Trajectory.meta["rk4_backend"]`` says which back
end ran. A batch runs the RK4 step, tip gap and Hermite dip test of all robots in one
C++ call (:class:`~impactpb.sim.native.NativeBatchStep`, OpenMP threads over the robots,
each robot bitwise its single step; without the extension one vectorised numpy RK4 step
through ``pin.abaInParallel`` and :class:`~.kinematics.BatchTipGap`), threads adapted at run
time (:class:`~.integrate.ThreadTuner`), the reference's ``evaluate_batch_qv`` when it has
one, and hands only the robots that may have an event in that step to the per-robot hybrid
stepper (no Python loop over the other robots). Both paths use the same arithmetic for a
given robot (the event search re-integrates with the same back end, and the impact law is
:class:`~impactpb.sim.native.NativeImpact` in both), so a batch reproduces single runs to
round-off (bitwise with the native back end and a plane).

Event order in a batch: the robots flagged in a step are handled one after the other in
index order, each over the whole step at its own event times; ``end_cycle`` calls of
different robots are therefore not sorted by time across robots (each robot's own calls
are), which is all a row-independent batched controller needs.

Failures: an initial state with the tip inside the surface raises
:class:`~impactpb.errors.PenetrationError` before any step; a divergence (NaN/inf state, a
joint speed above ``max_speed``) or a failing impact stops that robot and raises
:class:`~impactpb.errors.SimulationError` with the trajectory up to there attached —
immediately for a single run, at the end of the run for a batch (the other robots finish).

Module name: DESIGN §2 lists ``sim/simulate.py``; the loop lives in ``sim/loop.py`` because
a submodule named like the function it defines (``impactpb.sim.simulate``) shadows it
for ``from impactpb.sim import simulate`` under mypy (``no-redef`` in ``impactpb/__init__``).
``simulate`` is imported from :mod:`impactpb.sim` as the interface says.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impactpb.control import Controller, ZeroTorque
from impactpb.control.base import UNCHECKED_TORQUE, torque_function
from impactpb.errors import ConfigError, ImpactPBError, PenetrationError, SimulationError
from impactpb.impact import ImpactResult
from impactpb.reference import PHASE_TOL, Reference
from impactpb.robot import resolve_threads
from impactpb.sim import native
from impactpb.sim.events import hermite_lower_bound, hermite_lower_bound_batch
from impactpb.sim.hybrid import HybridStepper
from impactpb.sim.integrate import RK4, BatchFreeDynamics, SingleRK4, StateBuffer, ThreadTuner
from impactpb.sim.kinematics import BatchTipGap, TipGap
from impactpb.sim.plant import Plant
from impactpb.sim.recorder import Recorder
from impactpb.sim.settings import InitialState, SimSettings
from impactpb.sim.trajectory import (
    ROW_IMPACT_POST,
    ROW_IMPACT_PRE,
    ROW_LANDING,
    ROW_RELEASE,
    ROW_TICK,
    Trajectory,
)

__all__ = ["MAX_LOG_BYTES", "PENETRATION_TOL", "ProgressCallback", "simulate"]

FloatArray = NDArray[np.float64]
ProgressCallback = Callable[[float, int], None]

#: An initial tip this far inside the surface [m] is still accepted as on the surface.
PENETRATION_TOL = 1e-9
#: Largest trajectory log a run may allocate [bytes]; beyond it ``sim.log_every`` must grow.
MAX_LOG_BYTES = 4e9

_FAILURES = (ImpactPBError, ArithmeticError, ValueError, RuntimeError, np.linalg.LinAlgError)


def _read_only(a: FloatArray) -> FloatArray:
    view = a.view()
    view.setflags(write=False)
    return view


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
        ConfigError: Inconsistent arguments (joint counts, missing reference, bad types).
        PenetrationError: A robot starts with its tip inside the surface, or on it and
            moving into it.
        SimulationError: A robot diverged or an impact failed; ``.trajectory`` holds the
            trajectory up to the failure (all robots for a batch).
    """
    run = _Run(plant, controller, reference, initial, settings, progress)
    return run.execute()


def _check_arguments(
    plant: object,
    controller: object,
    reference: object,
    initial: object,
    settings: object,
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
    else:
        if not hasattr(reference, "evaluate"):
            raise ConfigError("reference", f"{type(reference).__name__} has no evaluate(s)")
        ref_n = getattr(reference, "n", n)
        if int(ref_n) != n:
            raise ConfigError(
                "reference", f"the reference is for {ref_n} joints, the robot has {n}"
            )


class _Run:
    """State of one simulation run; the event sink of the hybrid stepper."""

    def __init__(
        self,
        plant: Plant,
        controller: Controller,
        reference: Reference | None,
        initial: InitialState,
        settings: SimSettings,
        progress: ProgressCallback | None,
    ) -> None:
        _check_arguments(plant, controller, reference, initial, settings)
        self.plant = plant
        self.controller = controller
        self.reference = reference
        self.settings = settings
        self.progress = progress
        self.batched = initial.batched
        robot = plant.robot
        self.n = n = int(robot.n)
        self.B = batch = initial.n_robots
        self.single = not self.batched and batch == 1

        # state, double-buffered (B, n); a single run keeps it in two StateBuffers of the
        # fused RK4 and _bufs holds their (1, n) views
        self._sbufs = [StateBuffer(n), StateBuffer(n)]
        if self.single:
            self._sbufs[0].q[:] = initial.q[0]
            self._sbufs[0].v[:] = initial.v[0]
            self._bufs = [(sb.q[None, :], sb.v[None, :]) for sb in self._sbufs]
        else:
            self._bufs = [
                (np.array(initial.q), np.array(initial.v)),
                (np.empty((batch, n)), np.empty((batch, n))),
            ]
        # read-only views of both state buffers for the controller (it must not write them)
        self._ro = [(_read_only(q), _read_only(v)) for q, v in self._bufs]
        self.tau = np.zeros((batch, n))
        self._shape = (batch, n)
        self.t_last = np.zeros(batch)
        self.alive = np.ones(batch, dtype=bool)
        self.fail_time = np.full(batch, np.nan)
        self.fail_cause = [""] * batch
        self.force = np.zeros(batch)
        self._nan = np.full((batch, n), np.nan)

        ticks = settings.n_ticks
        logged = (ticks - 1) // settings.log_every + 1 + 1  # ticks 0, k, 2k, ... + final
        log_bytes = batch * logged * (5 * n + 4) * 8
        if log_bytes > MAX_LOG_BYTES:
            every = math.ceil(settings.log_every * log_bytes / MAX_LOG_BYTES)
            raise ConfigError(
                "sim.log_every",
                f"logging {batch} robots every {settings.log_every} tick(s) for "
                f"{settings.duration:g} s would take {log_bytes / 1e9:.1f} GB (limit "
                f"{MAX_LOG_BYTES / 1e9:.0f} GB); use sim.log_every >= {every}",
            )
        # a batch's log pages are faulted in by as many threads as its dynamics use
        prefault_threads = resolve_threads(batch, settings.threads) if self.batched else 1
        self.recorder = Recorder(n, batch, self.batched, logged, prefault_threads)
        self.stepper = HybridStepper(plant, settings, batch, self)
        self.gap_single = TipGap(robot, plant.surface)

        # initial signed distances; a tip inside is a PenetrationError before any step
        self.f = np.empty(batch)
        self.fd = np.empty(batch)
        q0, v0 = self._bufs[0]
        for b in range(batch):
            self.f[b], self.fd[b] = self.gap_single(q0[b], v0[b])
        for b in range(batch):
            f, fd = float(self.f[b]), float(self.fd[b])
            who = f"robot {b}" if self.batched else "the robot"
            if not f >= -PENETRATION_TOL:
                raise PenetrationError(
                    f"initial state: {who} has its tip inside the surface, signed distance "
                    f"f = {f:.6g} m < 0 (tolerance {PENETRATION_TOL:g} m)"
                )
            if f <= settings.arm_height:
                if fd < 0.0:
                    raise PenetrationError(
                        f"initial state: {who} starts on the surface (f = {f:.3g} m) moving "
                        f"into it (ḟ = {fd:.6g} m/s); start outside or with ḟ >= 0"
                    )
                self.stepper.armed[b] = False

        self.free_single = SingleRK4(robot)
        # the native back end (C++ RK4 + tip gap, bitwise the numpy step and TipGap) for the
        # single robot's free flight; the hybrid stepper uses the same one for events
        # (one native stepper, shared with the hybrid stepper: the same object, created once)
        self.native: native.NativeRK4 | None = self.stepper.native
        self.rk4_backend = native.backend()
        self._torque = torque_function(controller)
        # our controllers' lean torque (shapes guaranteed here, so no output check either)
        self._trusted = getattr(self._torque, "__name__", "") == UNCHECKED_TORQUE
        self._stacked = getattr(reference, "evaluate_stacked", None)
        self._batch_qv = getattr(reference, "evaluate_batch_qv", None)
        self._vmax: float | None = None  # max |q̇| of the end of the latest native step
        self._phase1 = np.zeros(1)
        self._all_alive = True
        self._vabs = np.empty((batch, n))
        self._phase1_ro = _read_only(self._phase1)
        self.free_batch: RK4 | None = None
        self.gap_batch: BatchTipGap | None = None
        # a batch: the native step of all robots with their gaps and dip tests in one C++
        # call (bitwise each robot's single step), else the numpy RK4 on abaInParallel
        self.native_batch: native.NativeBatchStep | None = None
        self._tuner: ThreadTuner | None = None
        self._vmax_batch: float | None = None  # max |q̇| after the latest native batch step
        if not self.single:
            if self.native is not None:
                nb = native.NativeBatchStep(
                    robot, plant.surface, batch, settings.threads, settings.dip_margin
                )
                self.native_batch = nb
                self._threads, self._tuner = nb.threads, nb.tuner
            else:
                dynamics = BatchFreeDynamics(robot, batch, settings.threads)
                self._threads, self._tuner = dynamics.threads, dynamics.tuner
                self.free_batch = RK4((batch, n), dynamics)
                self.gap_batch = BatchTipGap(robot, plant.surface, batch)
        self._f0 = float(self.f[0])
        self._fd0 = float(self.fd[0])
        self._tau0 = self.tau[0]
        self.f_next = np.empty(batch)
        self.fd_next = np.empty(batch)
        self.steps = 0
        self.event_steps = 0
        self._wall = time.perf_counter()

    # ------------------------------------------------------------------------ event sink

    def _desired(self, i: int, s: float) -> tuple[FloatArray, FloatArray]:
        if self.reference is None:
            return self._nan[0], self._nan[0]
        q_d, v_d, _ = self.reference.evaluate(np.array([s]))
        return np.asarray(q_d)[0], np.asarray(v_d)[0]

    def _event_row(
        self, i: int, t: float, q: FloatArray, v: FloatArray, phase: float, kind: int
    ) -> None:
        if not self.single:
            return
        q_d, v_d = self._desired(i, phase)
        f, _ = self.gap_single(q, v)
        contact = bool(self.stepper.in_contact[i])
        force = self.stepper.contact.force(q, v, self.tau[i]) if contact else 0.0
        self.recorder.row(t, q, v, self.tau[i], q_d, v_d, f, phase, contact, force, kind)

    def impact(
        self,
        robot: int,
        t: float,
        q: FloatArray,
        v_pre: FloatArray,
        result: ImpactResult,
        contact_after: bool,
    ) -> None:
        """Record an impact, end the controller's cycle and restart the phase (eq. (8))."""
        cycle = t - float(self.t_last[robot])
        if self.single:
            f, _ = self.gap_single(q, v_pre)
            q_d, v_d = self._desired(robot, cycle)
            in_contact = bool(self.stepper.in_contact[robot])
            self.recorder.row(
                t, q, v_pre, self.tau[robot], q_d, v_d, f, cycle, in_contact, 0.0,
                ROW_IMPACT_PRE,
            )
        self.recorder.impact(
            robot,
            t,
            q,
            v_pre,
            np.asarray(result.v_post),
            float(result.ke_pre),
            float(result.ke_post),
            float(result.impulse),
            -float(result.normal_speed_pre),
            float(result.normal_speed_post),
            cycle,
        )
        if cycle > 0.0:
            self.controller.end_cycle(np.array([robot]), np.array([cycle]))
        self.t_last[robot] = t
        if self.single:
            q_d, v_d = self._desired(robot, 0.0)
            v_post = np.asarray(result.v_post)
            f, _ = self.gap_single(q, v_post)
            force = self.stepper.contact.force(q, v_post, self.tau[robot]) if contact_after else 0.0
            self.recorder.row(
                t, q, v_post, self.tau[robot], q_d, v_d, f, 0.0, contact_after, force,
                ROW_IMPACT_POST,
            )

    def contact_start(
        self, robot: int, t: float, q: FloatArray, v: FloatArray, landing: bool
    ) -> None:
        """Open a contact interval (a landing also gets a log row)."""
        self.recorder.contact_start(robot, t)
        if landing:
            self._event_row(robot, t, q, v, t - float(self.t_last[robot]), ROW_LANDING)

    def contact_end(self, robot: int, t: float, q: FloatArray, v: FloatArray) -> None:
        """Close the contact interval at a release."""
        self.recorder.contact_end(robot, t)
        self._event_row(robot, t, q, v, t - float(self.t_last[robot]), ROW_RELEASE)

    def contact_drift(self, robot: int, drift: float) -> None:
        """Track the projection drift."""
        self.recorder.contact_drift(robot, drift)

    # ------------------------------------------------------------------------ the loop

    def _fail(self, i: int, t: float, cause: str) -> None:
        self.alive[i] = False
        self._all_alive = False
        self.fail_time[i] = t
        self.fail_cause[i] = cause
        for q, v in self._bufs:
            q[i] = np.nan
            v[i] = np.nan
        self.f[i] = np.nan
        self.fd[i] = np.nan
        if self.single:
            self._f0 = self._fd0 = math.nan
            raise SimulationError(t, cause, None, self._build(t, self._wall))

    def _control(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Controller at tick ``t``: phases, desired motion, held torque."""
        q, v = self._ro[0]
        phase = t - self.t_last
        if self.reference is None:
            q_d, v_d = self._nan, self._nan
        elif self._batch_qv is not None and not self.single and phase.min() >= -PHASE_TOL:
            q_d, v_d = self._batch_qv(phase)  # CubicImpactReference's lean path, same bits
        else:
            q_d, v_d, _ = self.reference.evaluate(phase)
            if q_d.shape != self._shape or v_d.shape != self._shape:
                raise ConfigError(
                    "reference",
                    f"evaluate returned shapes {np.shape(q_d)}, {np.shape(v_d)} for {self.B} "
                    f"phases, expected {self._shape}",
                )
        tau = self._torque(phase, q, v, q_d, v_d)
        if not self._trusted and np.shape(tau) != self._shape:
            raise ConfigError(
                "controller", f"torque returned shape {np.shape(tau)}, expected {self._shape}"
            )
        self.tau[:] = tau
        contact = self.stepper.in_contact
        if self.single:
            self.force[0] = self._contact_force(0, t, q[0], v[0]) if contact[0] else 0.0
            return phase, q_d, v_d
        if not self.alive.all():
            self.tau[~self.alive] = np.nan
        self.force[:] = 0.0
        if contact.any():
            for i in np.flatnonzero(contact & self.alive):
                self.force[i] = self._contact_force(int(i), t, q[i], v[i])
        return phase, q_d, v_d

    def _contact_force(self, i: int, t: float, q: FloatArray, v: FloatArray) -> float:
        """Contact force under the new torque; a tensile one releases the contact now."""
        lam = self.stepper.contact.force(q, v, self.tau[i])
        if lam > 0.0:
            return lam
        self.stepper.release(i, t, q, v)
        return 0.0

    def _log_tick(
        self, t: float, phase: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> None:
        q, v = self._bufs[0]
        contact = self.stepper.in_contact
        if self.single:
            self.recorder.row_single(
                t, self._sbufs[0].x, self._tau0, np.concatenate((q_d[0], v_d[0])), self._f0,
                float(phase[0]), bool(contact[0]), float(self.force[0]),
            )
        else:
            alive = self.alive
            if not alive.all():  # rows of a failed robot are NaN
                dead = ~alive
                q_d, v_d, phase = np.array(q_d), np.array(v_d), np.array(phase)
                q_d[dead] = v_d[dead] = np.nan
                phase[dead] = np.nan
            self.recorder.row(
                t, q, v, self.tau, q_d, v_d, self.f, phase, contact, self.force, ROW_TICK
            )

    def _control_single(self, t: float) -> tuple[float, FloatArray]:
        """:meth:`_control` of a single run: phase, ``[q_d | q̇_d]`` (2n,), held torque.

        The lean path: a float phase, the reference's ``evaluate_stacked`` when it has one
        (:class:`~impactpb.reference.CubicImpactReference`), the controller's
        ``torque_unchecked`` (:data:`~impactpb.control.base.UNCHECKED_TORQUE`).
        """
        phase = t - float(self.t_last[0])
        ph = self._phase1
        ph[0] = phase
        n = self.n
        q, v = self._ro[0]
        stacked = self._stacked
        if self.reference is None:
            desired = self._nan[0].repeat(2)
            q_d = v_d = self._nan
        elif stacked is not None and phase >= -PHASE_TOL:
            desired = stacked(phase)
            q_d = desired[None, :n]
            v_d = desired[None, n : 2 * n]
        else:
            q_d, v_d = self._control(t)[1:]  # the generic path (and its checks)
            return phase, np.concatenate((q_d[0], v_d[0]))
        tau = self._torque(self._phase1_ro, q, v, q_d, v_d)
        if not self._trusted and np.shape(tau) != self._shape:
            raise ConfigError(
                "controller", f"torque returned shape {np.shape(tau)}, expected {self._shape}"
            )
        self.tau[:] = tau
        if self.stepper.in_contact[0]:
            self.force[0] = self._contact_force(0, t, q[0], v[0])
        else:
            self.force[0] = 0.0
        return phase, desired

    def _substep_native(self, t0: float, h: float) -> None:
        """:meth:`_substep_single` with the native step and tip gap (one extension call)."""
        sbufs = self._sbufs
        b0, b1 = sbufs
        nat = self.native
        assert nat is not None
        raw = nat.raw
        z0, a0, z1 = self._addr[0]
        f1, fd1, vmax = raw.step_gap(raw.stepper, z0, self._tau_address, h, z1, a0,
                                     raw.tip_address)
        if nat.plane is None:
            f1, fd1 = nat.surface_gap()
        st = self.stepper
        if (
            st.in_contact[0]
            or not st.armed[0]
            or hermite_lower_bound(self._f0, self._fd0, f1, fd1, h) <= self.settings.dip_margin
        ):
            self.event_steps += 1
            vmax = None
            try:
                f1, fd1 = st.advance(0, t0, h, b0.q, b0.v, self._tau0, b1.q, b1.v,
                                     (self._f0, self._fd0, f1, fd1))
            except _FAILURES as err:
                self._fail(0, t0, f"{type(err).__name__}: {err}")
        self._vmax = vmax
        self._f0 = f1
        self._fd0 = fd1
        sbufs.reverse()
        self._bufs.reverse()
        self._ro.reverse()
        self._addr.reverse()

    def _substep_single(self, t0: float, h: float) -> None:
        sbufs = self._sbufs
        b0, b1 = sbufs
        tau = self._tau0
        self.free_single.step(b0, tau, h, b1)
        f1, fd1 = self.gap_single(b1.q, b1.v)
        st = self.stepper
        if (
            st.in_contact[0]
            or not st.armed[0]
            or hermite_lower_bound(self._f0, self._fd0, f1, fd1, h) <= self.settings.dip_margin
        ):
            self.event_steps += 1
            try:
                f1, fd1 = st.advance(0, t0, h, b0.q, b0.v, tau, b1.q, b1.v)
            except _FAILURES as err:
                self._fail(0, t0, f"{type(err).__name__}: {err}")
        self._f0 = f1
        self._fd0 = fd1
        sbufs.reverse()
        self._bufs.reverse()
        self._ro.reverse()

    def _substep_batch(self, t0: float, h: float) -> None:
        (q, v), (q1, v1) = self._bufs
        tau = self.tau
        st = self.stepper
        f_next, fd_next = self.f_next, self.fd_next
        nb = self.native_batch
        vmax: float | None = None
        if nb is not None:
            _, vmax = nb.step(q, v, tau, h, q1, v1, self.f, self.fd, f_next, fd_next)
            need = nb.need
        else:
            assert self.free_batch is not None and self.gap_batch is not None
            self.free_batch.step(q, v, tau, h, q1, v1)
            f1, fd1 = self.gap_batch(q1, v1)
            need = hermite_lower_bound_batch(self.f, self.fd, f1, fd1, h) <= (
                self.settings.dip_margin
            )
            f_next[:] = f1
            fd_next[:] = fd1
        need |= st.in_contact
        need |= ~st.armed
        need &= self.alive
        f0, fd0 = self.f, self.fd
        # on a plane the native batch's gaps are TipGap's numbers (bitwise): hand them over;
        # otherwise the event search evaluates them as a single run does
        exact_gaps = nb is not None and nb.plane is not None
        for i in np.flatnonzero(need):
            self.event_steps += 1
            gaps = None if not exact_gaps else (
                float(f0[i]), float(fd0[i]), float(f_next[i]), float(fd_next[i])
            )
            try:
                f_next[i], fd_next[i] = st.advance(
                    int(i), t0, h, q[i], v[i], tau[i], q1[i], v1[i], gaps
                )
            except _FAILURES as err:
                self._fail(int(i), t0, f"{type(err).__name__}: {err}")
                continue
            if vmax is not None:
                # the event replaced this robot's end state: fold its speeds into the bound
                # (the free step's own values stay in it: still an upper bound)
                vi = float(np.max(np.abs(v1[i])))
                if vmax == vmax and not vi <= vmax:  # a NaN on either side stays NaN
                    vmax = vi
        self._vmax_batch = vmax
        self.f, self.f_next = f_next, self.f
        self.fd, self.fd_next = fd_next, self.fd
        self._bufs.reverse()
        self._ro.reverse()

    def _check_divergence(self, t: float) -> None:
        q, v = self._bufs[0]
        limit = self.settings.max_speed
        if self.single:
            # |q̇|_inf <= |q̇|_2; a NaN/inf position shows in f (kinematics propagate it)
            vv = self._sbufs[0].v
            f = self._f0
            vmax = self._vmax  # the native step's max |q̇| (None after an event step)
            if vmax is not None:
                if vmax <= limit and f - f == 0.0:
                    return
            elif float(vv @ vv) <= limit * limit and f - f == 0.0:
                return
            if float(np.max(np.abs(vv))) <= limit and np.all(np.isfinite(self._sbufs[0].x)):
                return
            bad = [0]
        else:
            if self._all_alive:
                # one cheap test for the whole batch: max |q̇| (NaN propagates through max)
                # and the sum of f (a NaN/inf position shows in f, kinematics propagate it);
                # after a native step its bound on max |q̇| (NaN-sticky) serves
                vmax = self._vmax_batch
                if vmax is None:
                    vmax = float(np.max(np.abs(v, out=self._vabs)))
                fsum = float(np.sum(self.f))
                if vmax <= limit and fsum - fsum == 0.0:
                    return
            ok = np.abs(v).max(axis=1) <= limit
            ok &= np.isfinite(q).all(axis=1)
            bad_mask = ~ok & self.alive
            if not bad_mask.any():
                return
            bad = [int(i) for i in np.flatnonzero(bad_mask)]
        for i in bad:
            if not np.all(np.isfinite(q[i])) or not np.all(np.isfinite(v[i])):
                cause = "the state became NaN/inf (divergence)"
            else:
                j = int(np.argmax(np.abs(v[i])))
                cause = (
                    f"divergence: joint {j} speed |q̇| = {abs(float(v[i, j])):.6g} rad/s "
                    f"exceeds sim.max_speed = {limit:g} rad/s"
                )
            self._fail(i, t, cause)

    def _build(self, t_final: float, wall_start: float) -> Trajectory:
        robot = self.plant.robot
        meta: dict[str, Any] = {
            "robot": getattr(robot, "name", "robot"),
            "n": self.n,
            "batch_size": self.B,
            "restitution": self.plant.restitution,
            "surface": self.plant.surface.describe(),
            "controller": type(self.controller).__name__,
            "reference": None if self.reference is None else type(self.reference).__name__,
            "settings": self.settings.as_dict(),
            "rk4_backend": self.rk4_backend if self.single else (
                "native (batched, OpenMP)" if self.native_batch is not None
                else "numpy (batched abaInParallel)"
            ),
            "threads": None if self.single else self._threads,
            "threads_calls": None if self._tuner is None
            else {str(k): v for k, v in self._tuner.calls.items()},
            "steps": self.steps,
            "event_steps": self.event_steps,
            "event_evaluations": self.stepper.evaluations,
            "forced_contacts": self.stepper.forced,
            "t_final": t_final,
            "wall_time": time.perf_counter() - wall_start,
        }
        return self.recorder.build(meta, t_final, self.fail_time, self.fail_cause)

    def _fast_ticks(self, ticks: int) -> None:
        """The tick loop of :meth:`_execute_single` with its common case inlined.

        Used with the native back end, one substep, a reference with ``evaluate_stacked``
        and a controller with ``torque_unchecked``: the calls of :meth:`_control_single`,
        the log row and :meth:`_substep_native` in the same order, with the same numbers,
        written out in one loop body (Python call overhead is a good part of a 10 µs tick).
        """
        st = self.settings
        dt = st.dt
        duration = st.duration
        log_every = st.log_every
        limit = st.max_speed
        margin = st.dip_margin
        progress = self.progress
        next_progress = 0.0
        last = ticks - 1
        n = self.n
        n2 = 2 * n
        nat = self.native
        assert nat is not None and self._stacked is not None
        raw = nat.raw
        step_gap, cap, tip_address = raw.step_gap, raw.stepper, raw.tip_address
        plane = nat.plane
        tau_address = self._tau_address
        stacked = self._stacked
        torque = self._torque
        ph, ph_ro = self._phase1, self._phase1_ro
        # the desired motion lives in one (1, 3n) buffer; the controller gets read-only
        # (1, n) views of it (like the state), the log its [q_d | q̇_d] part
        buf = np.zeros((1, 3 * n))
        buf_row, buf_log = buf[0], buf[0, :n2]
        q_d_view, v_d_view = _read_only(buf[:, :n]), _read_only(buf[:, n:n2])
        t_last = self.t_last
        sbufs, bufs, ro, addr = self._sbufs, self._bufs, self._ro, self._addr
        tau_buf, tau0 = self.tau, self._tau0
        stepper = self.stepper
        contact, armed = stepper.in_contact, stepper.armed
        force = self.force
        rec = self.recorder
        row = rec.row_single
        check = self._check_divergence
        control = self._control_single
        for k in range(ticks):
            t = k * dt
            h = (duration if k == last else (k + 1) * dt) - t
            # ---- control (_control_single)
            phase = t - float(t_last[0])
            if phase >= -PHASE_TOL:
                ph[0] = phase
                stacked(phase, buf_row)
                desired = buf_log
                q, v = ro[0]
                torque(ph_ro, q, v, q_d_view, v_d_view, tau_buf)
                if contact[0]:
                    force[0] = self._contact_force(0, t, q[0], v[0])
                else:
                    force[0] = 0.0
            else:
                phase, desired = control(t)
            if k % log_every == 0:
                row(t, sbufs[0].x, tau0, desired, self._f0, phase, bool(contact[0]),
                    float(force[0]))
            if k == 0:
                check(0.0)  # an initial state beyond max_speed fails at once
            if progress is not None and t >= next_progress:
                progress(t, rec.total_impacts)
                next_progress += st.progress_interval
            # ---- one substep (_substep_native)
            z0, a0, z1 = addr[0]
            f1, fd1, vmax = step_gap(cap, z0, tau_address, h, z1, a0, tip_address)
            if plane is None:
                f1, fd1 = nat.surface_gap()
            if (
                contact[0]
                or not armed[0]
                or hermite_lower_bound(self._f0, self._fd0, f1, fd1, h) <= margin
            ):
                self.event_steps += 1
                vmax = None
                b0, b1 = sbufs
                try:
                    f1, fd1 = stepper.advance(0, t, h, b0.q, b0.v, tau0, b1.q, b1.v,
                                              (self._f0, self._fd0, f1, fd1))
                except _FAILURES as err:
                    self._fail(0, t, f"{type(err).__name__}: {err}")
            self._vmax = vmax
            self._f0 = f1
            self._fd0 = fd1
            sbufs.reverse()
            bufs.reverse()
            ro.reverse()
            addr.reverse()
            self.steps += 1
            if vmax is None or not (vmax <= limit and f1 - f1 == 0.0):
                check(t + h)

    def _execute_single(self) -> Trajectory:
        """:meth:`execute` for a single robot: the same sequence of calls, inlined."""
        st = self.settings
        wall = self._wall = time.perf_counter()
        self.controller.reset(self.B)
        nat = self.native
        if nat is not None:
            self._tau_address = int(self.tau.ctypes.data)
            self._addr = [
                (nat.address(a)[1], nat.address(a)[2], nat.address(b)[1])
                for a, b in (self._sbufs, self._sbufs[::-1])
            ]
        dt = st.dt
        ticks = st.n_ticks
        substeps = st.substeps
        log_every = st.log_every
        substep = self._substep_single if nat is None else self._substep_native
        control = self._control_single
        check = self._check_divergence
        rec = self.recorder
        contact = self.stepper.in_contact
        force = self.force
        limit = st.max_speed
        next_progress = 0.0
        progress = self.progress
        duration = st.duration
        last = ticks - 1
        t = 0.0
        if (
            nat is not None
            and substeps == 1
            and self._stacked is not None
            and self._trusted
            and self.reference is not None
        ):
            self._fast_ticks(ticks)
            t = duration
            ticks = 0  # done: skip the general loop below
        for k in range(ticks):
            t = k * dt
            t_end = duration if k == last else (k + 1) * dt
            phase, desired = control(t)
            if k % log_every == 0:
                rec.row_single(t, self._sbufs[0].x, self._tau0, desired, self._f0, phase,
                               bool(contact[0]), float(force[0]))
            if k == 0:
                check(0.0)  # an initial state beyond max_speed fails at once
            if progress is not None and t >= next_progress:
                progress(t, rec.total_impacts)
                next_progress += st.progress_interval
            if substeps == 1:
                substep(t, t_end - t)
            else:
                h = (t_end - t) / substeps
                for j in range(substeps):
                    substep(t + j * h, h)
            self.steps += substeps
            vmax = self._vmax
            f = self._f0
            if vmax is None or not (vmax <= limit and f - f == 0.0):
                check(t_end)
        t = duration
        phase, desired = control(t)
        rec.row_single(t, self._sbufs[0].x, self._tau0, desired, self._f0, phase,
                       bool(contact[0]), float(force[0]))
        if progress is not None:
            progress(t, rec.total_impacts)
        return self._build(t, wall)

    def execute(self) -> Trajectory:
        if self.single:
            return self._execute_single()
        st = self.settings
        wall = self._wall = time.perf_counter()
        self.controller.reset(self.B)
        dt = st.dt
        ticks = st.n_ticks
        substeps = st.substeps
        log_every = st.log_every
        substep = self._substep_single if self.single else self._substep_batch
        next_progress = 0.0
        progress = self.progress
        t = 0.0
        for k in range(ticks):
            t = k * dt
            t_end = st.duration if k == ticks - 1 else (k + 1) * dt
            phase, q_d, v_d = self._control(t)
            if k % log_every == 0:
                self._log_tick(t, phase, q_d, v_d)
            if k == 0:
                self._check_divergence(0.0)  # an initial state beyond max_speed fails at once
            if progress is not None and t >= next_progress:
                progress(t, self.recorder.total_impacts)
                next_progress += st.progress_interval
            h = (t_end - t) / substeps
            for j in range(substeps):
                substep(t + j * h, h)
            self.steps += substeps
            self._check_divergence(t_end)
        t = st.duration
        phase, q_d, v_d = self._control(t)
        self._log_tick(t, phase, q_d, v_d)
        if progress is not None:
            progress(t, self.recorder.total_impacts)
        traj = self._build(t, wall)
        failed = np.flatnonzero(~self.alive)
        if failed.size:
            i = int(failed[np.argmin(self.fail_time[failed])])
            raise SimulationError(
                float(self.fail_time[i]),
                f"{self.fail_cause[i]}" + (
                    f" ({failed.size} of {self.B} robots failed)" if failed.size > 1 else ""
                ),
                i,
                traj,
            )
        return traj
