"""The run loop on the MuJoCo plant: impactpb's controller, reference and log; MuJoCo's step.

:func:`simulate_mujoco` takes the same arguments as :func:`impactpb.sim.simulate` and returns
the same :class:`~impactpb.sim.Trajectory` (single layout, one robot), so every tool
downstream works unchanged. The controller runs at ``settings.control_rate`` with a
zero-order hold, MuJoCo steps ``settings.substeps`` times per tick (RK4, ``settings.step``).

An impact is the first contact of a contact episode (the first state MuJoCo finds in
contact: the tip sphere touching the shrunk surface, see :mod:`~.geometry`). Its time is
where the tip's signed distance f, interpolated linearly between the two states around its
last sign change, crosses zero; ``q`` and ``q̇⁻`` are the state before that crossing;
``q̇⁺`` is the first state out of contact. At the
impact the controller's cycle ends and the phase restarts (eq. (8)), as on the native plant.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impactpb.control import Controller
from impactpb.errors import ConfigError, SimulationError
from impactpb.mujoco_engine.contact import (
    DEFAULT_CONTACT_TIME,
    MIN_STEPS_PER_CONTACT,
    SOLIMP,
    solref,
)
from impactpb.mujoco_engine.episode import Episode, normal_row
from impactpb.mujoco_engine.mjcf import robot_mjcf
from impactpb.reference import Reference
from impactpb.sim.interrupts import execute_interruptible
from impactpb.sim.loop import ProgressCallback
from impactpb.sim.plant import Plant
from impactpb.sim.recorder import Recorder
from impactpb.sim.run_checks import (
    check_arguments,
    check_initial,
    check_output_shapes,
    log_rows,
)
from impactpb.sim.settings import InitialState, SimSettings
from impactpb.sim.trajectory import Trajectory

__all__ = ["simulate_mujoco"]

FloatArray = NDArray[np.float64]


def simulate_mujoco(
    plant: Plant,
    controller: Controller,
    reference: Reference | None,
    initial: InitialState,
    settings: SimSettings,
    contact_time: float | None = None,
    progress: ProgressCallback | None = None,
) -> Trajectory:
    """Simulate the controlled arm on MuJoCo's soft contact (see the module docstring).

    Args:
        plant: Robot, surface and restitution (the contact rule's e).
        controller: A model-free controller; ``reset(1)`` is called first.
        reference: The reference of eq. (8), or None (only with ZeroTorque).
        initial: Initial state of one robot.
        settings: Run settings (rate, substeps, duration, log_every, max_speed).
        contact_time: Duration of one contact [s] (:func:`~.contact.solref`); None:
            ``DEFAULT_CONTACT_TIME``, or ``MIN_STEPS_PER_CONTACT`` steps if that is longer.
        progress: Optional callback ``progress(t [s], impacts_so_far)`` about every
            ``settings.progress_interval`` of simulated time.

    Returns:
        The trajectory, ``meta["engine"] == "mujoco"``.

    Raises:
        ConfigError: A batch, or a robot or surface MuJoCo cannot represent.
        PenetrationError: The tip starts inside the surface (or on it, moving in).
        SimulationError: A divergence; ``.trajectory`` holds the run up to there.
        SimulationInterrupted: KeyboardInterrupt (or SIGTERM as
            :class:`~impactpb.errors.Terminated`); ``.trajectory`` holds the rows so far.
    """
    import mujoco

    check_arguments(plant, controller, reference, initial, settings)
    if initial.n_robots != 1:
        raise ConfigError("plant.engine", f"the MuJoCo plant runs one robot, got a batch of "
                          f"{initial.n_robots}")
    h = settings.step
    if contact_time is None:
        contact_time = max(DEFAULT_CONTACT_TIME, MIN_STEPS_PER_CONTACT * h)
    try:
        ref = solref(plant.restitution, contact_time, h)
    except ValueError as err:
        raise ConfigError("plant.contact_time", str(err)) from err
    model = mujoco.MjModel.from_xml_string(robot_mjcf(plant.robot, plant.surface, h, ref, SOLIMP))
    engine = {"engine": "mujoco", "contact_time": contact_time, "solref": list(ref),
              "solimp": list(SOLIMP)}
    run = _MujocoRun(plant, controller, reference, initial, settings, model, engine, progress)
    return execute_interruptible(run)


class _MujocoRun:
    """State of one run on MuJoCo."""

    def __init__(self, plant: Plant, controller: Controller, reference: Reference | None,
                 initial: InitialState, settings: SimSettings, model: Any,
                 engine: dict[str, Any], progress: ProgressCallback | None) -> None:
        import mujoco

        self.mujoco, self.model, self.data = mujoco, model, mujoco.MjData(model)
        self.plant, self.controller, self.reference, self.settings = (
            plant, controller, reference, settings)
        self.n = plant.n
        self.data.qpos[:] = np.asarray(initial.q)[0]
        self.data.qvel[:] = np.asarray(initial.v)[0]
        mujoco.mj_forward(model, self.data)
        self._check_initial()
        self.recorder = Recorder(self.n, 1, False, log_rows(initial, settings))
        self.episode = Episode(plant)
        self.tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "tip")
        self.engine = engine  # Trajectory.meta entries of the MuJoCo plant
        self.progress = progress
        self.next_progress = 0.0  # simulated time of the next progress report [s]
        self.t_last = 0.0
        self.cycle = 0.0  # the cycle the open episode's impact ended [s]
        self.steps = 0
        self.wall = time.perf_counter()

    def _check_initial(self) -> None:
        """A tip inside the surface (or on it, moving in) is a PenetrationError."""
        q, v = self.data.qpos.copy(), self.data.qvel.copy()
        fd = float(normal_row(self.plant, q) @ v)
        check_initial(np.array([self.gap(q)]), np.array([fd]), self.settings, False)

    def gap(self, q: FloatArray) -> float:
        """The tip's signed distance f at ``q`` [m]."""
        return float(self.plant.surface.distance(self.plant.robot.tip_position(np.array(q))))

    def execute(self) -> Trajectory:
        st = self.settings
        self.controller.reset(1)
        for k in range(st.n_ticks):
            t = k * st.dt
            t_end = st.duration if k == st.n_ticks - 1 else (k + 1) * st.dt
            if self.progress is not None and (k == 0 or t >= self.next_progress):
                self.progress(t, self.recorder.total_impacts)
                self.next_progress = t + st.progress_interval
            tau = self._control(t, log=k % st.log_every == 0, first=k == 0)
            h = (t_end - t) / st.substeps
            self.model.opt.timestep = h
            for j in range(st.substeps):
                self._step(t + j * h, h, tau)
            self._check_divergence(t_end)
        self._control(st.duration, log=True, first=False)
        if self.progress is not None:
            self.progress(st.duration, self.recorder.total_impacts)
        return self._build(st.duration)

    def _control(self, t: float, log: bool, first: bool) -> FloatArray:
        """The held torque of the tick at ``t`` [s]; logs the tick row."""
        q, v = self.data.qpos.copy()[None], self.data.qvel.copy()[None]
        phase = np.array([t - self.t_last])
        if self.reference is None:
            q_d = v_d = np.full((1, self.n), np.nan)
        else:
            q_d, v_d, _ = self.reference.evaluate(phase)
        tau = np.asarray(self.controller.torque(phase, q, v, q_d, v_d), dtype=np.float64)
        if first:
            check_output_shapes(q_d, v_d, tau, (1, self.n))
        if log:
            self.recorder.row(t, q[0], v[0], tau[0], q_d[0], v_d[0], self.gap(q[0]),
                              float(phase[0]), self.episode.open, self._normal_force())
        return tau[0]

    def _step(self, t0: float, h: float, tau: FloatArray) -> None:
        """One MuJoCo step from ``t0`` [s]; opens or closes a contact episode.

        ``mj_step`` finds the contacts and the tip's position at the state it starts from,
        so the episode is told about that state, ``(t0, q0, q̇0)``.
        """
        data = self.data
        q0, v0 = data.qpos.copy(), data.qvel.copy()
        data.qfrc_applied[:] = tau
        self.mujoco.mj_step(self.model, data)
        self.steps += 1
        f0 = float(self.plant.surface.distance(data.geom_xpos[self.tip]))
        self.episode.track(t0, q0, v0, f0)
        touching = data.ncon > 0
        if touching and not self.episode.open:
            t_e = self.episode.start()
            cycle = t_e - self.t_last
            if cycle > 0.0:
                self.controller.end_cycle(np.array([0]), np.array([cycle]))
            self.t_last, self.cycle = t_e, cycle
            self.recorder.contact_start(0, t_e)
        elif self.episode.open and not touching:
            impact = self.episode.end(q0, v0)
            self.recorder.contact_end(0, t0)
            self.recorder.impact(0, impact, self.cycle)

    def _normal_force(self) -> float:
        """Sum of the contacts' normal forces [N]."""
        force = np.zeros(6)
        total = 0.0
        for i in range(self.data.ncon):
            self.mujoco.mj_contactForce(self.model, self.data, i, force)
            total += float(force[0])
        return total

    def _check_divergence(self, t: float) -> None:
        v = self.data.qvel
        if np.all(np.isfinite(v)) and float(np.abs(v).max()) <= self.settings.max_speed:
            return
        cause = "divergence: the MuJoCo state became NaN/inf or exceeds sim.max_speed"
        raise SimulationError(t, cause, None, self._build(t), diverged=True)

    def _build(self, t_final: float) -> Trajectory:
        meta: dict[str, Any] = {
            "robot": getattr(self.plant.robot, "name", "robot"), "n": self.n, "batch_size": 1,
            "restitution": self.plant.restitution, "surface": self.plant.surface.describe(),
            "controller": type(self.controller).__name__,
            "reference": None if self.reference is None else type(self.reference).__name__,
            "settings": self.settings.as_dict(), "backend": "mujoco (RK4, soft contact)",
            "steps": self.steps, "t_final": t_final,
            "wall_time": time.perf_counter() - self.wall, **self.engine,
        }
        return self.recorder.build(meta, t_final, np.full(1, np.nan), [""])

