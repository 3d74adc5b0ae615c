"""Diagnostics: V (21), cycle statistics (19), feedforward recovery, error windows."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from impactpb import analysis


class _LineReference:
    """q_r(s) = q0 + w s (a stand-in reference with known derivatives)."""

    period = 1.0
    overrun = 0.3

    def __init__(self, q0: np.ndarray, w: np.ndarray) -> None:
        self.q0, self.w = q0, w

    def evaluate(self, s):  # type: ignore[no-untyped-def]
        s = np.asarray(s, dtype=float)
        q = self.q0 + np.multiply.outer(s, self.w)
        v = np.broadcast_to(self.w, q.shape).copy()
        return q, v, np.zeros_like(q)


def _fake_trajectory(n: int = 2, rows: int = 2001) -> SimpleNamespace:
    t = np.linspace(0.0, 4.0, rows)
    q_d = np.stack([np.sin(t + j) for j in range(n)], axis=1)
    v_d = np.stack([np.cos(t + j) for j in range(n)], axis=1)
    err = np.exp(-t)[:, None] * np.array([0.3, -0.2])[:n]
    return SimpleNamespace(
        t=t,
        q=q_d + err,
        v=v_d - err,
        q_d=q_d,
        v_d=v_d,
        tau=np.zeros((rows, n)),
        phase=np.mod(t, 1.0),
        impact_t=np.array([1.0, 2.05, 2.95, 4.0]),
        impact_q=np.zeros((4, n)),
        impact_v_pre=np.zeros((4, n)),
        impact_v_post=np.zeros((4, n)),
        cycle_times=np.array([1.0, 1.05, 0.9, 1.05]),
    )


def test_lyapunov_v_matches_eq21(paper_robot) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(0)
    q = rng.uniform(-2, 2, (7, 2))
    dq = rng.normal(size=(7, 2))
    ddq = rng.normal(size=(7, 2))
    kp, kv, alpha = np.array([25.0, 4.0]), np.array([5.0, 2.0]), 5.0
    got = analysis.lyapunov_v(paper_robot, q, dq, ddq, kp, kv, alpha)
    for i in range(7):
        m = paper_robot.mass_matrix(q[i])
        k = np.diag(kp) + alpha * np.diag(kv)
        want = 0.5 * ddq[i] @ m @ ddq[i] + 0.5 * dq[i] @ k @ dq[i] + alpha * ddq[i] @ m @ dq[i]
        assert got[i] == pytest.approx(want, rel=1e-13)


def test_lyapunov_v_is_zero_on_the_reference(paper_robot) -> None:  # type: ignore[no-untyped-def]
    q = np.array([[0.3, 0.4]])
    zero = np.zeros((1, 2))
    assert analysis.lyapunov_v(paper_robot, q, zero, zero, 25.0, 5.0, 5.0)[0] == 0.0


def test_impact_lyapunov_uses_reference_start(paper_robot) -> None:  # type: ignore[no-untyped-def]
    ref = _LineReference(np.array([0.1, 0.2]), np.array([1.0, -1.0]))
    traj = _fake_trajectory()
    traj.impact_q = np.array([[0.1, 0.2], [0.2, 0.2], [0.1, 0.3], [0.1, 0.2]])
    traj.impact_v_post = np.array([[1.0, -1.0], [1.5, -1.0], [1.0, -1.2], [1.0, -1.0]])
    out = analysis.lyapunov_at_impacts(paper_robot, traj, ref, 25.0, 5.0, 1.0)
    assert out.v_post[0] == 0.0 and out.v_post[3] == 0.0  # exactly on q_r(0), q̇_r(0)
    assert out.v_post[1] > 0 and out.v_post[2] > 0
    assert out.contraction[2] == 0.0  # V went from positive to zero
    np.testing.assert_allclose(out.contraction[1], out.v_post[2] / out.v_post[1])


def test_cycle_statistics_counts_assumption_19() -> None:
    stats = analysis.cycle_statistics([1.0, 1.35, 0.69, 1.0, 1.005, 0.995], 1.0, 0.3, last=3)
    assert stats.outside_assumption_19 == 2
    assert stats.last_relative_deviation == pytest.approx(0.005)


def test_error_windows() -> None:
    traj = _fake_trajectory()
    assert analysis.max_abs_error(traj, 0.0) == pytest.approx(0.3)
    assert analysis.max_abs_error(traj, 3.0) == pytest.approx(0.3 * np.exp(-3.0))
    per_second = analysis.max_error_per_second(traj)
    assert per_second.shape == (4,)
    assert np.all(np.diff(per_second) < 0)
    assert np.isnan(analysis.max_abs_error(traj, 10.0))


def test_feedforward_recovered_from_log() -> None:
    traj = _fake_trajectory()
    kp, kv = np.array([25.0, 4.0]), np.array([[5.0, 0.5], [0.5, 2.0]])
    u = np.stack([np.sin(3 * traj.t), np.cos(2 * traj.t)], axis=1)
    dq, ddq = traj.q - traj.q_d, traj.v - traj.v_d
    traj.tau = -ddq @ kv.T - dq * kp + u  # eq. (32)
    np.testing.assert_allclose(analysis.feedforward_from_log(traj, kp, kv), u, atol=1e-13)


def test_gain_matrix_forms() -> None:
    np.testing.assert_array_equal(analysis.gain_matrix(2.0, 2), 2.0 * np.eye(2))
    np.testing.assert_array_equal(analysis.gain_matrix([1.0, 3.0], 2), np.diag([1.0, 3.0]))
