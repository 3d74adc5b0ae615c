"""Tests of impactpb.robot (Robot): its model, dynamics (3), energy and tip kinematics.

Oracles: the closed-form dynamics of the paper's 2-link arm (Section V) and of a uniform-rod
pendulum, central finite differences, M⁻¹(τ − D q̇ − b) against ABA, energy balance of a
passive RK4 integration, and the per-sample Pinocchio calls for the batched paths.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from paper_arm import (
    G0,
    I1,
    I2,
    L1,
    L2,
    LG1,
    LG2,
    M1,
    M2,
    paper_coriolis,
    paper_gravity,
    paper_mass_matrix,
    paper_tip,
    random_configs,
)

from impactpb.errors import InputError
from impactpb.robot import Robot

ROBOTS = Path(__file__).resolve().parent.parent / "robots"


# ---------------------------------------------------------------------------------------------
# The paper's arm against its closed form
# ---------------------------------------------------------------------------------------------


def test_paper_urdf_parameters(paper_robot: Robot) -> None:
    model = paper_robot.model
    assert paper_robot.n == paper_robot.nq == paper_robot.nv == 2
    assert paper_robot.joint_names == ("joint1", "joint2")
    for joint_id, mass, com, izz in ((1, M1, LG1, I1), (2, M2, LG2, I2)):
        inertia = model.inertias[joint_id]
        assert inertia.mass == pytest.approx(mass, abs=1e-15)
        np.testing.assert_allclose(inertia.lever, [com, 0.0, 0.0], atol=1e-15)
        assert inertia.inertia[2, 2] == pytest.approx(izz, abs=1e-15)
    np.testing.assert_allclose(paper_robot.model.gravity.linear, [0.0, -G0, 0.0])
    assert paper_robot.visual_model is not None
    assert paper_robot.visual_model.ngeoms == 6  # base box, 2 × (cylinder + sphere), tip


def test_paper_mass_matrix_matches_closed_form(paper_robot: Robot) -> None:
    configs = random_configs(paper_robot, 25, seed=1)
    errors = [np.abs(paper_robot.mass_matrix(q) - paper_mass_matrix(q)).max() for q in configs]
    assert max(errors) < 1e-12
    m = paper_robot.mass_matrix(configs[0])
    assert np.array_equal(m, m.T)


def test_paper_tip_position_matches_paper(paper_robot: Robot) -> None:
    for q in random_configs(paper_robot, 20, seed=2):
        np.testing.assert_allclose(paper_robot.tip_position(q), paper_tip(q), rtol=0, atol=1e-14)


def test_paper_gravity_and_coriolis_match_closed_form(paper_robot: Robot) -> None:
    rng = np.random.default_rng(3)
    for q in random_configs(paper_robot, 20, seed=3):
        v = rng.normal(scale=3.0, size=2)
        np.testing.assert_allclose(paper_robot.gravity_torque(q), paper_gravity(q), atol=1e-12)
        np.testing.assert_allclose(
            paper_robot.bias_forces(q, v), paper_gravity(q) + paper_coriolis(q, v), atol=1e-12
        )


def test_paper_energies_match_closed_form(paper_robot: Robot) -> None:
    rng = np.random.default_rng(4)
    for q in random_configs(paper_robot, 10, seed=4):
        v = rng.normal(size=2)
        pe = G0 * (M1 * LG1 * np.sin(q[0]) + M2 * (L1 * np.sin(q[0]) + LG2 * np.sin(q[0] + q[1])))
        assert paper_robot.potential_energy(q) == pytest.approx(pe, abs=1e-12)
        ke = 0.5 * v @ paper_mass_matrix(q) @ v
        assert paper_robot.kinetic_energy(q, v) == pytest.approx(ke, abs=1e-12)


def test_paper_jacobian_and_manipulability_closed_form(paper_robot: Robot) -> None:
    for q in random_configs(paper_robot, 10, seed=5):
        s1, c1 = np.sin(q[0]), np.cos(q[0])
        s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
        expected = np.array(
            [[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12], [0.0, 0.0]]
        )
        np.testing.assert_allclose(paper_robot.tip_jacobian(q), expected, atol=1e-14)
        # the product of singular values of a planar 2-link Jacobian is |det| = l1 l2 |sin q2|
        assert paper_robot.manipulability(q) == pytest.approx(L1 * L2 * abs(np.sin(q[1])))
    assert paper_robot.min_singular_value(np.array([0.4, 0.0])) < 1e-12
    assert paper_robot.min_singular_value(np.array([0.4, np.pi / 2])) > 0.05


def test_pendulum_closed_form(pendulum: Robot) -> None:
    for q in (-1.0, 0.0, 0.3, 2.0):
        qa = np.array([q])
        np.testing.assert_allclose(pendulum.mass_matrix(qa), [[1.0 / 12.0]], atol=1e-15)
        np.testing.assert_allclose(
            pendulum.tip_position(qa), [0.5 * np.cos(q), 0.5 * np.sin(q), 0.0], atol=1e-15
        )
        np.testing.assert_allclose(pendulum.gravity_torque(qa), [G0 * 0.25 * np.cos(q)], atol=1e-14)
        # J q'' = -m g (l/2) cos q for a passive pendulum
        np.testing.assert_allclose(
            pendulum.forward_dynamics(qa, [0.0], [0.0]), [-12.0 * G0 * 0.25 * np.cos(q)], rtol=1e-13
        )


# ---------------------------------------------------------------------------------------------
# General identities on several arms
# ---------------------------------------------------------------------------------------------


@pytest.fixture(params=["paper_robot", "ur5", "panda"])
def arm(request: pytest.FixtureRequest) -> Robot:
    robot: Robot = request.getfixturevalue(request.param)
    return robot


def test_jacobian_matches_finite_differences(arm: Robot) -> None:
    h = 1e-6
    for q in random_configs(arm, 5, seed=6):
        jac = arm.tip_jacobian(q)
        fd = np.empty_like(jac)
        for j in range(arm.n):
            dq = np.zeros(arm.n)
            dq[j] = h
            fd[:, j] = (arm.tip_position(q + dq) - arm.tip_position(q - dq)) / (2 * h)
        np.testing.assert_allclose(jac, fd, atol=1e-8)


def test_tip_velocity_is_jacobian_times_v(arm: Robot) -> None:
    rng = np.random.default_rng(7)
    for q in random_configs(arm, 5, seed=7):
        v = rng.normal(size=arm.n)
        np.testing.assert_allclose(arm.tip_velocity(q, v), arm.tip_jacobian(q) @ v, atol=1e-13)


def test_forward_dynamics_with_damping(test_data_dir: Path) -> None:
    damping = (0.4, 0.25, 0.1)
    robot = Robot.from_urdf(
        test_data_dir / "three_link_arm.urdf", "tool", gravity=(0.1, -0.2, -9.81), damping=damping
    )
    np.testing.assert_array_equal(robot.damping, damping)
    rng = np.random.default_rng(8)
    for q in random_configs(robot, 10, seed=8):
        v, tau, a = rng.normal(size=(3, robot.n))
        # ABA against the independent M⁻¹ (τ − D q̇ − b)
        expected = np.linalg.solve(
            robot.mass_matrix(q), tau - np.asarray(damping) * v - robot.bias_forces(q, v)
        )
        np.testing.assert_allclose(robot.forward_dynamics(q, v, tau), expected, atol=1e-10)
        # forward ∘ inverse = identity, both including D q̇
        np.testing.assert_allclose(
            robot.forward_dynamics(q, v, robot.inverse_dynamics(q, v, a)), a, atol=1e-10
        )
        np.testing.assert_allclose(
            robot.inverse_dynamics(q, v, robot.forward_dynamics(q, v, tau)), tau, atol=1e-10
        )


def test_damping_defaults_to_urdf_values(test_data_dir: Path) -> None:
    robot = Robot.from_urdf(test_data_dir / "three_link_arm.urdf", "tool")
    np.testing.assert_array_equal(robot.damping, [0.0, 0.1, 0.05])
    np.testing.assert_array_equal(robot.gravity, [0.0, 0.0, -9.81])


ARMATURE = np.array([0.05, 0.02])


def test_armature_adds_rotor_inertia_to_crba_and_aba(paper_robot: Robot) -> None:
    robot = Robot.from_urdf(
        ROBOTS / "uemura_2link.urdf", "tip", gravity=(0.0, -9.81, 0.0), damping=(0.3, 0.1),
        armature=ARMATURE,
    )
    np.testing.assert_array_equal(robot.armature, ARMATURE)
    np.testing.assert_array_equal(robot.model.armature, ARMATURE)  # what Pinocchio reads
    np.testing.assert_array_equal(paper_robot.armature, [0.0, 0.0])  # URDFs carry none
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, v, tau = rng.uniform(-2, 2, size=(3, 2))
        m = robot.mass_matrix(q)
        m0 = paper_robot.mass_matrix(q)
        np.testing.assert_allclose(m - m0, np.diag(ARMATURE), atol=1e-14)  # the diagonal only
        np.testing.assert_allclose(m, paper_mass_matrix(q) + np.diag(ARMATURE), atol=1e-12)
        b = robot.bias_forces(q, v)
        np.testing.assert_allclose(b, paper_robot.bias_forces(q, v), atol=1e-14)
        # Pinocchio's ABA honours model.armature: pin.aba == R⁻¹ (τ − b)
        data = robot.model.createData()
        np.testing.assert_allclose(
            pin.aba(robot.model, data, q, v, tau), np.linalg.solve(m, tau - b), atol=1e-12
        )
        expected = np.linalg.solve(m, tau - robot.damping * v - b)
        np.testing.assert_allclose(robot.forward_dynamics(q, v, tau), expected, atol=1e-12)
        np.testing.assert_allclose(
            robot.inverse_dynamics(q, v, expected), tau, atol=1e-12
        )
        assert robot.kinetic_energy(q, v) == pytest.approx(0.5 * v @ m @ v, rel=1e-13)
    qb, vb, tb = rng.uniform(-2, 2, size=(3, 4, 2))  # the batch pools copy the armature too
    np.testing.assert_allclose(
        robot.forward_dynamics(qb, vb, tb),
        [robot.forward_dynamics(*s) for s in zip(qb, vb, tb)], atol=1e-13,
    )
    with pytest.raises(ValueError):
        robot.armature[0] = 1.0


def test_armature_in_the_constructor_and_the_catalogue(paper_robot: Robot) -> None:
    robot = Robot(paper_robot.model, "tip", armature=ARMATURE)
    np.testing.assert_array_equal(robot.armature, ARMATURE)
    assert np.all(paper_robot.model.armature == 0.0)  # the source model is not touched
    again = Robot(robot.model, "tip")  # None keeps the model's armature
    np.testing.assert_array_equal(again.armature, ARMATURE)
    pendulum = Robot.from_example_robot_data("double_pendulum", armature=(0.01, 0.02))
    np.testing.assert_array_equal(pendulum.armature, [0.01, 0.02])


def test_urdf_friction_is_read_but_not_modelled(test_data_dir: Path, tmp_path: Path) -> None:
    text = (test_data_dir / "three_link_arm.urdf").read_text()
    text = text.replace('<dynamics damping="0.1"/>', '<dynamics damping="0.1" friction="1.5"/>')
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    robot = Robot.from_urdf(path, "tool")
    np.testing.assert_array_equal(robot.urdf_friction, [0.0, 1.5, 0.0])
    plain = Robot.from_urdf(test_data_dir / "three_link_arm.urdf", "tool")
    q, v, tau = np.array([0.1, 0.2, 0.3]), np.array([0.5, -0.5, 0.2]), np.array([1.0, 2.0, 0.5])
    np.testing.assert_array_equal(robot.forward_dynamics(q, v, tau),
                                  plain.forward_dynamics(q, v, tau))
    with pytest.raises(ValueError):
        robot.urdf_friction[0] = 1.0


@pytest.mark.parametrize("name", ["paper_robot", "panda"])
def test_batched_equals_looped(name: str, request: pytest.FixtureRequest) -> None:
    robot: Robot = request.getfixturevalue(name)
    rng = np.random.default_rng(9)
    batch = 16
    q = random_configs(robot, batch, seed=9)
    v, tau, a = rng.normal(size=(3, batch, robot.n))

    def close(batched: np.ndarray, looped: list[np.ndarray]) -> None:
        np.testing.assert_allclose(batched, np.stack(looped), rtol=0, atol=1e-14)

    close(robot.mass_matrix(q), [robot.mass_matrix(x) for x in q])
    close(robot.forward_dynamics(q, v, tau), [robot.forward_dynamics(*s) for s in zip(q, v, tau)])
    close(
        robot.forward_dynamics(q, v, tau, threads=2),
        [robot.forward_dynamics(*s) for s in zip(q, v, tau)],
    )
    close(robot.inverse_dynamics(q, v, a), [robot.inverse_dynamics(*s) for s in zip(q, v, a)])
    close(robot.bias_forces(q, v), [robot.bias_forces(*s) for s in zip(q, v)])
    close(robot.gravity_torque(q), [robot.gravity_torque(x) for x in q])
    close(robot.tip_position(q), [robot.tip_position(x) for x in q])
    close(robot.tip_jacobian(q), [robot.tip_jacobian(x) for x in q])
    close(robot.tip_velocity(q, v), [robot.tip_velocity(*s) for s in zip(q, v)])
    close(robot.kinetic_energy(q, v), [np.float64(robot.kinetic_energy(*s)) for s in zip(q, v)])
    close(robot.potential_energy(q), [np.float64(robot.potential_energy(x)) for x in q])
    close(robot.manipulability(q), [np.float64(robot.manipulability(x)) for x in q])


def test_output_shapes(paper_robot: Robot) -> None:
    q = np.array([0.1, 0.2])
    assert paper_robot.mass_matrix(q).shape == (2, 2)
    assert paper_robot.mass_matrix(q[None]).shape == (1, 2, 2)
    assert paper_robot.tip_position(q).shape == (3,)
    assert paper_robot.tip_position(q[None]).shape == (1, 3)
    assert paper_robot.tip_jacobian(q).shape == (3, 2)
    assert paper_robot.tip_jacobian(np.stack([q, q, q])).shape == (3, 3, 2)
    assert paper_robot.forward_dynamics(q[None], q[None], q[None]).shape == (1, 2)
    assert isinstance(paper_robot.kinetic_energy(q, q), float)
    assert paper_robot.potential_energy(np.stack([q, q])).shape == (2,)


def test_batch_pool_is_cached(paper_robot: Robot) -> None:
    pool = paper_robot.batch_pool(16)
    assert pool is paper_robot.batch_pool(16)
    assert pool.threads == 1
    assert paper_robot.batch_pool(16, threads=2).threads == 2
    assert paper_robot.batch_pool(1, threads=4).threads == 1  # never more threads than robots
    with pytest.raises(InputError, match="batch_size"):
        paper_robot.batch_pool(0)
    with pytest.raises(InputError, match="threads"):
        paper_robot.batch_pool(4, threads=0)


def rk4_energy_drift(robot: Robot, q: np.ndarray, v: np.ndarray, dt: float, steps: int) -> tuple:
    tau = np.zeros(robot.n)

    def f(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return v, robot.forward_dynamics(q, v, tau)

    energy0 = robot.kinetic_energy(q, v) + robot.potential_energy(q)
    energies = []
    for _ in range(steps):
        k1 = f(q, v)
        k2 = f(q + dt / 2 * k1[0], v + dt / 2 * k1[1])
        k3 = f(q + dt / 2 * k2[0], v + dt / 2 * k2[1])
        k4 = f(q + dt * k3[0], v + dt * k3[1])
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v = v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        energies.append(robot.kinetic_energy(q, v) + robot.potential_energy(q))
    return energy0, np.array(energies)


def test_passive_energy_is_conserved(paper_robot: Robot, ur5: Robot) -> None:
    # a KE/PE consistency check: any sign or factor error in either would show as a drift
    e0, energies = rk4_energy_drift(
        paper_robot, np.array([0.3, -0.5]), np.array([1.0, -2.0]), dt=2.5e-4, steps=2000
    )
    assert np.abs(energies - e0).max() < 1e-9 * max(abs(e0), 1.0)
    assert np.ptp(paper_robot.potential_energy(np.array([[0.3, -0.5], [1.2, 0.4]]))) > 1.0
    e0, energies = rk4_energy_drift(
        ur5,
        np.array([0.1, -1.0, 1.2, -0.5, 0.4, 0.2]),
        np.array([0.5, -0.3, 0.4, 1.0, -0.8, 0.6]),
        dt=5e-4,
        steps=400,
    )
    assert np.abs(energies - e0).max() < 1e-9 * abs(e0)


def test_damped_energy_decreases(test_data_dir: Path) -> None:
    robot = Robot.from_urdf(test_data_dir / "three_link_arm.urdf", "tool", damping=(0.5, 0.5, 0.5))
    e0, energies = rk4_energy_drift(
        robot, np.array([0.2, 0.5, -0.4]), np.array([2.0, -1.0, 1.5]), dt=5e-4, steps=400
    )
    assert energies[-1] < e0 - 0.05
    assert np.all(np.diff(energies) < 1e-12)



# ---------------------------------------------------------------------------------------------
# Input validation and read-only state
# ---------------------------------------------------------------------------------------------


def test_bad_state_shapes_raise_input_error(paper_robot: Robot) -> None:
    with pytest.raises(InputError, match=r"q: expected shape \(2,\) or \(B, 2\)"):
        paper_robot.mass_matrix(np.zeros(3))
    with pytest.raises(InputError, match="v: expected shape"):
        paper_robot.forward_dynamics(np.zeros((4, 2)), np.zeros((3, 2)), np.zeros((4, 2)))
    with pytest.raises(InputError, match="tau: expected shape"):
        paper_robot.forward_dynamics(np.zeros(2), np.zeros(2), np.zeros(3))
    with pytest.raises(InputError, match="q: expected shape"):
        paper_robot.tip_position("abc")
    with pytest.raises(InputError, match="a: expected shape"):
        paper_robot.inverse_dynamics(np.zeros(2), np.zeros(2), None)


def test_handed_out_arrays_are_read_only(paper_robot: Robot) -> None:
    for array in (
        paper_robot.gravity,
        paper_robot.damping,
        paper_robot.lower_limits,
        paper_robot.upper_limits,
    ):
        with pytest.raises(ValueError):
            array[0] = 1.0
    dirs = paper_robot.package_dirs
    dirs.append("/elsewhere")
    assert "/elsewhere" not in paper_robot.package_dirs


def test_constructor_copies_the_model(paper_robot: Robot) -> None:
    model = pin.Model(paper_robot.model)
    robot = Robot(model, "tip", gravity=(0.0, 0.0, -1.0))
    model.gravity = pin.Motion(np.array([5.0, 5.0, 5.0]), np.zeros(3))
    np.testing.assert_array_equal(robot.model.gravity.linear, [0.0, 0.0, -1.0])
    assert robot.gravity_torque(np.zeros(2)) == pytest.approx(np.zeros(2))



def test_robot_from_a_model_built_in_code_with_default_limits() -> None:
    import pinocchio as pin

    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    model.appendBodyToJoint(
        joint, pin.Inertia(1.0, np.array([0.25, 0.0, 0.0]), np.diag([1e-3, 1e-3, 1e-3])),
        pin.SE3.Identity(),
    )
    model.addFrame(pin.Frame("tip", joint, 0, pin.SE3(np.eye(3), np.array([0.5, 0, 0])),
                             pin.FrameType.OP_FRAME))
    assert model.upperPositionLimit[0] > 1e300  # Pinocchio's ±DBL_MAX default
    robot = Robot(model, "tip", gravity=(0, 0, 0))
    np.testing.assert_allclose(robot.tip_position(np.array([np.pi / 2])), [0, 0.5, 0], atol=1e-15)


def test_one_joint_arm_keeps_the_jacobian_shape() -> None:
    """n = 1: J is (3, 1) and a batch (B, 3, 1), not eigenpy's 1-D column (a bug once)."""
    import impactpb

    path = Path(impactpb.__file__).parent / "robots" / "pendulum_1link.urdf"
    robot = Robot.from_urdf(path, "tip")
    assert robot.n == 1
    q = np.array([0.3])
    jac = robot.tip_jacobian(q)
    assert jac.shape == (3, 1)
    assert robot.tip_jacobian(np.array([[0.3], [0.5]])).shape == (2, 3, 1)
    h = 1e-6  # the column is ∂x/∂q by central differences
    fd = (robot.tip_position(q + h) - robot.tip_position(q - h)) / (2 * h)
    np.testing.assert_allclose(jac[:, 0], fd, atol=1e-8)
    np.testing.assert_allclose(robot.tip_velocity(q, np.array([2.0])), 2.0 * jac[:, 0],
                               rtol=1e-12)


MIXED_ARM = Path(__file__).resolve().parent / "data" / "prismatic_lift_arm.urdf"


def test_prismatic_joints_and_their_units() -> None:
    """A prismatic lift carrying a revolute swing: per-joint kinds, and the unit strings of
    a joint-space vector on a revolute, a mixed and a prismatic arm."""
    mixed = Robot.from_urdf(MIXED_ARM, tip_frame="tip")
    assert mixed.joint_names == ("lift", "swing")
    assert mixed.prismatic == (True, False)
    assert mixed.joint_unit("rad", "m") == "rad (lift: m)"
    lift = Robot.from_urdf(MIXED_ARM, tip_frame="tip", locked_joints={"swing": 0.0})
    assert lift.prismatic == (True,)
    assert lift.joint_unit("rad/s", "m/s") == "m/s"
    paper = Robot.from_urdf(ROBOTS / "uemura_2link.urdf", tip_frame="tip")
    assert paper.prismatic == (False, False)
    assert paper.joint_unit("N·m", "N") == "N·m"
