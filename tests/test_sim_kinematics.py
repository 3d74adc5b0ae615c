"""Tip signed distance and its rate (impactpb.sim.kinematics).

Oracles: ``Robot.tip_position`` / ``Robot.tip_velocity`` (Pinocchio frame kinematics) and the
surface's own ``distance_and_normal``; ḟ also against a finite difference of f along the
motion.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from impactpb.robot import Robot
from impactpb.sim.kinematics import BatchTipGap, TipGap
from impactpb.surfaces import Box, Cylinder, Inverted, Plane, Sphere, Surface, Union

SURFACES: list[Surface] = [
    Plane((0.1, -0.2, 0.3), (1.0, 2.0, -0.5)),
    Sphere((0.2, 0.1, 0.0), 0.3),
    Box((0.0, 0.3, 0.1), (0.2, 0.1, 0.3)),
    Cylinder((0.1, 0.0, 0.2), (0.0, 1.0, 1.0), 0.15),
    Inverted(Sphere((0.0, 0.0, 0.3), 1.5)),
    Union(Plane((-0.2, 0, 0), (1, 0, 0)), Sphere((0.3, 0.3, 0.0), 0.1)),
]


@pytest.fixture(params=["paper", "ur5", "panda"])
def arm(request: pytest.FixtureRequest, paper_robot: Robot, ur5: Robot, panda: Robot) -> Robot:
    return {"paper": paper_robot, "ur5": ur5, "panda": panda}[request.param]


def _oracle(
    robot: Robot, surface: Surface, q: np.ndarray, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    x = robot.tip_position(q)
    xd = robot.tip_velocity(q, v)
    f, n = surface.distance_and_normal(x)
    return np.asarray(f), np.einsum("...i,...i->...", n, xd), x, xd


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: type(s).__name__)
def test_single_and_batch_gap_match_the_robot_and_surface(arm: Robot, surface: Surface) -> None:
    rng = np.random.default_rng(4)
    batch = 64
    q = rng.uniform(-2.0, 2.0, (batch, arm.n))
    v = rng.uniform(-2.0, 2.0, (batch, arm.n))
    f_ref, fd_ref, x_ref, xd_ref = _oracle(arm, surface, q, v)
    gap = BatchTipGap(arm, surface, batch)
    assert gap.vectorised
    x, xd = gap.tip(q, v)
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(xd, xd_ref, rtol=0, atol=1e-13)
    f, fd = gap(q, v)
    np.testing.assert_allclose(f, f_ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(fd, fd_ref, rtol=0, atol=1e-13)
    single = TipGap(arm, surface)
    for i in range(0, batch, 9):
        fi, fdi = single(q[i], v[i])
        assert fi == pytest.approx(float(f_ref[i]), abs=1e-14)
        assert fdi == pytest.approx(float(fd_ref[i]), abs=1e-13)


def test_gap_rate_is_the_derivative_of_the_distance(paper_robot: Robot) -> None:
    surface = Sphere((0.1, -0.4, 0.0), 0.2)
    gap = TipGap(paper_robot, surface)
    q, v = np.array([-1.1, 0.7]), np.array([0.8, -1.3])
    eps = 1e-6
    f_plus, _ = gap(q + eps * v, v)
    f_minus, _ = gap(q - eps * v, v)
    _, fd = gap(q, v)
    assert fd == pytest.approx((f_plus - f_minus) / (2 * eps), abs=1e-8)


def test_unsupported_joint_falls_back_to_a_loop() -> None:
    """A helical joint (rotation + translation) is not vectorised but still exact."""
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    model.appendBodyToJoint(j1, pin.Inertia.FromBox(1.0, 0.3, 0.05, 0.05), pin.SE3.Identity())
    j2 = model.addJoint(
        j1,
        pin.JointModelHelicalUnaligned(np.array([0.0, 1.0, 0.0]), 0.05),
        pin.SE3(np.eye(3), np.array([0.3, 0.0, 0.0])),
        "j2",
    )
    model.appendBodyToJoint(j2, pin.Inertia.FromBox(0.5, 0.2, 0.05, 0.05), pin.SE3.Identity())
    model.addFrame(
        pin.Frame("tip", j2, 0, pin.SE3(np.eye(3), np.array([0.2, 0.0, 0.0])), pin.OP_FRAME)
    )
    model.lowerPositionLimit[:] = -3.0  # finite limits (the defaults are ±DBL_MAX)
    model.upperPositionLimit[:] = 3.0
    robot = Robot(model, "tip", gravity=(0, 0, 0))
    surface = Plane((0.0, 0.0, -0.1), (0.0, 0.3, 1.0))
    rng = np.random.default_rng(5)
    q = rng.uniform(-1, 1, (5, 2))
    v = rng.uniform(-1, 1, (5, 2))
    gap = BatchTipGap(robot, surface, 5)
    assert not gap.vectorised
    f_ref, fd_ref, x_ref, _ = _oracle(robot, surface, q, v)
    f, fd = gap(q, v)
    np.testing.assert_allclose(f, f_ref, atol=1e-14)
    np.testing.assert_allclose(fd, fd_ref, atol=1e-13)
    np.testing.assert_allclose(gap.tip(q, v)[0], x_ref, atol=1e-14)


@pytest.mark.parametrize("last_prismatic", [False, True])
def test_prismatic_joints_are_vectorised(last_prismatic: bool) -> None:
    """RZ → prismatic (unaligned axis) → RY (or prismatic last): the chain of the fallback."""
    model = pin.Model()
    inertia = pin.Inertia.FromBox(1.0, 0.2, 0.05, 0.05)
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    model.appendBodyToJoint(j1, inertia, pin.SE3.Identity())
    rot = pin.utils.rpyToMatrix(0.3, -0.2, 0.5)
    j2 = model.addJoint(
        j1, pin.JointModelPrismaticUnaligned(np.array([0.6, 0.0, 0.8])),
        pin.SE3(rot, np.array([0.3, 0.1, 0.0])), "j2",
    )
    model.appendBodyToJoint(j2, inertia, pin.SE3.Identity())
    last_joint = pin.JointModelPY() if last_prismatic else pin.JointModelRY()
    j3 = model.addJoint(j2, last_joint, pin.SE3(rot.T, np.array([0.0, 0.2, 0.1])), "j3")
    model.appendBodyToJoint(j3, inertia, pin.SE3.Identity())
    model.addFrame(
        pin.Frame("tip", j3, 0, pin.SE3(np.eye(3), np.array([0.1, -0.05, 0.2])), pin.OP_FRAME)
    )
    model.lowerPositionLimit[:] = -3.0
    model.upperPositionLimit[:] = 3.0
    robot = Robot(model, "tip", gravity=(0, 0, 0))
    surface = Sphere((0.1, 0.2, 0.3), 0.4)
    rng = np.random.default_rng(8)
    q = rng.uniform(-1, 1, (16, 3))
    v = rng.uniform(-1, 1, (16, 3))
    gap = BatchTipGap(robot, surface, 16)
    assert gap.vectorised
    f_ref, fd_ref, x_ref, xd_ref = _oracle(robot, surface, q, v)
    x, xd = gap.tip(q, v)
    np.testing.assert_allclose(x, x_ref, atol=1e-14)
    np.testing.assert_allclose(xd, xd_ref, atol=1e-13)
    f, fd = gap(q, v)
    np.testing.assert_allclose(f, f_ref, atol=1e-14)
    np.testing.assert_allclose(fd, fd_ref, atol=1e-13)
