"""Energy balance of passive runs (eq. (7)): conserved with e = 1, lost at every impact with
e < 1, and the normal speed ratio is exactly e.

Oracles: ``Robot.kinetic_energy`` / ``Robot.potential_energy`` (Pinocchio's energy
functions) evaluated on the logged states, independent of the integrator.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from impactpb.control import ZeroTorque
from impactpb.robot import Robot
from impactpb.sim import InitialState, Plant, SimSettings, Trajectory, simulate
from impactpb.sim.trajectory import ROW_IMPACT_POST, ROW_IMPACT_PRE
from impactpb.surfaces import Inverted, Plane, Sphere, Surface

Q0 = np.array([0.2, 1.2])
V0 = np.array([2.0, -3.0])


@pytest.fixture(scope="module")
def planar_arm(robots_dir: Path) -> Robot:
    """The paper's 2-link arm with no gravity and no damping."""
    return Robot.from_urdf(
        robots_dir / "uemura_2link.urdf", tip_frame="tip", gravity=(0, 0, 0), damping=(0, 0)
    )


def _run(
    robot: Robot,
    surface: Surface,
    e: float,
    duration: float,
    q0: np.ndarray = Q0,
    v0: np.ndarray = V0,
) -> Trajectory:
    return simulate(
        Plant(robot, surface, e),
        ZeroTorque(robot.n),
        None,
        InitialState(q0, v0),
        SimSettings(duration=duration),
    )


def test_elastic_billiard_conserves_energy_over_50_impacts(planar_arm: Robot) -> None:
    """e = 1, τ = 0, no gravity, no damping: the tip bounces inside a 8 cm spherical shell."""
    shell = Inverted(Sphere(planar_arm.tip_position(Q0), 0.08))
    traj = _run(planar_arm, shell, 1.0, 8.0)
    assert traj.n_impacts >= 50
    ke = np.asarray(planar_arm.kinetic_energy(traj.q, traj.v))
    drift = float(np.max(np.abs(ke - ke[0])) / ke[0])
    assert drift <= 1e-6, drift
    np.testing.assert_allclose(traj.impact_ke_post, traj.impact_ke_pre, rtol=1e-12)
    np.testing.assert_allclose(traj.impact_speed_post, traj.impact_speed_pre, rtol=1e-12)
    assert traj.sdf.min() >= -1e-9


def test_elastic_wall_with_gravity_conserves_total_energy(paper_robot: Robot) -> None:
    """e = 1 against the paper's wall x = −0.2 under gravity: KE + PE is conserved."""
    wall = Plane((-0.2, 0.0, 0.0), (1.0, 0.0, 0.0))
    traj = _run(paper_robot, wall, 1.0, 5.0, q0=np.array([-1.0, -0.5]), v0=np.array([-3.0, 0.0]))
    assert traj.n_impacts >= 3
    energy = paper_robot.kinetic_energy(traj.q, traj.v) + paper_robot.potential_energy(traj.q)
    scale = float(np.max(paper_robot.kinetic_energy(traj.q, traj.v)))
    assert float(np.ptp(energy)) / scale <= 1e-6
    assert traj.sdf.min() >= -1e-9


