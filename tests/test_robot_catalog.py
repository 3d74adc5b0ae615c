"""Tests of impactpb.robot.catalog: the documented example-robot-data arms all load.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from paper_arm import random_configs

from impactpb.errors import URDFError
from impactpb.robot import Robot
from impactpb.robot.catalog import CATALOG

# ---------------------------------------------------------------------------------------------
# example-robot-data catalogue
# ---------------------------------------------------------------------------------------------

# The documented catalogue (impactpb.robot.catalog module docstring): name → (n, default tip frame)
DOCUMENTED = {
    "asr_twodof": (2, "Tip"),
    "double_pendulum": (2, "tip"),
    "finger_edu": (3, "finger_tip_link"),
    "kinova": (6, "j2s6s200_end_effector"),
    "panda": (7, "panda_hand_tcp"),
    "so100": (6, "gripper"),
    "so101": (5, "gripper_frame_link"),
    "talos_left_arm": (6, "wrist_left_ft_tool_link"),
    "ur3": (6, "tool0"),
    "ur5": (6, "tool0"),
    "ur10": (6, "tool0"),
    "xarm7": (7, "link_eef"),
    "z1": (6, "gripperStator"),
}


def test_catalogue_is_the_documented_one() -> None:
    assert {name: (e.n, e.tip_frame) for name, e in CATALOG.items()} == DOCUMENTED
    infos = Robot.available_example_robots()
    assert [info.name for info in infos] == sorted(DOCUMENTED)
    for info in infos:
        assert (info.n, info.tip_frame) == DOCUMENTED[info.name]
        assert info.tip_frame in info.frames
        assert info.urdf.is_file()


@pytest.mark.parametrize("name", sorted(DOCUMENTED))
def test_every_catalogue_arm_loads(name: str) -> None:
    robot = Robot.from_example_robot_data(name)
    n, tip = DOCUMENTED[name]
    assert robot.name == name
    assert robot.n == robot.nq == robot.nv == robot.model.nq == robot.model.nv == n
    assert robot.tip_frame == tip
    assert robot.visual_model is not None, robot.visual_error
    q = random_configs(robot, 1, seed=10)[0]
    assert np.all(np.linalg.eigvalsh(robot.mass_matrix(q)) > 0)
    assert np.all(np.isfinite(robot.forward_dynamics(q, np.zeros(n), np.zeros(n))))
    assert robot.tip_jacobian(q).shape == (3, n)
    assert np.abs(robot.tip_jacobian(q)).max() > 0


def test_panda_fingers_locked_and_unlockable(panda: Robot) -> None:
    assert panda.n == 7
    assert set(panda.locked_joints) == {"panda_finger_joint1", "panda_finger_joint2"}
    # finger 2 mimics finger 1: free, it would move on its own, so it is refused
    with pytest.raises(URDFError, match="joint panda_finger_joint2 mimics joint "
                                        "panda_finger_joint1.*lock it"):
        Robot.from_example_robot_data("panda", locked_joints=[], locked_joints_replace=True)
    one_finger = Robot.from_example_robot_data(
        "panda", locked_joints=["panda_finger_joint2"], locked_joints_replace=True)
    assert one_finger.n == 8


def test_locked_joints_add_to_the_arms_defaults() -> None:
    """SO-101: asking to lock wrist_roll keeps the gripper locked too (it used to free it)."""
    robot = Robot.from_example_robot_data("so101", locked_joints=["wrist_roll"])
    assert set(robot.locked_joints) == {"gripper", "wrist_roll"} and robot.n == 4
    mapped = Robot.from_example_robot_data("so101", locked_joints={"wrist_roll": 0.3})
    assert mapped.locked_joints == {"gripper": 0.0, "wrist_roll": 0.3}
    replaced = Robot.from_example_robot_data("so101", locked_joints=["wrist_roll"],
                                             locked_joints_replace=True)
    assert set(replaced.locked_joints) == {"wrist_roll"} and replaced.n == 5


def test_kinova_continuous_joints_converted() -> None:
    robot = Robot.from_example_robot_data("kinova")
    assert robot.converted_joints == ("j2s6s200_joint_1", "j2s6s200_joint_4", "j2s6s200_joint_6")
    assert np.isinf(robot.lower_limits[[0, 3, 5]]).all()


def test_double_pendulum_tip_at_end_of_link2() -> None:
    robot = Robot.from_example_robot_data("double_pendulum", gravity=(0.0, 0.0, -9.81))
    data = robot.model.createData()
    for q in random_configs(robot, 3, seed=11):
        pin.framesForwardKinematics(robot.model, data, q)
        joint2 = data.oMi[robot.model.getJointId("joint2")].translation
        assert np.linalg.norm(robot.tip_position(q) - joint2) == pytest.approx(0.22, abs=1e-14)


def test_unknown_example_robot_lists_known_names() -> None:
    with pytest.raises(URDFError, match=r"unknown example-robot-data arm; known names: .*panda"):
        Robot.from_example_robot_data("ur42")
    with pytest.raises(URDFError, match=r"unknown tip frame 'nope'"):
        Robot.from_example_robot_data("ur5", tip_frame="nope")
