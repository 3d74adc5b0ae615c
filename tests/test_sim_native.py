"""The native RK4 back end equals the numpy one bit for bit (and is built by `make install`)."""

from __future__ import annotations

import numpy as np
import pytest

from impactpb.robot import Robot
from impactpb.sim import native
from impactpb.sim.integrate import SingleRK4, StateBuffer


def test_native_backend_is_built() -> None:
    assert native.available(), f"native back end {native.backend()}: run `make install`"


@pytest.mark.parametrize("damped", [False, True])
@pytest.mark.parametrize("arm", ["paper", "ur5"])
def test_native_step_is_bitwise_the_numpy_step(arm: str, damped: bool, paper_robot, ur5) -> None:  # type: ignore[no-untyped-def]
    if not native.available():
        pytest.fail(f"native back end {native.backend()}")
    base = paper_robot if arm == "paper" else ur5
    n = base.n
    damping = np.linspace(0.1, 0.5, n) if damped else np.zeros(n)
    robot = Robot(base.model, base.tip_frame, gravity=base.gravity, damping=damping)
    numpy_rk4, native_rk4 = SingleRK4(robot), native.NativeRK4(robot)
    rng = np.random.default_rng(7)
    b0, b1, c0, c1 = (StateBuffer(n) for _ in range(4))
    for _ in range(300):
        q, v, tau = rng.uniform(-3, 3, n), rng.normal(0, 3, n), rng.normal(0, 5, n)
        h = float(rng.uniform(1e-5, 2e-3))
        b0.q[:], b0.v[:] = q, v
        c0.q[:], c0.v[:] = q, v
        numpy_rk4.step(b0, tau, h, b1)
        native_rk4.step(c0, tau, h, c1)
        np.testing.assert_array_equal(c1.x, b1.x)
        np.testing.assert_array_equal(c0.a, b0.a)  # first-stage acceleration


def test_native_step_accepts_a_non_contiguous_torque(paper_robot) -> None:  # type: ignore[no-untyped-def]
    if not native.available():
        pytest.fail(f"native back end {native.backend()}")
    stepper = native.NativeRK4(paper_robot)
    b0, b1, b2 = StateBuffer(2), StateBuffer(2), StateBuffer(2)
    b0.q[:] = [0.3, -0.4]
    tau = np.array([[1.0, 9.0], [2.0, 9.0]])[:, 0]  # a strided view
    stepper.step(b0, tau, 1e-3, b1)
    stepper.step(b0, np.array([1.0, 2.0]), 1e-3, b2)
    np.testing.assert_array_equal(b1.x, b2.x)