def test_restitution_half_loses_energy_at_every_impact(planar_arm: Robot) -> None:
    shell = Inverted(Sphere(planar_arm.tip_position(Q0), 0.08))
    traj = _run(planar_arm, shell, 0.5, 1.0)
    assert traj.n_impacts >= 4
    ratio = traj.impact_speed_post / traj.impact_speed_pre
    np.testing.assert_allclose(ratio, 0.5, rtol=1e-12)
    assert np.all(traj.impact_ke_post < traj.impact_ke_pre)
    # the logged pre/post rows carry the same energies, measured independently
    pre = traj.kind == ROW_IMPACT_PRE
    post = traj.kind == ROW_IMPACT_POST
    np.testing.assert_allclose(
        planar_arm.kinetic_energy(traj.q[pre], traj.v[pre]), traj.impact_ke_pre, rtol=1e-12
    )
    np.testing.assert_allclose(
        planar_arm.kinetic_energy(traj.q[post], traj.v[post]), traj.impact_ke_post, rtol=1e-12
    )
    # the energy is constant between impacts and drops at each one; the last impact is
    # below contact_speed and the contact that follows removes the residual normal speed
    # (a plastic projection), after which frictionless sliding keeps the energy again
    assert traj.impact_speed_post[-1] < 1e-3 and traj.contact_start.size == 1
    ke = np.asarray(planar_arm.kinetic_energy(traj.q, traj.v))
    segments = np.split(np.arange(traj.t.size), np.flatnonzero(post))
    levels = []
    for seg in segments:
        rows = seg[(traj.kind[seg] != ROW_IMPACT_PRE) & (traj.kind[seg] != ROW_IMPACT_POST)]
        if rows.size > 1:
            assert np.ptp(ke[rows]) / ke[rows].mean() < 1e-6
            levels.append(ke[rows].mean())
    assert len(levels) >= 5  # (bounces closer than a tick have a single row)
    assert np.all(np.diff(levels) < 0.0)


@pytest.mark.parametrize(
    ("arm_name", "q0"),
    [
        ("ur5", [0.0, -1.0, 1.0, 0.0, 0.5, 0.0]),
        ("panda", [0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.7]),
    ],
)
def test_3d_arms_dropping_on_a_table_only_lose_energy_at_impacts(
    request: pytest.FixtureRequest, arm_name: str, q0: list[float]
) -> None:
    """UR5 / Panda fall under gravity onto a table 5 cm below the tool (e = 0.5, τ = 0)."""
    shipped: Robot = request.getfixturevalue(arm_name)
    # the Panda's URDF has joint damping: remove it, this test is about the impacts
    robot = Robot.from_example_robot_data(
        arm_name, tip_frame=shipped.tip_frame, gravity=shipped.gravity,
        damping=np.zeros(shipped.n),
    )
    q = np.array(q0)
    table = Plane((0.0, 0.0, float(robot.tip_position(q)[2]) - 0.05), (0.0, 0.0, 1.0))
    traj = _run(robot, table, 0.5, 1.0, q0=q, v0=np.zeros(robot.n))
    assert traj.n_impacts >= 5
    assert traj.sdf.min() >= -1e-9
    assert np.abs(traj.sdf[traj.in_contact]).max(initial=0.0) <= 1e-8
    ticks = traj.kind == 0
    energy = np.asarray(robot.kinetic_energy(traj.q, traj.v)) + np.asarray(
        robot.potential_energy(traj.q)
    )
    scale = float(np.max(np.asarray(robot.kinetic_energy(traj.q, traj.v))))
    # never gains energy (frictionless contact, passive wall)
    assert np.diff(energy[ticks]).max() <= 1e-7 * scale
    # and loses it only at impacts (and when a contact removes the residual normal speed)
    marks = np.concatenate([traj.impact_t, traj.contact_start, traj.contact_end, [traj.t[-1]]])
    segment = np.searchsorted(np.sort(marks), traj.t[ticks], side="right")
    for k in np.unique(segment):
        e_seg = energy[ticks][segment == k]
        if e_seg.size > 2:
            assert np.ptp(e_seg[1:]) <= 1e-6 * scale
    assert np.all(traj.impact_ke_post < traj.impact_ke_pre)


