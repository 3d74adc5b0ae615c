"""Sustained contact (impactpb.sim.contact and its use by simulate).

Oracles: statics of a rod resting on a floor (λ = m g / 2, whatever the angle), the dynamics
(3) with the contact force assembled from ``Robot.mass_matrix`` / ``bias_forces``, the
drift of ``ImpactLaw.normal_drift``, a finite difference of f along the constrained motion,
the e = 0 impact law for the velocity projection, energy conservation of frictionless
sliding, and closed-loop runs (rest, lift-off, chattering) with the expected outcomes.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

from impactpb.control import PassivityPD, ZeroTorque
from impactpb.impact import ImpactLaw
from impactpb.robot import Robot
from impactpb.sim import InitialState, Plant, SimSettings, Trajectory, simulate
from impactpb.sim.contact import ContactDynamics
from impactpb.sim.trajectory import ROW_RELEASE
from impactpb.surfaces import Inverted, Plane, Sphere

G = 9.81
FloatArray = NDArray[np.float64]
ROD_MASS = 1.0  # robots/pendulum_1link.urdf
ROD_LENGTH = 0.5


@pytest.fixture(scope="module")
def planar_arm(robots_dir: Path) -> Robot:
    """The paper's 2-link arm in the horizontal plane (no gravity)."""
    return Robot.from_urdf(
        robots_dir / "uemura_2link.urdf", tip_frame="tip", gravity=(0, 0, 0), damping=(0, 0)
    )


# ------------------------------------------------------------------------------ statics


@pytest.mark.parametrize("angle", [-0.3, -math.pi / 4, -1.2])
def test_contact_force_of_a_rod_resting_on_a_floor(pendulum: Robot, angle: float) -> None:
    """Torque balance about the hinge: m g (l/2) cos q = λ l cos q, so λ = m g / 2 > 0."""
    floor = Plane((0.0, ROD_LENGTH * math.sin(angle), 0.0), (0.0, 1.0, 0.0))
    contact = ContactDynamics(pendulum, floor)
    q, v = np.array([angle]), np.zeros(1)
    a, lam = contact.solve(q, v, np.zeros(1))
    assert lam == pytest.approx(ROD_MASS * G / 2.0, rel=1e-12)
    assert a[0] == pytest.approx(0.0, abs=1e-12)
    # a torque lifting the rod harder than gravity pulls turns the force tensile (λ < 0)
    lift = 1.5 * ROD_MASS * G * (ROD_LENGTH / 2) * math.cos(angle)
    assert contact.force(q, v, np.array([lift])) < 0.0


# ------------------------------------------------------------------------------ dynamics


def test_constrained_dynamics_on_a_curved_surface(paper_robot: Robot) -> None:
    sphere = Sphere((-0.1, -0.55, 0.0), 0.2)
    law = ImpactLaw(paper_robot, sphere, 0.0)
    contact = ContactDynamics(paper_robot, sphere)
    rng = np.random.default_rng(6)
    for _ in range(4):
        q = rng.uniform(-2, 2, 2)
        v = rng.uniform(-2, 2, 2)
        tau = rng.uniform(-3, 3, 2)
        f, jn, fdot, gamma = contact.constraint(q, v)
        assert gamma == pytest.approx(float(law.normal_drift(q, v)), abs=1e-12)
        np.testing.assert_allclose(jn, law.normal_jacobian(q), atol=1e-14)
        assert fdot == pytest.approx(float(jn @ v), abs=1e-14)
        a, lam = contact.solve(q, v, tau)
        # eq. (3) with the contact force: M a + C q̇ + g = τ + Jnᵀ λ
        lhs = paper_robot.mass_matrix(q) @ a + paper_robot.bias_forces(q, v)
        np.testing.assert_allclose(lhs, tau + jn * lam, atol=1e-10)
        # the normal acceleration vanishes: d²f/dt² along q(t) = q + v t + a t²/2
        dt = 1e-4

        def f_at(t: float) -> float:
            return contact.constraint(q + v * t + 0.5 * a * t * t, v)[0]

        fdd = (f_at(dt) - 2.0 * f_at(0.0) + f_at(-dt)) / dt**2
        assert abs(fdd) < 1e-5


def test_projection_onto_the_constraint(paper_robot: Robot) -> None:
    sphere = Sphere((-0.1, -0.55, 0.0), 0.2)
    contact = ContactDynamics(paper_robot, sphere)
    # a configuration with the tip near (not on) the sphere
    q_on = paper_robot.inverse_kinematics(np.array([-0.1, -0.35, 0.0]), np.array([-1.4, -0.5]))
    q = q_on + np.array([2e-4, -1e-4])
    jn = contact.constraint(q, np.zeros(2))[1]
    v = -jn / np.linalg.norm(jn) * 0.3 + np.array([0.1, 0.2])  # approaching
    v_expected_before = v.copy()
    drift = contact.project(q, v)
    assert drift > 1e-6
    f, jn, fdot, _ = contact.constraint(q, v)
    assert abs(f) <= 1e-14
    assert abs(fdot) <= 1e-14
    # the velocity projection is the plastic (e = 0) impact at the projected configuration
    law = ImpactLaw(paper_robot, sphere, 0.0)
    expected = law.apply(q, v_expected_before).v_post
    np.testing.assert_allclose(v, expected, atol=1e-12)


