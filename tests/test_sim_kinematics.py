"""Tip signed distance and its rate (impactpb.sim.kinematics).

Oracles: ``Robot.tip_position`` / ``Robot.tip_velocity`` (Pinocchio frame kinematics) and the
surface's own ``distance_and_normal``; ḟ also against a finite difference of f along the
motion.
"""

from __future__ import annotations

import numpy as np
import pytest

from impactpb.robot import Robot
from impactpb.sim.kernel import RobotKernel
from impactpb.sim.kinematics import TipGap
from impactpb.surfaces import Box, Cylinder, Inverted, Plane, Sphere, Surface, SurfaceUnion

SURFACES: list[Surface] = [
    Plane((0.1, -0.2, 0.3), (1.0, 2.0, -0.5)),
    Sphere((0.2, 0.1, 0.0), 0.3),
    Box((0.0, 0.3, 0.1), (0.2, 0.1, 0.3)),
    Cylinder((0.1, 0.0, 0.2), (0.0, 1.0, 1.0), 0.15),
    Inverted(Sphere((0.0, 0.0, 0.3), 1.5)),
    SurfaceUnion(Plane((-0.2, 0, 0), (1, 0, 0)), Sphere((0.3, 0.3, 0.0), 0.1)),
]


@pytest.fixture(params=["paper", "ur5", "panda"])
def arm(request: pytest.FixtureRequest, paper_robot: Robot, ur5: Robot, panda: Robot) -> Robot:
    return {"paper": paper_robot, "ur5": ur5, "panda": panda}[request.param]


def _oracle(
    robot: Robot, surface: Surface, q: np.ndarray, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    x = np.array([robot.tip_position(qi) for qi in q])
    xd = np.array([robot.tip_velocity(qi, vi) for qi, vi in zip(q, v, strict=True)])
    f, n = surface.distance_and_normal(x)
    return np.asarray(f), np.einsum("...i,...i->...", n, xd)


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: type(s).__name__)
def test_gap_matches_the_robot_and_the_surface(arm: Robot, surface: Surface) -> None:
    rng = np.random.default_rng(4)
    batch = 32
    q = rng.uniform(-2.0, 2.0, (batch, arm.n))
    v = rng.uniform(-2.0, 2.0, (batch, arm.n))
    f_ref, fd_ref = _oracle(arm, surface, q, v)
    gap = TipGap(RobotKernel(arm), surface, batch)
    f, fd = gap(q, v)
    np.testing.assert_allclose(f, f_ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(fd, fd_ref, rtol=0, atol=1e-13)
    for i in range(0, batch, 9):
        fi, fdi = gap.one(q[i], v[i])
        assert fi == pytest.approx(float(f_ref[i]), abs=1e-14)
        assert fdi == pytest.approx(float(fd_ref[i]), abs=1e-13)


def test_gap_rate_is_the_derivative_of_the_distance(paper_robot: Robot) -> None:
    surface = Sphere((0.1, -0.4, 0.0), 0.2)
    gap = TipGap(RobotKernel(paper_robot), surface, 1)
    q, v = np.array([-1.1, 0.7]), np.array([0.8, -1.3])
    eps = 1e-6
    f_plus, _ = gap.one(q + eps * v, v)
    f_minus, _ = gap.one(q - eps * v, v)
    _, fd = gap.one(q, v)
    assert fd == pytest.approx((f_plus - f_minus) / (2 * eps), abs=1e-8)
