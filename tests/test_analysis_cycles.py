"""The per-cycle table, V2 (34) with both integrals, c12 (31), the batch guard.

Synthetic logs with a known applied feedforward: the integrals of (34) are checked against
a direct evaluation of their definition (the memory at phase σ is what the earliest later
cycle reaching σ applied there, else what the latest earlier one did, else 0).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from impactpb import analysis
from impactpb.errors import ConfigError, InputError

DT = 0.01
IMPACTS = np.array([1.0, 1.8, 2.9])  # T = 1.0, 0.8, 1.1, then 0.6 s of an unfinished cycle
T_END = 3.5
LEVELS = np.array([0.0, 1.0, 2.0, 3.0])  # the feedforward each cycle applies [N·m]


class _Ref:
    period = 1.0
    overrun = 0.3

    def evaluate(self, s):  # type: ignore[no-untyped-def]
        s = np.asarray(s, dtype=float)
        z = np.zeros((*s.shape, 1))
        return z, z, z


class _Robot:
    """u_d = constant ``ud`` (inverse dynamics of the stand-in reference)."""

    def __init__(self, ud: float) -> None:
        self.ud = ud

    def inverse_dynamics(self, q, v, a):  # type: ignore[no-untyped-def]
        return np.full(np.shape(q), self.ud)

    def mass_matrix(self, q):  # type: ignore[no-untyped-def]
        return np.ones((len(np.atleast_2d(q)), 1, 1))


def _log() -> SimpleNamespace:
    """One joint, zero error, ticks every DT with the cycle's feedforward as torque."""
    t = np.round(np.arange(0.0, T_END + 1e-9, DT), 10)
    cycle = np.searchsorted(IMPACTS, t, side="left")
    tau = LEVELS[cycle][:, None]
    z = np.zeros((len(t), 1))
    return SimpleNamespace(t=t, q=z, v=z, q_d=z, v_d=z, tau=tau,
                           phase=t - np.concatenate([[0.0], IMPACTS])[cycle],
                           impact_t=IMPACTS, impact_q=np.zeros((3, 1)),
                           impact_v_pre=np.zeros((3, 1)), impact_v_post=np.zeros((3, 1)),
                           cycle_times=np.diff(np.concatenate([[0.0], IMPACTS])))


def _oracle_stored(c: int, ud: float, beta: float) -> float:
    """½ ∫₀^{1.3} (M_c(σ) − u_d)² / β dσ from the definition, on the grid k·DT
    (trapezoid: the memory jumps at grid points, which take the value of the cycle that
    reaches them)."""
    reach = np.array([1.0, 0.8, 1.1, 0.6])
    values = []
    for sigma in np.arange(0.0, 1.3 + 1e-9, DT):
        later = [k for k in range(c, 4) if reach[k] >= sigma - 1e-12]
        earlier = [k for k in range(c) if reach[k] >= sigma - 1e-12]
        u = LEVELS[later[0]] if later else (LEVELS[earlier[-1]] if earlier else 0.0)
        values.append(0.5 * (u - ud) ** 2 / beta)
    y = np.array(values)
    return float(np.sum(0.5 * (y[1:] + y[:-1])) * DT)


