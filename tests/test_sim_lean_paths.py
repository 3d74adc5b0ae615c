"""The simulator's lean per-tick paths give the numbers of the general ones, bit for bit.

Issue 7 (performance): the B = 1 hot path uses the native step + tip gap, the reference's
``evaluate_stacked``, the controllers' ``torque_unchecked`` and a lean single-state impact
law; the batch uses a one-test divergence check and a load-robust thread default. None of
it may change a result.
"""

from __future__ import annotations

import numpy as np
import pytest

from impactpb.control import PassivityPD, RepetitiveController, ZeroTorque
from impactpb.control.base import torque_function
from impactpb.impact import ImpactLaw
from impactpb.reference import CubicImpactReference, design_cubic_reference
from impactpb.robot import Robot, default_threads
from impactpb.sim import InitialState, Plant, SimSettings, native, simulate
from impactpb.sim.integrate import SingleRK4, StateBuffer, ThreadTuner
from impactpb.sim.kinematics import TipGap
from impactpb.surfaces import Plane, Sphere

WALL = Plane((-0.2, 0.0, 0.0), (1.0, 0.0, 0.0))


def _reference() -> CubicImpactReference:
    return CubicImpactReference([-1.2, -1.7], [0.4, -0.9], [-1.1, 2.3], 1.0, 0.3)


@pytest.mark.parametrize("surface", [Plane((-0.2, 0.1, 0.3), (1.0, 0.3, -0.2)),
                                     Sphere((0.1, 0.2, 0.3), 0.4)])
@pytest.mark.parametrize("arm", ["paper", "ur5"])
def test_native_gap_is_bitwise_tipgap(arm: str, surface: object, paper_robot: Robot,
                                      ur5: Robot) -> None:
    if not native.available():
        pytest.fail(f"native back end {native.backend()}")
    robot = paper_robot if arm == "paper" else ur5
    n = robot.n
    nat = native.NativeRK4(robot, surface)  # type: ignore[arg-type]
    gap = TipGap(robot, surface)  # type: ignore[arg-type]
    rk4 = SingleRK4(robot)
    rng = np.random.default_rng(3)
    b0, b1, c0, c1 = (StateBuffer(n) for _ in range(4))
    for _ in range(200):
        q, v, tau = rng.uniform(-3, 3, n), rng.normal(0, 3, n), rng.normal(0, 5, n)
        h = float(rng.uniform(1e-5, 2e-3))
        b0.q[:], b0.v[:] = q, v
        c0.q[:], c0.v[:] = q, v
        rk4.step(b0, tau, h, b1)
        f, fd = nat.step_gap(c0, tau, h, c1)
        np.testing.assert_array_equal(c1.x, b1.x)
        assert (f, fd) == gap(b1.q, b1.v)
        assert nat.gap(c1) == (f, fd)


def test_reference_batch_rows_are_bitwise_single_evaluations() -> None:
    ref = _reference()
    phases = np.array([-1e-10, 0.0, 1e-3, 0.3337, 0.5, 0.999, 1.0, 1.2, 1.3, 1.31, 5.0])
    q, v, a = ref.evaluate(phases)
    for i, s in enumerate(phases):
        q1, v1, a1 = ref.evaluate(float(s))
        np.testing.assert_array_equal(q[i], q1)
        np.testing.assert_array_equal(v[i], v1)
        np.testing.assert_array_equal(a[i], a1)
        np.testing.assert_array_equal(ref.evaluate_stacked(float(s)), np.concatenate((q1, v1, a1)))
        qs, vs, as_ = ref.evaluate(phases[i : i + 1])  # the (1,) path
        np.testing.assert_array_equal(qs[0], q1)
        np.testing.assert_array_equal(vs[0], v1)
        np.testing.assert_array_equal(as_[0], a1)
    # held beyond Td + Ts with zero velocity and acceleration
    np.testing.assert_array_equal(q[-1], q[-3])
    assert not v[-1].any() and not a[-1].any()
    # the simulator's lean batch path: q_r, q̇_r only, the same bits (new arrays each call)
    many = np.concatenate((phases, np.random.default_rng(2).uniform(0.0, 2.0, 1000)))
    qb, vb, _ = ref.evaluate(many)
    ql, vl = ref.evaluate_batch_qv(many)
    np.testing.assert_array_equal(ql, qb)
    np.testing.assert_array_equal(vl, vb)
    ql2, _ = ref.evaluate_batch_qv(many[:5])
    assert not np.shares_memory(ql, ql2)


