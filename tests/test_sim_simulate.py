"""simulate(): settings and argument validation, digital control semantics, failures,
passive runs, progress reporting."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

from impactpb.control import PassivityPD, ZeroTorque
from impactpb.errors import ConfigError, PenetrationError, SimulationError
from impactpb.robot import Robot
from impactpb.sim import InitialState, Plant, SimSettings, Trajectory, simulate
from impactpb.sim.trajectory import ROW_TICK
from impactpb.surfaces import Plane

WALL = Plane((-0.2, 0.0, 0.0), (1.0, 0.0, 0.0))
G = 9.81
FloatArray = NDArray[np.float64]


@pytest.fixture(scope="module")
def arm(robots_dir: Path) -> Robot:
    return Robot.from_urdf(
        robots_dir / "uemura_2link.urdf", tip_frame="tip", gravity=(0, 0, 0), damping=(0, 0)
    )


class _Recording:
    """A controller implementing the protocol that records every call (test double)."""

    def __init__(self, n: int, tau: float = 0.0) -> None:
        self.n = n
        self.tau = tau
        self.calls: list[tuple[float, np.ndarray]] = []
        self.cycles: list[tuple[list[int], list[float]]] = []
        self.resets: list[int] = []

    def reset(self, batch_size: int) -> None:
        self.resets.append(batch_size)

    def torque(
        self, s: FloatArray, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> FloatArray:
        assert not q.flags.writeable and not v.flags.writeable  # the live state, read-only
        self.calls.append((float(s[0]), np.array(q)))
        return np.full(q.shape, self.tau)

    def end_cycle(self, robots: NDArray[np.integer[Any]], cycle_time: FloatArray) -> None:
        self.cycles.append((list(robots), list(cycle_time)))


class _Hold:
    """A constant reference (n joints)."""

    def __init__(self, q: np.ndarray) -> None:
        self.n, self.period, self.overrun, self.q = q.shape[0], 1.0, 0.3, q

    def evaluate(self, s: float | ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        if np.ndim(s) == 0:
            return self.q.copy(), np.zeros(self.n), np.zeros(self.n)
        b = np.shape(s)[0]
        return np.tile(self.q, (b, 1)), np.zeros((b, self.n)), np.zeros((b, self.n))


# ------------------------------------------------------------------------------ settings


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"duration": 0.0}, "sim.duration"),
        ({"duration": math.nan}, "sim.duration"),
        ({"duration": "1"}, "sim.duration"),
        ({"duration": 1.0, "control_rate": 0.0}, "sim.control_rate"),
        ({"duration": 1.0, "substeps": 0}, "sim.substeps"),
        ({"duration": 1.0, "substeps": 1.5}, "sim.substeps"),
        ({"duration": 1.0, "threads": 0}, "sim.threads"),
        ({"duration": 1.0, "contact_speed": -1.0}, "sim.contact_speed"),
        ({"duration": 1.0, "max_speed": 0.0}, "sim.max_speed"),
        ({"duration": 1.0, "event_tol": 1e-6}, "sim.event_tol"),
        ({"duration": 1.0, "log_every": 0}, "sim.log_every"),
        ({"duration": 1.0, "chatter_limit": 0}, "sim.chatter_limit"),
        ({"duration": 1.0, "arm_height": 1e-9}, "sim.arm_height"),
    ],
)
def test_settings_are_validated(kwargs: dict[str, Any], field: str) -> None:
    with pytest.raises(ConfigError) as info:
        SimSettings(**kwargs)
    assert info.value.field == field


def test_settings_derived_values() -> None:
    s = SimSettings(duration=1.25, control_rate=200.0, substeps=4)
    assert s.dt == pytest.approx(5e-3) and s.step == pytest.approx(1.25e-3)
    assert s.n_ticks == 250
    assert SimSettings(duration=1.2501, control_rate=200.0).n_ticks == 251
    assert s.as_dict()["substeps"] == 4


def test_initial_state_validation_and_errors_helper() -> None:
    with pytest.raises(ConfigError, match="initial.v"):
        InitialState([0.0, 1.0], [0.0])
    with pytest.raises(ConfigError, match="initial.q"):
        InitialState([0.0, math.inf], [0.0, 0.0])
    state = InitialState([0.1, 0.2], [0.3, 0.4])
    assert not state.batched and state.q.shape == (1, 2) and not state.q.flags.writeable
    ref = _Hold(np.array([1.0, -2.0]))
    built = InitialState.from_errors(ref, [0.1, 0.2], [[0.3, 0.4], [0.5, 0.6]])
    assert built.batched and built.n_robots == 2
    np.testing.assert_allclose(built.q, [[1.1, -1.8], [1.1, -1.8]])
    np.testing.assert_allclose(built.v, [[0.3, 0.4], [0.5, 0.6]])
    with pytest.raises(ConfigError, match="initial.dq"):
        InitialState.from_errors(ref, [0.1, 0.2, 0.3], [0.0, 0.0])


# ------------------------------------------------------------------------------ arguments


def test_initial_state_inside_the_surface_is_a_penetration_error(arm: Robot) -> None:
    plant = Plant(arm, WALL, 0.5)
    inside = np.array([2.5, 0.1])  # tip at x < -0.2
    f = float(WALL.distance(arm.tip_position(inside)))
    assert f < 0
    with pytest.raises(PenetrationError, match=r"inside the surface.*f = -0\.2") as info:
        simulate(plant, ZeroTorque(2), None, InitialState(inside, [0, 0]),
                 SimSettings(duration=1.0))
    assert f"{f:.6g}" in str(info.value)
    with pytest.raises(PenetrationError, match="robot 1"):
        simulate(plant, ZeroTorque(2), None,
                 InitialState(np.array([[0.0, 0.5], inside]), np.zeros((2, 2))),
                 SimSettings(duration=1.0))


def test_start_on_the_surface_moving_into_it_is_a_penetration_error(arm: Robot) -> None:
    q = arm.inverse_kinematics(np.array([-0.2, -0.3, 0.0]), np.array([-1.4, -1.9]))
    jac = arm.tip_jacobian(q)
    v_in = np.linalg.solve(jac[:2], [-0.5, 0.0])  # tip velocity −x: into the wall
    plant = Plant(arm, WALL, 0.5)
    with pytest.raises(PenetrationError, match="moving into it"):
        simulate(plant, ZeroTorque(2), None, InitialState(q, v_in), SimSettings(duration=0.1))
    # leaving it is fine: the robot starts unarmed and flies off
    traj = simulate(plant, ZeroTorque(2), None, InitialState(q, -v_in), SimSettings(duration=0.1))
    assert traj.n_impacts == 0 and traj.sdf[-1] > 0.04


def test_inconsistent_arguments_are_config_errors(arm: Robot) -> None:
    plant = Plant(arm, WALL, 0.5)
    state = InitialState([0.0, 0.5], [0.0, 0.0])
    settings = SimSettings(duration=0.01)
    with pytest.raises(ConfigError, match="reference"):
        simulate(plant, PassivityPD([1.0, 1.0], [1.0, 1.0]), None, state, settings)
    with pytest.raises(ConfigError, match="controller"):
        simulate(plant, ZeroTorque(3), None, state, settings)
    with pytest.raises(ConfigError, match="initial.q"):
        simulate(plant, ZeroTorque(2), None, InitialState([0.0], [0.0]), settings)
    with pytest.raises(ConfigError, match="sim"):
        simulate(plant, ZeroTorque(2), None, state, {"duration": 1.0})  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="impact.restitution"):
        Plant(arm, WALL, 1.5)
    # a batch log that would not fit in memory asks for log_every up front
    many = InitialState(np.tile([0.0, 0.5], (4096, 1)), np.zeros((4096, 2)))
    with pytest.raises(ConfigError, match=r"45\.9 GB.*log_every >= 12"):
        simulate(plant, ZeroTorque(2), None, many, SimSettings(duration=100.0))


# ------------------------------------------------------------------------------ control


def test_controller_is_sampled_once_per_tick_with_zero_order_hold(arm: Robot) -> None:
    ctrl = _Recording(2, tau=0.3)
    traj = simulate(
        Plant(arm, WALL, 0.5), ctrl, _Hold(np.array([0.0, 0.5])),
        InitialState([0.0, 0.5], [0.0, 0.0]), SimSettings(duration=0.05, substeps=3),
    )
    assert ctrl.resets == [1]
    times = [s for s, _ in ctrl.calls]  # no impact: phase == time
    np.testing.assert_allclose(times, np.arange(51) * 1e-3, atol=1e-15)
    # the torque is held: with q̈ = τ R⁻¹ piecewise constant, the log rows match the calls
    np.testing.assert_array_equal(traj.tau, 0.3)
    np.testing.assert_array_equal(np.array([q for _, q in ctrl.calls])[:, 0, :], traj.q)


def test_end_cycle_and_phase_follow_the_impacts(arm: Robot) -> None:
    ctrl = _Recording(2)
    traj = simulate(
        Plant(arm, WALL, 0.8), ctrl, _Hold(np.array([0.0, 0.5])),
        InitialState([0.0, 0.5], [8.0, -6.0]), SimSettings(duration=1.5),
    )
    assert traj.n_impacts >= 2
    assert [r for r, _ in ctrl.cycles] == [[0]] * traj.n_impacts
    np.testing.assert_allclose([c[0] for _, c in ctrl.cycles], traj.cycle_times, rtol=1e-15)
    ticks = traj.kind == ROW_TICK
    last = np.concatenate([[0.0], traj.impact_t])
    expected = traj.t[ticks] - last[np.searchsorted(traj.impact_t, traj.t[ticks], "right")]
    np.testing.assert_allclose(traj.phase[ticks], expected, atol=1e-15)
    # the controller saw those phases
    np.testing.assert_allclose([s for s, _ in ctrl.calls], traj.phase[ticks], atol=1e-15)


def test_duration_not_a_multiple_of_the_control_period(arm: Robot) -> None:
    traj = simulate(
        Plant(arm, WALL, 0.5), ZeroTorque(2), None,
        InitialState([0.0, 0.5], [1.0, 0.0]), SimSettings(duration=0.0123),
    )
    assert traj.t[-1] == 0.0123 and traj.t[-2] == pytest.approx(0.012)
    assert traj.meta["steps"] == 13


# ------------------------------------------------------------------------------ passive


def test_passive_pendulum_oscillates_with_the_analytic_period(pendulum: Robot) -> None:
    """Small oscillations of the uniform rod: ω² = 3 g / (2 l), far from any surface."""
    far = Plane((0.0, -5.0, 0.0), (0.0, 1.0, 0.0))
    amplitude = 0.01
    traj = simulate(
        Plant(pendulum, far, 1.0), ZeroTorque(1), None,
        InitialState([-math.pi / 2 + amplitude], [0.0]), SimSettings(duration=3.0),
    )
    assert traj.n_impacts == 0 and np.isnan(traj.q_d).all()
    v = traj.v[:, 0]
    idx = np.flatnonzero((v[:-1] < 0) & (v[1:] >= 0))  # velocity zero crossings, upward
    t_cross = traj.t[idx] - v[idx] * (traj.t[idx + 1] - traj.t[idx]) / (v[idx + 1] - v[idx])
    period = float(np.mean(np.diff(t_cross)))
    expected = 2 * math.pi / math.sqrt(3 * G / (2 * 0.5)) * (1 + amplitude**2 / 16)
    assert period == pytest.approx(expected, rel=1e-5)
    energy = pendulum.kinetic_energy(traj.q, traj.v) + pendulum.potential_energy(traj.q)
    assert np.ptp(energy) < 1e-12


# ------------------------------------------------------------------------------ failures


class _NegativeDamping:
    """τ = +k q̇: pumps energy in until the run diverges."""

    def __init__(self, n: int, k: float) -> None:
        self.n, self.k = n, k

    def reset(self, batch_size: int) -> None:
        pass

    def torque(
        self, s: FloatArray, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> FloatArray:
        return self.k * np.asarray(v)

    def end_cycle(self, robots: NDArray[np.integer[Any]], cycle_time: FloatArray) -> None:
        pass


def test_divergence_raises_with_the_partial_trajectory(arm: Robot) -> None:
    far = Plane((-5.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    with pytest.raises(SimulationError) as info:
        simulate(
            Plant(arm, far, 0.5), _NegativeDamping(2, 0.05), _Hold(np.zeros(2)),
            InitialState([0.0, 0.5], [1.0, 0.0]), SimSettings(duration=10.0, max_speed=100.0),
        )
    err = info.value
    assert err.robot is None and "max_speed" in err.cause and 0.0 < err.time < 10.0
    assert f"{err.time:.6f}" in str(err)
    traj = err.trajectory
    assert isinstance(traj, Trajectory)
    assert traj.failure == err.cause and float(traj.fail_time) == err.time
    assert traj.t[-1] <= err.time and traj.t.size > 100
    assert np.isfinite(traj.q).all()
    speed = np.abs(traj.v).max(axis=1)
    assert speed[-1] <= 100.0 and speed.max() > 50.0
    # the message names the fastest joint by its name in the model, not by its index
    fastest = arm.joint_names[int(np.argmax(np.abs(traj.v[-1])))]
    assert f"divergence: joint '{fastest}' speed" in err.cause


def test_initial_speed_beyond_the_bound_fails_at_once(arm: Robot) -> None:
    with pytest.raises(SimulationError, match="max_speed") as info:
        simulate(Plant(arm, WALL, 0.5), ZeroTorque(2), None,
                 InitialState([0.0, 0.5], [0.0, 2e3]), SimSettings(duration=1.0))
    assert info.value.time == 0.0
    traj = info.value.trajectory
    assert isinstance(traj, Trajectory) and traj.t.tolist() == [0.0]
    np.testing.assert_array_equal(traj.v[0], [0.0, 2e3])


def test_progress_callback(arm: Robot) -> None:
    seen: list[tuple[float, int]] = []
    traj = simulate(
        Plant(arm, WALL, 0.5), ZeroTorque(2), None, InitialState([0.0, 0.5], [8.0, -6.0]),
        SimSettings(duration=1.0), progress=lambda t, k: seen.append((t, k)),
    )
    times = np.array([t for t, _ in seen])
    counts = [k for _, k in seen]
    assert 10 <= len(seen) <= 12 and times[-1] == 1.0
    np.testing.assert_allclose(np.diff(times[:-1]), 0.1, atol=1.5e-3)
    assert counts == sorted(counts) and counts[-1] == traj.n_impacts
