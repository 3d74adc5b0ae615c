"""RK4 core and free dynamics (impactpb.sim.integrate).

Oracles: the harmonic oscillator's closed form (4th-order convergence), and the dynamics
(3) assembled from ``Robot.mass_matrix`` / ``Robot.bias_forces`` (CRBA/RNEA, independent of
ABA). Single, fused and batched steppers must agree bitwise (the batch-equivalence
guarantee rests on it).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from impactpb.robot import Robot
from impactpb.sim.integrate import (
    RK4,
    Acceleration,
    BatchFreeDynamics,
    FreeDynamics,
    SingleRK4,
    StateBuffer,
)

FloatArray = NDArray[np.float64]


def _oscillator(omega: float) -> Acceleration:
    def accel(q: FloatArray, v: FloatArray, tau: FloatArray, stage: int) -> FloatArray:
        out: FloatArray = -(omega**2) * q + tau
        return out

    return accel


@pytest.mark.parametrize("shape", [(1,), (3, 1)])
def test_rk4_is_fourth_order_on_the_harmonic_oscillator(shape: tuple[int, ...]) -> None:
    omega, t_end = 2.0, 3.0
    errors = []
    for steps in (100, 200, 400):
        h = t_end / steps
        rk = RK4(shape, _oscillator(omega))
        q = np.full(shape, 1.0)
        v = np.zeros(shape)
        q1, v1 = np.empty(shape), np.empty(shape)
        tau = np.zeros(shape)
        for _ in range(steps):
            rk.step(q, v, tau, h, q1, v1)
            q, q1 = q1, q
            v, v1 = v1, v
        errors.append(float(np.max(np.abs(q - math.cos(omega * t_end)))))
    assert errors[0] < 5e-7
    for coarse, fine in zip(errors[:-1], errors[1:]):
        assert 14.0 < coarse / fine < 18.0  # 2^4 = 16


def test_rk4_holds_the_torque() -> None:
    # q'' = tau constant: RK4 is exact on a quadratic
    def constant(q: FloatArray, v: FloatArray, tau: FloatArray, stage: int) -> FloatArray:
        return tau.copy()

    rk = RK4((2,), constant)
    q0, v0, tau = np.array([1.0, -2.0]), np.array([0.5, 0.0]), np.array([3.0, -4.0])
    q1, v1 = np.empty(2), np.empty(2)
    rk.step(q0, v0, tau, 0.1, q1, v1)
    np.testing.assert_allclose(q1, q0 + 0.1 * v0 + 0.5 * tau * 0.01, rtol=0, atol=1e-15)
    np.testing.assert_allclose(v1, v0 + 0.1 * tau, rtol=0, atol=1e-15)


@pytest.fixture(params=["paper", "damped", "ur5"])
def any_robot(
    request: pytest.FixtureRequest, paper_robot: Robot, ur5: Robot, robots_dir: Path
) -> Robot:
    if request.param == "paper":
        return paper_robot
    if request.param == "ur5":
        return ur5
    return Robot.from_urdf(
        robots_dir / "uemura_2link.urdf", tip_frame="tip", gravity=(0, -9.81, 0),
        damping=(0.3, 0.1),
    )


def test_free_dynamics_is_equation_3(any_robot: Robot) -> None:
    """q̈ = R⁻¹ (τ − D q̇ − C q̇ − g) with R from CRBA and C q̇ + g from RNEA."""
    rng = np.random.default_rng(1)
    dyn = FreeDynamics(any_robot)
    for _ in range(5):
        q, v, tau = rng.normal(size=(3, any_robot.n))
        m = any_robot.mass_matrix(q)
        rhs = tau - any_robot.damping * v - any_robot.bias_forces(q, v)
        np.testing.assert_allclose(dyn(q, v, tau, 0), np.linalg.solve(m, rhs), atol=1e-10)


def test_single_fused_and_batched_steps_agree_bitwise(any_robot: Robot) -> None:
    n, batch, h = any_robot.n, 7, 1e-3
    rng = np.random.default_rng(2)
    q, v, tau = rng.normal(size=(3, batch, n))
    rk = RK4((n,), FreeDynamics(any_robot))
    fused = SingleRK4(any_robot)
    batched = RK4((batch, n), BatchFreeDynamics(any_robot, batch, threads=2))
    qb, vb = np.empty((batch, n)), np.empty((batch, n))
    batched.step(q, v, tau, h, qb, vb)
    b0, b1 = StateBuffer(n), StateBuffer(n)
    for i in range(batch):
        q1, v1 = np.empty(n), np.empty(n)
        rk.step(q[i], v[i], tau[i], h, q1, v1)
        b0.q[:] = q[i]
        b0.v[:] = v[i]
        fused.step(b0, tau[i], h, b1)
        assert np.array_equal(q1, qb[i]) and np.array_equal(v1, vb[i])
        assert np.array_equal(b1.q, q1) and np.array_equal(b1.v, v1)
        assert np.array_equal(b0.q, q[i]) and np.array_equal(b0.v, v[i])  # input kept


def test_fused_step_converges_like_rk4(paper_robot: Robot) -> None:
    """Near the hanging equilibrium: halving h divides the 1 s error by ~16."""
    fused = SingleRK4(paper_robot)
    q0, v0, tau = np.array([-1.4, 0.2]), np.array([0.3, -0.2]), np.zeros(2)

    def run(steps: int) -> np.ndarray:
        a, b = StateBuffer(2), StateBuffer(2)
        a.q[:] = q0
        a.v[:] = v0
        for _ in range(steps):
            fused.step(a, tau, 1.0 / steps, b)
            a, b = b, a
        return a.x.copy()

    ref = run(3200)
    errors = [float(np.abs(run(steps) - ref).max()) for steps in (100, 200, 400)]
    assert errors[0] < 1e-3
    for coarse, fine in zip(errors[:-1], errors[1:]):
        assert 14.0 < coarse / fine < 19.0