@pytest.mark.parametrize("ud", [0.0, 0.7])
def test_both_integrals_of_34_per_cycle(ud: float) -> None:
    beta = 2.0
    terms = analysis.feedforward_terms(_Robot(ud), _log(), _Ref(), 0.0, 0.0, beta)
    np.testing.assert_allclose(terms.starts, [0.0, 1.0, 1.8, 2.9])
    np.testing.assert_array_equal(terms.complete, [True, True, True, False])
    np.testing.assert_allclose(terms.dt, DT)
    for c, reach in enumerate([1.0, 0.8, 1.1, 0.6]):
        want = 0.5 * (LEVELS[c] - ud) ** 2 / beta * reach  # a constant: exact
        np.testing.assert_allclose(terms.applied[c], want, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(terms.stored[c], _oracle_stored(c, ud, beta), rtol=1e-9)
    np.testing.assert_allclose(terms.peak, LEVELS)
    np.testing.assert_allclose(terms.desired_peak, abs(ud))


SMOOTH_IMPACTS = np.array([0.4537, 0.8921, 1.3303])  # off the tick grid: ticks lag them


def _smooth_u(s: np.ndarray) -> np.ndarray:
    """A feedforward [N·m] as steep after the impact as the learned ones (30 ms decay)."""
    return 1.0 + 4.0 * np.exp(-s / 0.03) + 0.5 * s


def _smooth_log(dt: float) -> SimpleNamespace:
    """One joint, zero error, ticks every ``dt`` applying ``_smooth_u`` of their phase."""
    t = np.arange(round(1.7 / dt) + 1) * dt
    cycle = np.searchsorted(SMOOTH_IMPACTS, t, side="left")
    phase = t - np.concatenate([[0.0], SMOOTH_IMPACTS])[cycle]
    z = np.zeros((len(t), 1))
    return SimpleNamespace(t=t, q=z, v=z, q_d=z, v_d=z, tau=_smooth_u(phase)[:, None],
                           phase=phase, impact_t=SMOOTH_IMPACTS, impact_q=np.zeros((3, 1)),
                           impact_v_pre=np.zeros((3, 1)), impact_v_post=np.zeros((3, 1)),
                           cycle_times=np.diff(np.concatenate([[0.0], SMOOTH_IMPACTS])))


def test_the_integrals_of_34_are_second_order_in_the_control_period() -> None:
    """A smooth, steep feedforward sampled by ticks that lag each impact: the applied
    integral ½ ∫₀^{T_c} (u − u_d)² / β against a 10⁻⁶ s trapezoid of the same function. The
    error falls as dt² (halving dt divides it by 3.3-3.7 here); holding the first tick's
    value back to phase 0 with whole-dt grid weights is first order (a ratio of 2.0, and
    errors 35-110 times larger at these dt)."""
    ud, beta = 0.7, 2.0
    lengths = np.diff(np.concatenate([[0.0], SMOOTH_IMPACTS, [1.7]]))

    def exact(length: float) -> float:
        s = np.linspace(0.0, length, round(length / 1e-6) + 1)
        y = 0.5 * (_smooth_u(s) - ud) ** 2 / beta
        return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(s)))

    want = np.array([exact(length) for length in lengths])
    errors = []
    for dt in (0.002, 0.001, 0.0005):
        terms = analysis.feedforward_terms(_Robot(ud), _smooth_log(dt), _Ref(), 0.0, 0.0, beta)
        np.testing.assert_allclose(terms.reach, lengths, atol=1e-12)
        errors.append(np.max(np.abs(terms.applied - want)))
    assert errors[2] < 5e-4 * np.min(want), errors  # the former rule: 1.1e-3, ratio 2
    assert errors[0] / errors[1] > 3.0 and errors[1] / errors[2] > 3.0, errors


def test_beta_weighs_the_integrals_as_its_inverse() -> None:
    log = _log()
    scalar = analysis.feedforward_terms(_Robot(0.3), log, _Ref(), 0.0, 0.0, 2.0)
    matrix = analysis.feedforward_terms(_Robot(0.3), log, _Ref(), 0.0, 0.0, [[2.0]])
    np.testing.assert_allclose(matrix.stored, scalar.stored, rtol=1e-14)
    half = analysis.feedforward_terms(_Robot(0.3), log, _Ref(), 0.0, 0.0, 4.0)
    np.testing.assert_allclose(half.applied, 0.5 * scalar.applied, rtol=1e-14)
    with pytest.raises(ConfigError, match="controller.beta"):
        analysis.feedforward_terms(_Robot(0.3), log, _Ref(), 0.0, 0.0, 0.0)


def test_lyapunov_v2_along_the_run_adds_the_stored_memory() -> None:
    log = _log()
    robot, beta = _Robot(0.5), 2.0
    v2 = analysis.lyapunov_v2(robot, log, _Ref(), 0.0, 0.0, 1.0, beta)
    terms = analysis.feedforward_terms(robot, log, _Ref(), 0.0, 0.0, beta)
    # V = 0 (no error): at each cycle start, V2 = first integral + stored memory
    for c, start in enumerate(terms.starts):
        row = int(np.searchsorted(log.t, start + 1e-9))  # first tick of cycle c
        stored = terms.stored[c]
        assert v2[row] >= stored
        # the first integral at the start is what the cycle applies (trapezoid vs grid sum)
        if terms.complete[c]:
            np.testing.assert_allclose(v2[row] - stored, terms.applied[c], rtol=0.05)


