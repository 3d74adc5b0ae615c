"""Tests of impactpb.robot.ik (Robot.inverse_kinematics): the paper's arm in closed form, UR5
and Panda within their limits, and the failures (out of reach, singular, bad arguments).
"""

from __future__ import annotations

import numpy as np
import pytest
from paper_arm import L1, L2, paper_tip

from impactpb.errors import InputError
from impactpb.robot import KinematicsError, Robot

# ---------------------------------------------------------------------------------------------
# Inverse kinematics
# ---------------------------------------------------------------------------------------------


def test_ik_paper_arm_reaches_the_papers_impact_point(paper_robot: Robot) -> None:
    target = np.array([-0.2, -0.3, 0.0])  # on the wall f(x) = x + 0.2 = 0
    q = paper_robot.inverse_kinematics(target, q_seed=np.array([-1.5, 1.0]))
    assert np.linalg.norm(paper_robot.tip_position(q) - target) <= 1e-10
    np.testing.assert_allclose(paper_tip(q), target, atol=1e-10)


def test_ik_ur5_and_panda_within_limits(ur5: Robot, panda: Robot) -> None:
    for robot, q_ref in (
        (ur5, np.array([0.3, -1.2, 1.4, -0.4, 0.5, 0.1])),
        (panda, np.array([0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.5])),
    ):
        target = robot.tip_position(q_ref) + np.array([0.04, -0.03, 0.05])
        seed = np.clip(q_ref + 0.3, robot.lower_limits, robot.upper_limits)
        q = robot.inverse_kinematics(target, q_seed=seed)
        assert np.linalg.norm(robot.tip_position(q) - target) <= 1e-10
        assert np.all(q >= robot.lower_limits) and np.all(q <= robot.upper_limits)


def test_ik_unreachable_target_raises(paper_robot: Robot) -> None:
    with pytest.raises(KinematicsError, match="did not converge") as info:
        paper_robot.inverse_kinematics(np.array([1.0, 0.0, 0.0]), q_seed=np.array([0.3, 0.3]))
    err = info.value
    assert isinstance(err, InputError)
    assert err.residual == pytest.approx(1.0 - (L1 + L2), abs=1e-6)
    assert err.min_singular_value < 1e-3
    assert "out of reach" in str(err)
    assert err.q.shape == (2,)
    with pytest.raises(KinematicsError, match="outside the workspace"):
        paper_robot.inverse_kinematics(np.array([0.2, 0.1, 0.3]), q_seed=np.array([0.3, 0.3]))


def test_ik_singular_solution_raises(paper_robot: Robot) -> None:
    with pytest.raises(KinematicsError, match="singular configuration") as info:
        paper_robot.inverse_kinematics(
            np.array([L1 + L2, 0.0, 0.0]), q_seed=np.array([0.3, 0.3]), tol=1e-6, singular_tol=1e-2
        )
    assert info.value.residual <= 1e-6


def test_ik_bad_arguments(paper_robot: Robot) -> None:
    with pytest.raises(InputError, match="target"):
        paper_robot.inverse_kinematics(np.array([0.1, 0.2]), q_seed=np.zeros(2))
    with pytest.raises(InputError, match="q_seed"):
        paper_robot.inverse_kinematics(np.array([0.1, 0.2, 0.0]), q_seed=np.zeros(3))
    with pytest.raises(InputError, match="tol"):
        paper_robot.inverse_kinematics(np.array([0.1, 0.2, 0.0]), q_seed=np.zeros(2), tol=0.0)
    with pytest.raises(InputError, match="max_iter"):
        paper_robot.inverse_kinematics(np.array([0.1, 0.2, 0.0]), np.zeros(2), max_iter=0)