@pytest.mark.parametrize("gains", ["diagonal", "matrix"])
def test_pd_torque_unchecked_is_bitwise_torque(gains: str) -> None:
    kv = [5.0, 2.0] if gains == "diagonal" else [[5.0, 0.5], [0.5, 2.0]]
    pd = PassivityPD(kv, [25.0, 4.0])
    rng = np.random.default_rng(0)
    for b in (1, 7):
        s = rng.uniform(0, 1, b)
        q, v, q_d, v_d = (rng.normal(0, 2, (b, 2)) for _ in range(4))
        expected = pd.torque(s, q, v, q_d, v_d)
        np.testing.assert_array_equal(pd.torque_unchecked(s, q, v, q_d, v_d), expected)
        out = np.empty((b, 2))
        assert pd.torque_unchecked(s, q, v, q_d, v_d, out) is out
        np.testing.assert_array_equal(out, expected)
        # −(K_v Δq̇ + K_p Δq), the formula of eq. (20) as written
        np.testing.assert_array_equal(
            expected, -(pd.kv.apply(v - v_d) + pd.kp.apply(q - q_d))
        )


def test_repetitive_single_path_is_bitwise_the_batched_path() -> None:
    """A batch of one (scalar memory path) equals row 0 of a batch of two."""
    dt = 1e-3
    one = RepetitiveController([5.0, 2.0], [25.0, 4.0], 5.0, 1.0, dt, 1.3)
    two = RepetitiveController([5.0, 2.0], [25.0, 4.0], 5.0, 1.0, dt, 1.3)
    one.reset(1)
    two.reset(2)
    rng = np.random.default_rng(1)
    t_last = 0.0
    for k in range(2600):
        t = k * dt
        s = t - t_last
        q, v, q_d, v_d = (rng.normal(0, 1, (2, 2)) for _ in range(4))
        phases = np.array([s, s + 0.1])
        tau2 = two.torque(phases, q, v, q_d, v_d)
        tau1 = one.torque(phases[:1], q[:1], v[:1], q_d[:1], v_d[:1])
        np.testing.assert_array_equal(tau1[0], tau2[0])
        if k in (900, 2000):  # impacts off the tick grid
            t_last = t + 0.37 * dt
            one.end_cycle(np.array([0]), np.array([t_last - (0.0 if k == 900 else 0.9 + 0.37e-3)]))
            two.end_cycle(np.array([0]), np.array([t_last - (0.0 if k == 900 else 0.9 + 0.37e-3)]))
    np.testing.assert_array_equal(one.memory[0], two.memory[0])
    # beyond the horizon: no feedforward, nothing recorded
    tau = one.torque(np.array([5.0]), q[:1], v[:1], q_d[:1], v_d[:1])
    np.testing.assert_array_equal(tau, one._pd.torque(np.array([5.0]), q[:1], v[:1], q_d[:1],
                                                      v_d[:1]))


def test_torque_function_respects_an_overridden_torque() -> None:
    class Louder(PassivityPD):
        def torque(self, s, q, v, q_d, v_d):  # type: ignore[no-untyped-def]
            return 2.0 * super().torque(s, q, v, q_d, v_d)

    pd = PassivityPD([1.0], [1.0])
    assert torque_function(pd).__name__ == "torque_unchecked"
    assert torque_function(ZeroTorque(1)).__name__ == "torque_unchecked"
    assert torque_function(Louder([1.0], [1.0])).__name__ == "torque"


def test_single_impact_is_bitwise_a_batch_row(paper_robot: Robot) -> None:
    law = ImpactLaw(paper_robot, WALL, 0.5)
    q = paper_robot.inverse_kinematics(np.array([-0.2, -0.3, 0.0]), np.array([-1.4, -1.7]))
    v = np.array([-1.0, 0.7])
    one = law.apply(q, v)
    batch = law.apply(np.stack([q, q]), np.stack([v, 2 * v]))
    np.testing.assert_array_equal(one.v_post, batch.v_post[0])
    for name in ("impulse", "ke_pre", "ke_post", "normal_speed_pre", "normal_speed_post"):
        assert getattr(one, name) == np.asarray(getattr(batch, name))[0], name


def test_trajectory_records_the_backend(paper_robot: Robot) -> None:
    ref = _reference()
    traj = simulate(Plant(paper_robot, WALL, 0.5), PassivityPD([5.0, 2.0], [25.0, 4.0]), ref,
                    InitialState.from_errors(ref, [0.1, 0.1], [0.0, 0.0]),
                    SimSettings(duration=0.05))
    assert traj.meta["rk4_backend"] == native.backend()


