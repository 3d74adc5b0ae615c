"""The native RK4 back end equals the numpy one bit for bit (and is built by `make install`)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from impactpb.errors import ImpactError
from impactpb.impact import ImpactLaw
from impactpb.robot import Robot
from impactpb.sim import native
from impactpb.sim.events import hermite_lower_bound_batch
from impactpb.sim.integrate import SingleRK4, StateBuffer
from impactpb.surfaces import Plane, Sphere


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


def _batch_arm(arm: str, damped: bool, paper_robot: Robot, ur5: Robot) -> Robot:
    base = paper_robot if arm == "paper" else ur5
    damping = np.linspace(0.1, 0.5, base.n) if damped else np.zeros(base.n)
    return Robot(base.model, base.tip_frame, gravity=base.gravity, damping=damping)


@pytest.mark.parametrize("surface_kind", ["plane", "sphere"])
@pytest.mark.parametrize(("arm", "damped"), [("paper", False), ("ur5", True)])
def test_native_batch_step_is_bitwise_the_single_step(
    arm: str, damped: bool, surface_kind: str, paper_robot: Robot, ur5: Robot
) -> None:
    """Row b of the batch call = NativeRK4.step_gap of robot b, for 1 and 2 threads.

    The state bitwise; the gap bitwise for a plane (C++), to round-off for another
    surface (evaluated in Python on all tips at once).
    """
    if not native.available():
        pytest.fail(f"native back end {native.backend()}")
    robot = _batch_arm(arm, damped, paper_robot, ur5)
    surface = (Plane((0.1, -0.2, 0.3), (0.3, -1.0, 0.5)) if surface_kind == "plane"
               else Sphere((0.2, -0.1, 0.3), 0.25))
    n, batch, h, margin = robot.n, 37, 1e-3, 1e-9
    rng = np.random.default_rng(11)
    q0, v0 = rng.uniform(-3, 3, (batch, n)), rng.normal(0, 3, (batch, n))
    tau = rng.normal(0, 5, (batch, n))
    f0, fd0 = rng.uniform(-0.01, 0.05, batch), rng.normal(0, 1, batch)
    q0[5, 1] = np.nan  # a diverged robot: NaN end state, never flagged, NaN max |q̇|
    results = []
    for threads in (1, 2):
        step = native.NativeBatchStep(robot, surface, batch, threads, margin)
        q1, v1, f1, fd1 = (np.empty((batch, n)), np.empty((batch, n)), np.empty(batch),
                           np.empty(batch))
        needed, vmax = step.step(q0, v0, tau, h, q1, v1, f0, fd0, f1, fd1)
        results.append((q1, v1, f1, fd1, step.need.copy(), needed, vmax))
    for a, b in zip(results[0], results[1]):
        np.testing.assert_array_equal(a, b)  # the thread count changes nothing
    q1, v1, f1, fd1, need, needed, vmax = results[0]
    assert np.isnan(vmax)
    single = native.NativeRK4(robot, surface)
    s0, s1 = StateBuffer(n), StateBuffer(n)
    for b in range(batch):
        s0.q[:], s0.v[:] = q0[b], v0[b]
        f, fd = single.step_gap(s0, tau[b], h, s1)
        np.testing.assert_array_equal(q1[b], s1.q)
        np.testing.assert_array_equal(v1[b], s1.v)
        if surface_kind == "plane":  # evaluated in C++: TipGap's arithmetic
            np.testing.assert_array_equal([f1[b], fd1[b]], [f, fd])
        else:  # the surface in Python on (B, 3) points instead of one (3,) point
            np.testing.assert_allclose([f1[b], fd1[b]], [f, fd], rtol=0, atol=1e-15)
    expected = hermite_lower_bound_batch(f0, fd0, f1, fd1, h) <= margin
    np.testing.assert_array_equal(need, expected)
    assert needed == int(expected.sum()) and 0 < needed < batch
    assert not need[5]
    finite = np.isfinite(v1).all(axis=1)
    assert np.max(np.abs(v1[finite])) < np.inf


def test_native_batch_step_rejects_foreign_buffers(paper_robot: Robot) -> None:
    if not native.available():
        pytest.fail(f"native back end {native.backend()}")
    step = native.NativeBatchStep(paper_robot, Plane((0, 0, 0), (1, 0, 0)), 4, 1, 1e-9)
    good = np.zeros((4, 2))
    with pytest.raises(ValueError, match="C-contiguous float64"):
        step.step(np.zeros((2, 4)).T, good, good, 1e-3, np.zeros((4, 2)), np.zeros((4, 2)),
                  np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4))


@pytest.mark.parametrize("arm", ["paper", "ur5", "panda"])
def test_native_impact_matches_the_law_and_impulse_dynamics(
    arm: str, paper_robot: Robot, ur5: Robot, panda: Robot
) -> None:
    """NativeImpact = ImpactLaw.apply to round-off, and q̇⁺ = pin.impulseDynamics."""
    if not native.available():
        pytest.fail(f"native back end {native.backend()}")
    robot = {"paper": paper_robot, "ur5": ur5, "panda": panda}[arm]
    n = robot.n
    rng = np.random.default_rng(3)
    worst = 0.0
    for k in range(60):
        q = rng.uniform(-2.5, 2.5, n)
        v = rng.normal(0, 2, n)
        x = np.asarray(robot.tip_position(q))
        e = float(rng.choice([0.0, 0.5, 1.0]))
        if k % 2:
            normal = rng.normal(size=3)
            surface: Plane | Sphere = Plane(x, normal)
        else:
            centre = x + 0.3 * rng.normal(size=3) / np.sqrt(3)
            surface = Sphere(centre, float(np.linalg.norm(x - centre)))
        law = ImpactLaw(robot, surface, e)
        buf = StateBuffer(n)
        buf.q[:], buf.v[:] = q, v
        fast = native.NativeImpact(law).apply(buf)
        ref = law.apply(q, v)
        for name in ("impulse", "ke_pre", "ke_post", "normal_speed_pre", "normal_speed_post",
                     "effective_mass"):
            a, b = float(getattr(fast, name)), float(getattr(ref, name))
            assert a == pytest.approx(b, rel=1e-11, abs=1e-12), name
        np.testing.assert_allclose(fast.v_post, ref.v_post, rtol=0, atol=1e-11)
        assert not fast.v_post.flags.writeable
        # the oracle: Pinocchio's impulse dynamics with the constraint row Jn
        _, nrm = surface.distance_and_normal(x)
        jac = np.asarray(robot.tip_jacobian(q))
        jn = np.asarray(nrm, dtype=np.float64).reshape(1, 3) @ jac
        if float((jn @ v)[0]) < 0.0:
            data = robot.model.createData()
            oracle = pin.impulseDynamics(robot.model, data, q, v, jn, e, 0.0)
            worst = max(worst, float(np.max(np.abs(fast.v_post - oracle))))
        else:
            np.testing.assert_array_equal(fast.v_post, v)  # separating: no impulse
    assert worst < 1e-10


def test_native_impact_raises_the_laws_errors(paper_robot: Robot) -> None:
    if not native.available():
        pytest.fail(f"native back end {native.backend()}")
    q = np.array([0.4, -0.9])
    x = np.asarray(paper_robot.tip_position(q))
    buf = StateBuffer(2)
    buf.q[:], buf.v[:] = q, [1.0, 1.0]
    for surface in (Plane(x + [0.01, 0, 0], (1, 0, 0)), Sphere(x + [0.3, 0, 0], 0.2)):
        with pytest.raises(ImpactError, match="from the surface"):
            native.NativeImpact(ImpactLaw(paper_robot, surface, 0.5)).apply(buf)
    # the normal along the out-of-plane axis: the planar arm cannot move its tip along it
    with pytest.raises(ImpactError, match="singular contact"):
        native.NativeImpact(ImpactLaw(paper_robot, Plane(x, (0, 0, 1)), 0.5)).apply(buf)
