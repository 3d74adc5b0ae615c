"""The compiled step ``impactpb.sim.kernel.RobotKernel`` against independent numpy oracles.

The scheme (ETDRK4 with damping, classical RK4 without) is checked row by row against
``tests/oracles.py`` (pin.aba, pin.crba, scipy's expm of dense 2n × 2n matrices), the tip
kinematics against ``Robot``, the argument checks, on xArm7 with its URDF damping (h·d/M ≈ 14
at 1 kHz, where explicit RK4 of the damped dynamics diverges): stability, monotone mechanical
energy and accuracy against a fine explicit RK4, and on a pendulum with h·d/M ≈ 1e3: no
blow-up and the right quasi-static drift.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from oracles import etdrk4_step, fine_rk4, mass_matrix, rk4_step

from impactpb.robot import Robot
from impactpb.sim.kernel import RobotKernel, _kernel

B = 5
H = 1e-3
#: xArm7 posture away from its joint limits [rad]
XARM_Q0 = np.array([0.5, 0.4, -0.3, 1.2, 0.2, 1.0, 0.1])


@pytest.fixture(scope="module")
def xarm7() -> Robot:
    """xArm7 as its URDF says: damping 10, 10, 5, 5, 5, 2, 2 N·m·s/rad."""
    robot = Robot.from_example_robot_data("xarm7")
    assert np.all(robot.damping > 0)
    return robot


@pytest.fixture(scope="module")
def panda_armature(panda: Robot) -> Robot:
    """Panda with damping and rotor armature (both enter the kernel)."""
    return Robot(
        panda.model, panda.tip_frame, gravity=panda.gravity, damping=np.full(7, 0.7),
        armature=np.linspace(0.05, 0.2, 7),
    )


@pytest.fixture(scope="module")
def ur5_damped(ur5: Robot) -> Robot:
    """UR5 with damping on all joints but one (a mode with λ = 0 in the damped scheme)."""
    return Robot(ur5.model, ur5.tip_frame, gravity=ur5.gravity,
                 damping=np.array([4.0, 4.0, 2.0, 0.0, 0.3, 0.1]))


def random_batch(robot: Robot, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    n = robot.n
    return rng.uniform(-2.0, 2.0, (B, n)), rng.normal(0.0, 1.5, (B, n)), rng.normal(0, 3, (B, n))


def run_step(
    kernel: RobotKernel, q0: np.ndarray, v0: np.ndarray, tau: np.ndarray, h: float, threads: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    q1, v1, tip = np.empty_like(q0), np.empty_like(v0), np.empty((q0.shape[0], 6))
    vmax = kernel.step(q0, v0, tau, h, q1, v1, tip, threads=threads)
    return q1, v1, tip, vmax


@pytest.mark.parametrize(
    ("name", "h"),
    [("paper_robot", H), ("ur5", H), ("ur5_damped", H), ("xarm7", H), ("panda_armature", H),
     ("xarm7", 1e-5), ("xarm7", 2e-2), ("ur5_damped", 5e-2)],
)
def test_step_matches_oracle(name: str, h: float, request: pytest.FixtureRequest) -> None:
    """ETDRK4 if any damping (else RK4) vs the oracle; h spans h·λ from 1e-4 to ~300."""
    robot: Robot = request.getfixturevalue(name)
    kernel = RobotKernel(robot)
    assert kernel.n == robot.n
    oracle = etdrk4_step if np.any(robot.damping) else rk4_step
    q0, v0, tau = random_batch(robot, seed=len(name))
    q1, v1, tip, vmax = run_step(kernel, q0, v0, tau, h, threads=1)
    worst = 0.0
    for b in range(B):
        q_ref, v_ref = oracle(robot, q0[b], v0[b], tau[b], h)
        worst = max(worst, np.max(np.abs(q1[b] - q_ref)) / np.max(np.abs(q_ref)),
                    np.max(np.abs(v1[b] - v_ref)) / np.max(np.abs(v_ref)))
    print(f"{name}, h = {h:g} s: kernel vs {oracle.__name__}, max relative difference "
          f"{worst:.2e}")
    assert worst <= 1e-12
    assert vmax == np.max(np.abs(v1))
    # the thread count does not change a bit
    for threads in (2, 3):
        q2, v2, tip2, vmax2 = run_step(kernel, q0, v0, tau, h, threads=threads)
        assert np.array_equal(q1, q2) and np.array_equal(v1, v2) and np.array_equal(tip, tip2)
        assert vmax2 == vmax


def test_zero_step_is_identity(xarm7: Robot, ur5_damped: Robot) -> None:
    """h = 0 returns the start state (x̃ = 0, E(0) = I: no round-off from the modal basis)."""
    for robot in (xarm7, ur5_damped):
        q0, v0, tau = random_batch(robot, seed=5)
        q1, v1, _, _ = run_step(RobotKernel(robot), q0, v0, tau, 0.0, threads=1)
        assert np.array_equal(q1, q0)
        np.testing.assert_allclose(v1, v0, rtol=0, atol=1e-13 * np.max(np.abs(v0)))


def test_armature_enters_aba(panda_armature: Robot) -> None:
    """pin.aba (the oracle's and the kernel's) includes model.armature, as CRBA does."""
    robot = panda_armature
    q0, v0, tau = random_batch(robot, seed=3)
    data = robot.model.createData()
    for b in range(B):
        nle = pin.nonLinearEffects(robot.model, data, q0[b], v0[b])
        solve = np.linalg.solve(mass_matrix(robot, q0[b]), tau[b] - nle)
        aba = pin.aba(robot.model, data, q0[b], v0[b], tau[b])
        np.testing.assert_allclose(aba, solve, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("name", ["paper_robot", "ur5", "panda"])
def test_tip(name: str, request: pytest.FixtureRequest) -> None:
    robot: Robot = request.getfixturevalue(name)
    kernel = RobotKernel(robot)
    q0, v0, tau = random_batch(robot, seed=7)
    q1, v1, tip, _ = run_step(kernel, q0, v0, tau, H, threads=2)
    np.testing.assert_allclose(tip[:, :3], robot.tip_position(q1), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(tip[:, 3:], robot.tip_velocity(q1, v1), rtol=1e-12, atol=1e-12)
    out = np.empty((B, 6))
    kernel.tip(q0, v0, out)
    np.testing.assert_allclose(out[:, :3], robot.tip_position(q0), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out[:, 3:], robot.tip_velocity(q0, v0), rtol=1e-12, atol=1e-12)


def test_nan_is_sticky(ur5: Robot) -> None:
    kernel = RobotKernel(ur5)
    q0, v0, tau = random_batch(ur5, seed=1)
    v0[3, 2] = np.nan
    for threads in (1, 2):
        assert np.isnan(run_step(kernel, q0, v0, tau, H, threads)[3])


def test_argument_errors(ur5: Robot) -> None:
    kernel = RobotKernel(ur5)
    n = ur5.n
    q0, v0, tau = random_batch(ur5, seed=2)
    q1, v1, tip = np.empty((B, n)), np.empty((B, n)), np.empty((B, 6))

    def step(**kw: object) -> float:
        args: dict[str, object] = dict(q0=q0, v0=v0, tau=tau, h=H, q1=q1, v1=v1, tip=tip)
        args.update(kw)
        return kernel.step(**args)  # type: ignore[arg-type]

    with pytest.raises(ValueError, match=r"tau: expected shape \(B, n\) = \(5, 6\), got \(5, 3\)"):
        step(tau=np.zeros((B, 3)))
    with pytest.raises(ValueError, match=r"q0: expected shape \(B, n\) = \(B, 6\), got \(6,\)"):
        step(q0=np.zeros(n))
    with pytest.raises(ValueError, match=r"tip: expected shape \(B, 6\) = \(5, 6\), got \(5, 3\)"):
        step(tip=np.empty((B, 3)))
    with pytest.raises(ValueError, match="q1 must not share memory with q0"):
        step(q1=q0)
    with pytest.raises(ValueError, match="v1 must not share memory with v0"):
        step(v1=v0)
    with pytest.raises(ValueError, match="threads"):
        step(threads=0)
    with pytest.raises(ValueError, match="h must be finite"):
        step(h=np.nan)
    with pytest.raises(TypeError, match="q1: expected a writable C-contiguous float64 array, "
                                        "got dtype float32"):
        step(q1=np.empty((B, n), dtype=np.float32))
    with pytest.raises(TypeError, match="v0: .*non-C-contiguous"):
        step(v0=np.asfortranarray(v0))
    with pytest.raises(TypeError, match="tau: .*got list"):
        step(tau=tau.tolist())
    readonly = np.empty((B, n))
    readonly.setflags(write=False)
    with pytest.raises(TypeError, match="v1: .*read-only"):
        step(v1=readonly)
    q0_readonly = q0.copy()
    q0_readonly.setflags(write=False)
    step(q0=q0_readonly)  # inputs may be read-only
    with pytest.raises(TypeError, match="out: "):
        kernel.tip(q0, v0, np.empty((B, 6), dtype=np.int64))
    model = ur5.model.saveToString().encode()
    with pytest.raises(ValueError, match="tip_frame"):
        _kernel.Kernel(model, 10_000, np.zeros(n))
    with pytest.raises(ValueError, match="damping"):
        _kernel.Kernel(model, ur5.tip_frame_id, np.full(n, -1.0))
    with pytest.raises(ValueError, match=r"damping: expected shape \(n,\) = \(6,\), got \(5,\)"):
        _kernel.Kernel(model, ur5.tip_frame_id, np.zeros(n - 1))


def test_xarm7_stable_and_dissipative(xarm7: Robot) -> None:
    """τ = 0, gravity, 5 s at 1 kHz: no NaN, KE + PE never rises beyond round-off."""
    kernel = RobotKernel(xarm7)
    n = xarm7.n
    q, v = XARM_Q0.reshape(1, n).copy(), np.zeros((1, n))
    q1, v1, tip, tau = np.empty_like(q), np.empty_like(v), np.empty((1, 6)), np.zeros((1, n))
    model, data = xarm7.model, xarm7.model.createData()

    def energy(qq: np.ndarray, vv: np.ndarray) -> float:
        return float(pin.computeKineticEnergy(model, data, qq, vv)
                     + pin.computePotentialEnergy(model, data, qq))

    e0 = energy(q[0], v[0])
    energies = [e0]
    for _ in range(5000):
        vmax = kernel.step(q, v, tau, H, q1, v1, tip)
        assert np.isfinite(vmax)
        q, q1, v, v1 = q1, q, v1, v
        energies.append(energy(q[0], v[0]))
    e = np.array(energies)
    scale = np.max(np.abs(e))
    rise = np.max(np.diff(e)) / scale
    print(f"xArm7 5 s: E0 = {e0:.6f} J, E(5 s) = {e[-1]:.6f} J, "
          f"max step-to-step rise {rise:.2e} of max|E| = {scale:.3f} J")
    assert rise <= 1e-9


def xarm7_run(kernel: RobotKernel, v0: np.ndarray, h: float, duration: float) -> np.ndarray:
    """q after ``duration`` [s] of free fall (τ = 0) from (XARM_Q0, v0) in kernel steps h."""
    n = kernel.n
    q, v = XARM_Q0.reshape(1, n).copy(), v0.reshape(1, n).copy()
    q1, v1, tip, tau = np.empty_like(q), np.empty_like(v), np.empty((1, 6)), np.zeros((1, n))
    for _ in range(int(round(duration / h))):
        kernel.step(q, v, tau, h, q1, v1, tip)
        q, q1, v, v1 = q1, q, v1, v
    return q[0]


def test_xarm7_accuracy_vs_fine_rk4(xarm7: Robot) -> None:
    """1 s at h = 2, 1, 0.5, 0.25 ms against plain RK4 of the damped dynamics at h = 10 µs.

    The stiff wrist joint 7 (h·λ ≈ 14.5 for the largest eigenvalue λ of M⁻¹D at 1 ms) drifts
    quasi-statically at a/λ; ETDRK4 is exact for constant forcing, so it gets that drift
    right, where the former Strang splitting was off by z / (2 sinh(z/2)), z = hλ. Measured:
    ETDRK4 3.3e-8, 2.4e-9, 2.1e-9, 4.9e-10 rad (Strang: 1.8e-3, 8.1e-4, 3.2e-4, 1.1e-4); the
    reference itself is good to ~4e-14 rad (vs 5 µs). Between 2 and 0.5 ms the error of
    joint 1 changes sign (hence the small ratio 1 → 0.5 ms); towards 0.125 ms it tends to
    fourth order (ratio 8.5 from 0.25 ms).
    """
    kernel = RobotKernel(xarm7)
    v0 = np.linspace(-0.5, 0.5, xarm7.n)
    q_ref, _ = fine_rk4(xarm7, XARM_Q0, v0, np.zeros(xarm7.n), duration=1.0, h=1e-5)
    steps = (2e-3, 1e-3, 5e-4, 2.5e-4)
    errors = [float(np.max(np.abs(xarm7_run(kernel, v0, h, 1.0) - q_ref))) for h in steps]
    print("xArm7 1 s: max |q - q_ref| = " + ", ".join(
        f"{e:.2e} rad (h = {h * 1e3:g} ms)" for e, h in zip(errors, steps)))
    assert errors[1] <= 1e-4  # the target at 1 kHz; achieved with a factor ~4e4 to spare
    assert errors[1] <= 1e-8
    assert all(fine < coarse for coarse, fine in zip(errors, errors[1:]))  # shrinks with h
    assert errors[3] <= errors[0] / 16


def test_stiff_pendulum_relaxes_to_quasi_static(pendulum: Robot) -> None:
    """Damping 1e3 N·m·s/rad on J = 1/12 kg·m² at h = 10 ms (h·d/J = 120): no blow-up.

    After the fast mode (time constant J/d ≈ 83 µs) has died out within the first step, the
    velocity is the quasi-static drift q̇ = −g(q)/d (g(q): the gravity torque) to 1e-6.
    """
    d = 1e3
    robot = Robot(pendulum.model, pendulum.tip_frame, gravity=pendulum.gravity, damping=(d,))
    kernel = RobotKernel(robot)
    data = robot.model.createData()
    q, v = np.array([[0.3]]), np.array([[2.0]])  # 0.3 rad above horizontal, swinging up fast
    q1, v1, tip, tau = np.empty_like(q), np.empty_like(v), np.empty((1, 6)), np.zeros((1, 1))
    rel = []  # |v / drift − 1| after each step
    for _ in range(100):  # 1 s
        assert np.isfinite(kernel.step(q, v, tau, 1e-2, q1, v1, tip))
        q, q1, v, v1 = q1, q, v1, v
        drift = -float(pin.computeGeneralizedGravity(robot.model, data, q[0])[0]) / d
        rel.append(abs(float(v[0, 0]) / drift - 1.0))
    worst = max(rel[2:])
    print(f"stiff pendulum: q(1 s) = {q[0, 0]:.6f} rad, v = {v[0, 0]:.6e} rad/s, "
          f"max |v / drift - 1| from step 3 on = {worst:.2e}")
    assert worst <= 1e-6
    assert -np.pi / 2 < q[0, 0] < 0.3  # creeping down, never past the bottom