# ------------------------------------------------------------------------------ runs


class _HoldThenRetract:
    """q_r(s) = q_in for s ≤ 2 s, a smoothstep to q_out on [2, 2.5] s, then q_out."""

    def __init__(self, q_in: np.ndarray, q_out: np.ndarray) -> None:
        self.n = q_in.shape[0]
        self.period = 2.0
        self.overrun = 0.5
        self.q_in, self.q_out = q_in, q_out

    def evaluate(self, s: float | ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        u = np.clip((s - 2.0) / 0.5, 0.0, 1.0)[:, None]
        blend = u * u * (3.0 - 2.0 * u)
        dblend = 6.0 * u * (1.0 - u) / 0.5
        ddblend = (6.0 - 12.0 * u) / 0.25 * ((u > 0) & (u < 1))
        dq = self.q_out - self.q_in
        return self.q_in + blend * dq, dblend * dq, ddblend * dq


def test_pd_pushing_into_the_wall_rests_then_lifts_off(planar_arm: Robot) -> None:
    wall = Plane((-0.2, 0.0, 0.0), (1.0, 0.0, 0.0))
    seed = np.array([-1.4, -1.9])
    q_in = planar_arm.inverse_kinematics(np.array([-0.23, -0.3, 0.0]), seed)
    q_out = planar_arm.inverse_kinematics(np.array([-0.15, -0.3, 0.0]), seed)
    reference = _HoldThenRetract(q_in, q_out)
    plant = Plant(planar_arm, wall, 0.0)
    traj = simulate(
        plant,
        PassivityPD(kv=[10.0, 4.0], kp=[60.0, 20.0]),
        reference,
        InitialState(q_out, np.zeros(2)),
        SimSettings(duration=4.0),
    )
    assert traj.failure is None
    # The plastic impact zeroes the normal speed, but the torque held since the last tick
    # (zero-order hold) still brakes the approach and pulls the tip off: it leaves with
    # ḟ = 0 and lands again within a few ms, slowly, and stays (the phase restarts at
    # every impact, eq. (8)).
    t1 = float(traj.impact_t[0])
    t_last = float(traj.impact_t[-1])
    assert traj.impact_speed_pre[0] > 0.1
    assert t_last - t1 < 0.05
    np.testing.assert_allclose(traj.impact_speed_post, 0.0, atol=1e-12)
    assert np.all(traj.impact_speed_pre[1:] < 1e-2)
    assert float(traj.contact_start[-1]) == t_last
    assert bool(traj.contact_released[-1])
    t_release = float(traj.contact_end[-1])
    assert t_last + 2.0 < t_release < t_last + 2.5  # lifts off while the reference retracts

    touching = traj.in_contact
    assert touching.sum() > 1900
    assert np.abs(traj.sdf[touching]).max() <= 1e-8
    assert traj.contact_max_gap.max() <= 1e-8
    assert np.all(traj.force[touching] > 0.0)
    assert np.all(traj.force[~touching] == 0.0)

    # at rest on the surface before the reference moves
    resting = touching & (traj.t > t_last + 1.7) & (traj.t < t_last + 2.0)
    assert np.abs(traj.v[resting]).max() < 1e-3
    assert np.ptp(traj.force[resting]) < 1e-2 * traj.force[resting].mean()

    # The release is where the force turns tensile: either inside a control period (λ
    # crosses 0 continuously, located to event_tol) or at a tick, where the new held torque
    # makes it jump below 0. In both cases λ under the torque held before is >= 0 and λ
    # under the torque held after is <= 0 (to the location tolerance).
    row = int(np.flatnonzero(traj.kind == ROW_RELEASE)[-1])
    contact = ContactDynamics(planar_arm, wall)
    scale = 1e-6 * traj.force[resting].mean()
    lam_before = contact.force(traj.q[row], traj.v[row], traj.tau[row - 1])
    lam_after = contact.force(traj.q[row], traj.v[row], traj.tau[row])
    assert lam_before >= -scale
    assert lam_after <= scale

    # after the release it flies off towards q_out, never back
    after = traj.t > t_release
    assert traj.sdf[after].min() > 0.0
    assert traj.sdf[-1] == pytest.approx(0.05, abs=5e-3)


def test_frictionless_sliding_inside_a_sphere_conserves_energy(planar_arm: Robot) -> None:
    """e = 0, τ = 0, no gravity: after the plastic impact the tip slides along the shell."""
    q0 = np.array([0.2, 1.2])
    shell = Inverted(Sphere(planar_arm.tip_position(q0), 0.08))
    traj = simulate(
        Plant(planar_arm, shell, 0.0),
        ZeroTorque(2),
        None,
        InitialState(q0, np.array([2.0, -3.0])),
        SimSettings(duration=1.0),
    )
    assert traj.n_impacts == 1
    assert traj.contact_start.size == 1 and not bool(traj.contact_released[0])
    sliding = traj.in_contact
    assert sliding.sum() > 500
    ke = np.asarray(planar_arm.kinetic_energy(traj.q[sliding], traj.v[sliding]))
    assert np.ptp(ke) / ke.mean() < 1e-6
    assert float(traj.impact_ke_post[0]) == pytest.approx(float(ke[0]), rel=1e-9)
    assert np.abs(traj.sdf[sliding]).max() <= 1e-8
    assert np.all(traj.force[sliding] > 0.0)  # the shell pushes the tip inwards


def _drop(pendulum: Robot, restitution: float, **settings: Any) -> Trajectory:
    floor = Plane((0.0, -0.3, 0.0), (0.0, 1.0, 0.0))
    return simulate(
        Plant(pendulum, floor, restitution),
        ZeroTorque(1),
        None,
        InitialState([0.0], [0.0]),
        SimSettings(duration=4.0, **settings),
    )


def test_bouncing_rod_chatters_into_contact_and_rests(pendulum: Robot) -> None:
    """e = 0.8 on a floor under gravity: a geometric bounce sequence, then rest (λ = m g/2)."""
    traj = _drop(pendulum, 0.8)
    assert traj.failure is None
    k = traj.n_impacts
    assert 10 < k < 40
    ratio = traj.impact_speed_post / traj.impact_speed_pre
    np.testing.assert_allclose(ratio, 0.8, rtol=1e-12)
    # flight times shrink by e per bounce (exact in the limit of small bounces)
    cycles = traj.cycle_times[1:]
    np.testing.assert_allclose(cycles[-5:] / traj.cycle_times[-6:-1], 0.8, rtol=2e-3)
    assert traj.impact_speed_post[-1] < 1e-3  # the last bounce is below contact_speed
    assert traj.contact_start.size == 1 and not bool(traj.contact_released[0])
    rest = traj.t > traj.contact_start[0] + 0.5
    assert np.abs(traj.v[rest]).max() < 1e-9
    assert np.abs(traj.sdf[traj.in_contact]).max() <= 1e-8
    np.testing.assert_allclose(traj.force[rest], ROD_MASS * G / 2.0, rtol=1e-9)
    assert traj.q[-1, 0] == pytest.approx(-math.asin(0.3 / ROD_LENGTH), abs=1e-9)
    assert traj.sdf.min() >= -1e-9


def test_zeno_sequence_terminates_by_the_chatter_limit(pendulum: Robot) -> None:
    """contact_speed = 0: nothing but the chatter limit stops the infinite bounce sequence."""
    traj = _drop(pendulum, 0.7, contact_speed=0.0, chatter_limit=8)
    assert traj.failure is None
    assert traj.meta["forced_contacts"] >= 1
    assert traj.contact_start.size >= 1
    assert bool(traj.in_contact[-1])
    assert abs(traj.v[-1, 0]) < 1e-6
    assert traj.force[-1] == pytest.approx(ROD_MASS * G / 2.0, rel=1e-6)
    assert traj.sdf.min() >= -1e-9


def test_smooth_release_is_located_where_the_force_vanishes(planar_arm: Robot) -> None:
    """τ = 0, no gravity: the tip slides along the wall until the wall would have to pull."""
    wall = Plane((-0.2, 0.0, 0.0), (1.0, 0.0, 0.0))
    traj = simulate(
        Plant(planar_arm, wall, 0.0),
        ZeroTorque(2),
        None,
        InitialState([0.0, 2.0], [4.0, 0.0]),
        SimSettings(duration=1.5),
    )
    assert traj.n_impacts == 1
    assert traj.contact_start.size == 1 and bool(traj.contact_released[0])
    t_release = float(traj.contact_end[0])
    assert not np.isclose(t_release * 1000.0, round(t_release * 1000.0), atol=1e-6)  # mid-tick
    row = int(np.flatnonzero(traj.kind == ROW_RELEASE)[0])
    assert traj.t[row] == t_release
    contact = ContactDynamics(planar_arm, wall)
    peak = traj.force[traj.in_contact].max()
    lam = contact.force(traj.q[row], traj.v[row], np.zeros(2))
    assert abs(lam) <= 1e-9 * peak
    # frictionless sliding and a force-free release conserve the post-impact energy
    after = traj.t >= traj.impact_t[0]
    ke = np.asarray(planar_arm.kinetic_energy(traj.q[after][1:], traj.v[after][1:]))
    assert np.ptp(ke) / ke.mean() < 1e-6
    assert traj.sdf[traj.t > t_release + 0.01].min() > 0.0