def test_damping_dissipates_exactly_the_viscous_power(robots_dir: Path) -> None:
    """E(t) + ∫ q̇ᵀ D q̇ dt = E(0) for the damped 2-link arm swinging freely (D of eq. (3))."""
    robot = Robot.from_urdf(
        robots_dir / "uemura_2link.urdf", tip_frame="tip", gravity=(0, -9.81, 0),
        damping=(0.3, 0.1),
    )
    far = Plane((-5.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    traj = _run(robot, far, 0.5, 2.0, q0=np.array([-0.5, 0.8]), v0=np.array([1.0, -2.0]))
    energy = np.asarray(robot.kinetic_energy(traj.q, traj.v)) + np.asarray(
        robot.potential_energy(traj.q)
    )
    power = np.einsum("ti,i,ti->t", traj.v, robot.damping, traj.v)
    steps = 0.5 * (power[1:] + power[:-1]) * np.diff(traj.t)  # trapezoidal rule
    dissipated = np.concatenate([[0.0], np.cumsum(steps)])
    assert dissipated[-1] > 0.5  # a substantial loss...
    np.testing.assert_allclose(energy + dissipated, energy[0], atol=1e-5 * dissipated[-1])


def test_an_arm_with_stiff_urdf_damping_runs_stably() -> None:
    """xArm7 as its URDF says (damping 2 N·m·s/rad on a 1.4e-4 kg·m² wrist, h·d/M ≈ 14 at
    1 kHz, where explicit RK4 on −D q̇ diverges in one step): passive, 5 s, energy never rises.
    """
    import pinocchio as pin

    arm = Robot.from_example_robot_data("xarm7")
    assert arm.damping[-1] == pytest.approx(2.0)
    far = Plane((0.0, 0.0, -10.0), (0.0, 0.0, 1.0))  # never reached
    q0 = np.array([0.5, 0.4, -0.3, 1.2, 0.2, 1.0, 0.1])
    traj = simulate(Plant(arm, far, 0.5), ZeroTorque(arm.n), None,
                    InitialState(q0, np.zeros(arm.n)), SimSettings(duration=5.0))
    assert traj.failure is None and np.all(np.isfinite(traj.q))
    model, data = arm.model, arm.model.createData()
    energy = np.array([
        pin.computeKineticEnergy(model, data, q, v) + pin.computePotentialEnergy(model, data, q)
        for q, v in zip(traj.q, traj.v, strict=True)
    ])
    rises = np.diff(energy)
    assert rises.max() <= 1e-9 * np.abs(energy).max()
    assert energy[-1] < energy[0] - 1.0  # it did move and dissipate [J]


def test_stiff_urdf_damping_in_sustained_contact_is_stable() -> None:
    """xArm7 (URDF damping) falls onto a plane with e = 0 and rests on it: the constrained
    dynamics, RK4 in substeps for its stiff damping, stays finite and dissipative."""
    import pinocchio as pin

    arm = Robot.from_example_robot_data("xarm7")
    q0 = np.array([0.5, 0.4, -0.3, 1.2, 0.2, 1.0, 0.1])
    far = Plane((0.0, 0.0, -10.0), (0.0, 0.0, 1.0))
    free = simulate(Plant(arm, far, 0.0), ZeroTorque(arm.n), None,
                    InitialState(q0, np.zeros(arm.n)), SimSettings(duration=0.3))
    x0, x1 = arm.tip_position(q0), arm.tip_position(free.q[-1])
    move = (x1 - x0) / np.linalg.norm(x1 - x0)
    plane = Plane(x0 + 0.3 * (x1 - x0), -move)  # crossed on the way, free side at the start
    traj = simulate(Plant(arm, plane, 0.0), ZeroTorque(arm.n), None,
                    InitialState(q0, np.zeros(arm.n)), SimSettings(duration=2.0))
    assert traj.failure is None and np.all(np.isfinite(traj.q))
    assert traj.n_impacts >= 1 and traj.contact_start.size >= 1
    assert traj.in_contact.sum() > 100  # it rested on the plane
    assert traj.sdf.min() > -1e-9
    model, data = arm.model, arm.model.createData()
    energy = np.array([
        pin.computeKineticEnergy(model, data, q, v) + pin.computePotentialEnergy(model, data, q)
        for q, v in zip(traj.q, traj.v, strict=True)
    ])
    assert np.diff(energy).max() <= 1e-6 * np.abs(energy).max()