def test_cycle_table_rows_and_rises(paper_robot) -> None:  # type: ignore[no-untyped-def]
    log = _log()
    log.impact_v_post = np.array([[0.3, 0.0], [0.1, 0.0], [0.2, 0.0]])[:, :1]
    table = analysis.cycle_table(_Robot(0.0), log, _Ref(), 1.0, 1.0, 1.0, 2.0, "repetitive")
    assert [r.index for r in table.rows] == [1, 2, 3]
    np.testing.assert_allclose([r.cycle_time for r in table.rows], [1.0, 0.8, 1.1])
    # V = ½ Δq̇ᵀ R Δq̇ with R = 1: V(t_si⁺) = 0.045, 0.005, 0.02 after V(0) = 0
    np.testing.assert_allclose([r.v_post for r in table.rows], [0.045, 0.005, 0.02])
    assert (table.v_rises, table.v_compared) == (2, 3)  # 0 → 0.045 and 0.005 → 0.02
    assert table.rows[-1].v2_post is None  # its successor is unfinished
    assert table.contraction is None  # (31) is the PD's
    np.testing.assert_allclose([r.feedforward_peak for r in table.rows], LEVELS[:3])


def test_velocity_error_window_after_the_impact() -> None:
    log = _log()
    dv = np.zeros((len(log.t), 1))
    phase = log.phase
    dv[(phase < 0.03) & (log.t > 1.0)] = 2.0  # a post-impact spike, then a small error
    dv[(phase > 0.3) & (phase < 0.4)] = 0.1
    log.v = dv
    table = analysis.cycle_table(_Robot(0.0), log, _Ref(), 1.0, 1.0, 1.0, None, "pd",
                                 window=0.05)
    np.testing.assert_allclose([r.max_abs_dv for r in table.rows], [0.1, 2.0, 2.0])
    np.testing.assert_allclose([r.max_abs_dv_late for r in table.rows], [0.1, 0.1, 0.1])
    assert table.v2_initial is None and table.v2_compared == 0


def test_contraction_estimate_where_31_applies() -> None:
    v = [10.0]
    for _ in range(8):
        v.append(0.5 * v[-1] + 1.0)
    est = analysis.contraction_estimate(v, applies=True)
    assert est is not None
    np.testing.assert_allclose([est.c12, est.c13], [0.5, 1.0], rtol=1e-10)
    assert est.cycles == 8
    noisy = np.array(v) + np.array([0, 0.1, -0.1, 0.05, 0, 0.02, -0.03, 0, 0.01])
    est = analysis.contraction_estimate(noisy, applies=True)
    assert est is not None
    assert np.all(noisy[1:] <= est.c12 * noisy[:-1] + est.c13 + 1e-12)  # (31) holds
    assert analysis.contraction_estimate(v, applies=False) is None
    assert analysis.rises([1.0, 2.0, np.nan, 1.5, 1.6]) == (2, 3)


def _batch() -> SimpleNamespace:
    z = np.zeros((3, 5, 2))
    return SimpleNamespace(is_batch=True, t=np.arange(5.0), q=z, v=z, q_d=z, v_d=z, tau=z,
                           phase=np.zeros((3, 5)), impact_t=np.ones((3, 1)),
                           impact_q=np.zeros((3, 1, 2)), impact_v_post=np.zeros((3, 1, 2)),
                           cycle_times=np.ones((3, 1)))


@pytest.mark.parametrize("call", [
    lambda tr: analysis.tracking_errors(tr),
    lambda tr: analysis.max_abs_error(tr, 0.0),
    lambda tr: analysis.max_error_per_second(tr),
    lambda tr: analysis.lyapunov_v_trajectory(_Robot(0.0), tr, 1.0, 1.0, 1.0),
    lambda tr: analysis.lyapunov_at_impacts(_Robot(0.0), tr, _Ref(), 1.0, 1.0, 1.0),
    lambda tr: analysis.feedforward_from_log(tr, 1.0, 1.0),
    lambda tr: analysis.desired_torque(_Robot(0.0), tr, _Ref()),
    lambda tr: analysis.lyapunov_v2(_Robot(0.0), tr, _Ref(), 1.0, 1.0, 1.0, 1.0),
    lambda tr: analysis.feedforward_terms(_Robot(0.0), tr, _Ref(), 1.0, 1.0, 1.0),
    lambda tr: analysis.cycle_table(_Robot(0.0), tr, _Ref(), 1.0, 1.0, 1.0, 1.0),
    lambda tr: analysis.cycle_statistics(tr.cycle_times, 1.0, 0.3),
    lambda tr: analysis.lyapunov_v(_Robot(0.0), tr.q, tr.q, tr.q, 1.0, 1.0, 1.0),
])
def test_every_analysis_function_refuses_a_batch(call) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(analysis.BatchTrajectoryError, match=r"traj\.robot\(i\)") as err:
        call(_batch())
    assert isinstance(err.value, InputError) and err.value.robots == 3