def test_default_threads_and_the_tuner() -> None:
    import os

    assert default_threads(16) == 1
    assert default_threads(1 << 20) == len(os.sched_getaffinity(0))
    tuner = ThreadTuner(2)
    # the multi-threaded option is 10x slower: the tuner moves to 1 thread and stays
    for _ in range(5000):
        tuner.record(10.0 if tuner.current == 2 else 1.0)
    assert tuner.current == 1 and tuner.switches == 1
    assert tuner.calls[2] < 0.01 * tuner.calls[1]
    # the load goes away (2 threads now 2x faster): it switches back at a later probe
    for _ in range(10000):
        tuner.record(0.5 if tuner.current == 2 else 1.0)
    assert tuner.current == 2 and tuner.switches == 2


def test_adaptive_threads_do_not_change_results(paper_robot: Robot) -> None:
    ref = _reference()
    rng = np.random.default_rng(2)
    dq, ddq = rng.uniform(0.05, 0.2, (256, 2)), rng.uniform(-1, 1, (256, 2))
    runs = [
        simulate(Plant(paper_robot, WALL, 0.5), PassivityPD([5.0, 2.0], [25.0, 4.0]), ref,
                 InitialState.from_errors(ref, dq, ddq), SimSettings(duration=0.3, threads=th))
        for th in (None, 1)
    ]
    for name in ("q", "v", "tau"):
        np.testing.assert_array_equal(getattr(runs[0], name), getattr(runs[1], name))


def test_reference_scalar_paths_agree_for_small_and_large_arms() -> None:
    """Python-float Horner (few joints) and numpy Horner give the same bits."""
    rng = np.random.default_rng(5)
    for n in (1, 4, 5, 7):
        ref = CubicImpactReference(rng.normal(0, 1, n), rng.normal(0, 1, n),
                                   rng.normal(0, 1, n), 0.9, 0.4)
        phases = rng.uniform(0, 1.5, 50)
        q, v, a = ref.evaluate(phases)
        rows, ref._rows = ref._rows, None  # force the numpy scalar path
        for i, s in enumerate(phases):
            numpy_path = ref.evaluate_stacked(float(s))
            ref._rows = rows
            np.testing.assert_array_equal(ref.evaluate_stacked(float(s)), numpy_path)
            np.testing.assert_array_equal(numpy_path, np.concatenate((q[i], v[i], a[i])))
            ref._rows = None
        ref._rows = rows


@pytest.mark.parametrize("controller", ["pd", "repetitive"])
def test_numpy_fallback_matches_the_native_back_end(
    controller: str, paper_robot: Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The whole run, with impacts, is the same with and without the native extension.

    Bit for bit up to the first impact (RK4 step, tip gap and event location are bitwise
    the numpy ones); the impact law runs in C++ with the native back end
    (:class:`impactpb.sim.native.NativeImpact`, Cholesky by Eigen instead of LAPACK), so
    from the first impact on the runs agree to round-off.
    """
    if not native.available():
        pytest.fail(f"native back end {native.backend()}")
    ref = design_cubic_reference(paper_robot, WALL, [-0.2, -0.3, 0.0], [-0.7, 0.0, 0.0], 1.0,
                                 0.3, [-1.4, -1.9], 0.5).reference

    def run() -> object:
        ctrl = (PassivityPD([5.0, 2.0], [25.0, 4.0]) if controller == "pd" else
                RepetitiveController([5.0, 2.0], [25.0, 4.0], 5.0, 1.0, 1e-3, 1.3))
        return simulate(Plant(paper_robot, WALL, 0.5), ctrl, ref,
                        InitialState.from_errors(ref, [0.2 * np.pi] * 2, [np.pi, 2 * np.pi]),
                        SimSettings(duration=2.5))

    fast = run()
    monkeypatch.setattr(native, "load", lambda: None)
    assert not native.available()
    slow = run()
    assert fast.meta["rk4_backend"] == "native"  # type: ignore[attr-defined]
    assert slow.meta["rk4_backend"].startswith("numpy")  # type: ignore[attr-defined]
    assert fast.n_impacts >= 2  # type: ignore[attr-defined]
    np.testing.assert_array_equal(fast.t, slow.t)  # type: ignore[attr-defined]
    before = fast.t < fast.impact_t[0]  # type: ignore[attr-defined]
    assert before.sum() > 100
    for name in ("q", "v", "tau", "q_d", "v_d", "sdf"):
        a, b = getattr(fast, name), getattr(slow, name)
        np.testing.assert_array_equal(a[before], b[before], err_msg=name)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-11, err_msg=name)
    assert fast.n_impacts == slow.n_impacts  # type: ignore[attr-defined]
    for name in ("impact_t", "impact_v_post"):
        np.testing.assert_allclose(getattr(fast, name), getattr(slow, name), rtol=0,
                                   atol=1e-11, err_msg=name)
