"""Tests of the per-joint learning gain β (33)-(35) and the gains derived from the arm.

docs/gains.md gives the rule; impactpb.config.gains_from_arm derives it,
impactpb.config.gain_margins checks it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from impactpb import analysis
from impactpb.config import load_experiment
from impactpb.config.gain_margins import (
    check_sampled_stability,
    gain_margins,
    lowest_stable_rate,
    spectral_radius,
)
from impactpb.config.gains_from_arm import (
    LEARNING_FRACTION,
    NYQUIST_GROWTH,
    PD_BOUND,
    InertiaAlongReference,
    derive_gains,
)
from impactpb.control import RepetitiveController
from impactpb.errors import ConfigError
from impactpb.sim import SimSettings
from impactpb.sim.native_ticks import native_plan

AUTO = ["controller.kv=null", "controller.kp=null", "controller.alpha=null",
        "controller.beta=null"]


def _inertia(diag: list[float], off: float = 0.0,
             damping: list[float] | None = None) -> InertiaAlongReference:
    """A constant inertia matrix: ``diag`` plus ``off`` between neighbours."""
    n = len(diag)
    r = np.diag(diag) + off * (np.eye(n, k=1) + np.eye(n, k=-1))
    d = np.asarray(diag, float)
    eff = 1.0 / np.diag(np.linalg.inv(r))
    damp = np.zeros(n) if damping is None else np.asarray(damping, float)
    return InertiaAlongReference(tuple(f"j{i}" for i in range(n)), np.zeros(1), r[None],
                                 d, d, eff, damp)


# ------------------------------------------------------------------- β per joint (33)


def _increments(beta: object) -> np.ndarray:
    # the literal update: grid point 0 learns from its own (single) tick
    ctrl = RepetitiveController([2.0, 3.0], [4.0, 5.0], alpha=5.0, beta=beta, dt=0.01,
                                horizon=1.0, update="literal")
    ctrl.reset(1)
    dq, dv = np.array([[0.1, -0.2]]), np.array([[0.3, 0.4]])
    ctrl.torque(np.array([0.0]), dq, dv, np.zeros((1, 2)), np.zeros((1, 2)))
    ctrl.end_cycle(np.array([0]), np.array([0.5]))
    return np.asarray(ctrl.memory[0, 0])


def test_beta_per_joint_and_matrix_in_update_33() -> None:
    e = np.array([0.3 + 5.0 * 0.1, 0.4 + 5.0 * -0.2])  # Δq̇ + αΔq
    np.testing.assert_allclose(_increments(0.5), -0.5 * e, rtol=1e-15)
    np.testing.assert_allclose(_increments([0.5, 2.0]), -np.array([0.5, 2.0]) * e, rtol=1e-15)
    mat = [[1.0, 0.2], [0.2, 0.5]]
    np.testing.assert_allclose(_increments(mat), -np.asarray(mat) @ e, rtol=1e-15)
    # a vector of equal values is the scalar, bit for bit
    np.testing.assert_array_equal(_increments([0.5, 0.5]), _increments(0.5))


def test_beta_per_joint_batched_path_equals_single_path() -> None:
    args = dict(kv=[2.0, 3.0], kp=[4.0, 5.0], alpha=2.0, dt=0.01, horizon=1.0)
    for beta in ([0.5, 2.0], [[1.0, 0.2], [0.2, 0.5]]):
        one, two = RepetitiveController(beta=beta, **args), RepetitiveController(beta=beta, **args)
        one.reset(1)
        two.reset(2)
        rng = np.random.default_rng(3)
        for k in range(60):
            q, v = rng.normal(size=(2, 2)), rng.normal(size=(2, 2))
            s = np.array([0.01 * k, 0.01 * k])
            t2 = two.torque(s, q, v, np.zeros((2, 2)), np.zeros((2, 2)))
            t1 = one.torque(s[:1], q[:1], v[:1], np.zeros((1, 2)), np.zeros((1, 2)))
            np.testing.assert_array_equal(t1[0], t2[0])
            if k == 30:
                one.end_cycle(np.array([0]), np.array([0.3]))
                two.end_cycle(np.array([0, 1]), np.array([0.3, 0.3]))
        np.testing.assert_array_equal(one.memory[0], two.memory[0])


def test_beta_rejections() -> None:
    with pytest.raises(ConfigError, match="controller.beta: expected non-negative gains"):
        RepetitiveController([1, 1], [1, 1], 1.0, [1.0, -1.0], 0.01, 1.0)
    with pytest.raises(ConfigError, match="controller.beta: expected 2 values"):
        RepetitiveController([1, 1], [1, 1], 1.0, [1.0, 1.0, 1.0], 0.01, 1.0)
    with pytest.raises(ConfigError, match="controller.beta: expected a positive"):
        RepetitiveController([1, 1], [1, 1], 1.0, [[1.0, 2.0], [2.0, 1.0]], 0.01, 1.0)


def test_native_ticks_take_a_diagonal_beta_only() -> None:
    built = load_experiment("paper_2link").build()
    settings = SimSettings(duration=1.0, control_rate=1000)
    args = (built.reference, built.plant, 2)
    assert native_plan(settings, built.controller, *args) is not None
    for beta in ([1.0, 0.5], [[1.0, 0.0], [0.0, 0.5]]):
        diagonal = RepetitiveController([5.0, 2.0], [25.0, 4.0], 5.0, beta, 1e-3, 1.3)
        assert native_plan(settings, diagonal, *args) is not None
    coupled = RepetitiveController([5.0, 2.0], [25.0, 4.0], 5.0, [[1.0, 0.2], [0.2, 0.5]],
                                   1e-3, 1.3)
    assert native_plan(settings, coupled, *args) is None


def test_v2_with_per_joint_beta_equal_to_scalar() -> None:
    built = load_experiment("paper_2link", overrides=["sim.duration=2.5"]).build()
    traj = built.run()
    args = (built.robot, traj, built.reference, [25, 4], [5, 2], 5.0)
    scalar = analysis.lyapunov_v2(*args, 2.0)
    np.testing.assert_allclose(analysis.lyapunov_v2(*args, [2.0, 2.0]), scalar, rtol=1e-12)
    np.testing.assert_allclose(analysis.lyapunov_v2(*args, np.diag([2.0, 2.0])), scalar,
                               rtol=1e-12)
    # a larger β on one joint only shrinks the integral term
    assert np.all(analysis.lyapunov_v2(*args, [2.0, 4.0]) <= scalar + 1e-12)


# ------------------------------------------------------------ the rule (docs/gains.md)


@pytest.mark.parametrize("rate", [1000.0, 4000.0])
def test_derived_gains_meet_every_inequality_with_its_margin(rate: float) -> None:
    # four orders of magnitude between joints, as on the xArm7 or SO-101
    inertia = _inertia([1.5, 0.8, 0.2, 1e-2, 1e-3, 1.4e-4])
    g = derive_gains(inertia, 1.0 / rate, period=1.0, restitution=0.5)
    m = gain_margins(inertia, 1.0 / rate, g.kv, g.kp, g.alpha, g.beta)
    assert np.all(m.pd_v >= 2.0 / PD_BOUND * (1 - 1e-12))
    assert np.all(m.pd_p > 1.0) and m.coupled > 1.0
    assert np.all(m.v21 > 1.0) and np.all(m.vdot >= 4.0 * (1 - 1e-12))
    assert np.all(m.c35_v >= 1.0 / LEARNING_FRACTION * (1 - 1e-12))
    assert np.all(m.c35_p >= 1.0 / LEARNING_FRACTION * (1 - 1e-12))
    assert np.all(m.nyquist <= NYQUIST_GROWTH * (1 + 1e-12))
    # every joint gets the same bandwidth and learning rate: β scales with the inertia
    np.testing.assert_allclose(g.kp / inertia.diag_min, g.omega**2, rtol=1e-12)
    np.testing.assert_allclose(g.beta / inertia.diag_min, g.beta[0] / 1.5, rtol=1e-12)
    # one scalar β cannot serve: the light joint's bounds ((35) and the update's sampled
    # bound, both ∝ m) are 1e4 times smaller
    assert g.beta.max() / g.beta.min() > 1e3


def test_damped_joint_keeps_its_slow_pole_at_omega() -> None:
    """xArm7 joint7: 1.4e-4 kg·m² with 2 N·m·s/rad of URDF damping (d h / m = 14 at 1 kHz)."""
    inertia = _inertia([0.2, 1.4e-4], damping=[0.0, 2.0])
    g = derive_gains(inertia, 1e-3, period=1.0, restitution=0.5)
    m, d = 1.4e-4, 2.0
    roots = np.roots([m, g.kv[1] + d, g.kp[1]])
    assert np.min(np.abs(roots)) == pytest.approx(g.omega, rel=1e-6)
    assert g.kp[0] == pytest.approx(g.omega**2 * 0.2, rel=1e-12)  # undamped: ω² m
    marg = gain_margins(inertia, 1e-3, g.kv, g.kp, g.alpha, g.beta)
    assert np.all(marg.nyquist <= NYQUIST_GROWTH * (1 + 1e-9)) and marg.coupled >= 2.0
    # the damping raises the Nyquist bound of β: the damped joint learns faster than the
    # undamped bound h/(m(2 − b)) would allow
    assert g.beta[1] > NYQUIST_GROWTH * (2.0 - g.kv[1] * 1e-3 / m) * m / 1e-3
    # with the causal update (33) (the default) nothing but condition (35) binds β here: the
    # joint learns a slow error at βα/Kp = 0.25 per cycle (the literal update: 0.005)
    assert np.all(g.beta == g.beta_35) and g.full_bandwidth
    lit = derive_gains(inertia, 1e-3, period=1.0, restitution=0.5, update="literal")
    assert g.beta[1] * g.alpha / g.kp[1] == pytest.approx(0.25, abs=0.01)
    assert lit.beta[1] * lit.alpha / lit.kp[1] < 0.01 and not lit.full_bandwidth


def test_strongly_coupled_inertia_scales_the_gains_until_the_coupled_pd_is_stable() -> None:
    """Panda-like: joints 1 and 3 nearly aligned, effective inertia 1/(R⁻¹)_jj ≪ R_jj."""
    from impactpb.config.controller_gains import _derived

    inertia = _inertia([1.5, 1.5], off=1.49)
    plain = derive_gains(inertia, 1e-3, period=1.0, restitution=0.5)
    assert gain_margins(inertia, 1e-3, plain.kv, plain.kp).coupled < 1.0  # R_jj alone fails
    guarded = _derived(inertia, 1e-3, 1.0, 0.5)
    assert guarded.scale < 1.0
    assert gain_margins(inertia, 1e-3, guarded.kv, guarded.kp).coupled >= 2.0


def test_sampled_data_bound_is_the_true_stability_limit() -> None:
    """Kv h / m < 2 (Jury) is where the discretised 1-joint loop's spectral radius crosses 1."""
    inertia, kp = _inertia([0.01]), np.array([[1.0]])
    for b, stable in ((1.98, True), (2.02, False)):
        kv = np.array([[b * 0.01 / 1e-3]])
        assert (spectral_radius(inertia, kv, kp, 1e-3) < 1.0) is stable


def test_explicit_gains_that_diverge_name_joint_bound_and_rate() -> None:
    inertia = _inertia([0.5, 1.4e-4])
    kv, kp = np.array([5.0, 6.0]), np.array([25.0, 200.0])
    with pytest.raises(ConfigError, match=r"controller\.kv: joint j1: Kv·h/m .* ≥ 2") as info:
        check_sampled_stability(inertia, 1e-3, kv, kp)
    rate = float(str(info.value).split("sim.control_rate = ")[1].split(" Hz")[0])
    assert spectral_radius(inertia, np.diag(kv), np.diag(kp), 1.0 / rate) <= 1.0 + 1e-9
    assert spectral_radius(inertia, np.diag(kv), np.diag(kp), 1.0 / (0.97 * rate)) > 1.0
    check_sampled_stability(inertia, 1.0 / rate, kv, kp)  # the rate it names is accepted
    assert lowest_stable_rate(inertia, np.diag(kv), np.diag(kp), 1000.0) == pytest.approx(
        rate, rel=1e-3)


# --------------------------------------------------------------------------- config


def test_paper_gains_pass_and_are_used_as_written() -> None:
    built = load_experiment("paper_2link").build()
    ctrl = built.controller
    assert isinstance(ctrl, RepetitiveController)
    assert ctrl.beta == 1.0 and isinstance(ctrl.beta, float) and ctrl.alpha == 5.0
    np.testing.assert_array_equal(ctrl.kv.diagonal, [5.0, 2.0])


def test_omitted_gains_and_gains_auto_derive_the_same_controller() -> None:
    a = load_experiment("paper_2link", overrides=AUTO).build().controller
    b = load_experiment("paper_2link", overrides=[*AUTO, "controller.gains=auto"]).build()
    assert isinstance(a, RepetitiveController)
    assert repr(a) == repr(b.controller)
    assert not isinstance(a.beta, float) and a.beta[0] > a.beta[1]  # per joint


def test_partial_or_contradictory_gains_are_refused() -> None:
    with pytest.raises(ConfigError, match="give all of kv, kp, alpha, beta or none.*beta"):
        load_experiment("paper_2link", overrides=["controller.beta=null"])
    with pytest.raises(ConfigError, match="gains: auto derives"):
        load_experiment("paper_2link", overrides=["controller.gains=auto"])


def test_copied_gains_on_a_light_wrist_are_refused_at_build() -> None:
    over = ["controller.kv=[80, 100, 50, 20, 20, 60]", "sim.control_rate=1000"]
    with pytest.raises(ConfigError, match="joint wrist_3_joint: .*stable from sim.control_rate"):
        load_experiment("ur5_hammer_table", overrides=over).build()


@pytest.mark.slow
def test_auto_gains_converge_on_ur5_at_1khz() -> None:
    """No hand tuning: the shipped UR5 config at 1 kHz with every gain derived."""
    exp = load_experiment("ur5_hammer_table",
                          overrides=[*AUTO, "sim.control_rate=1000", "sim.duration=6"])
    traj = exp.run()
    late = traj.t >= 4.0
    assert np.abs(traj.q - traj.q_d)[late].max() < 0.01
    assert len(traj.impact_t) >= 5


def test_margins_dataclass_is_frozen() -> None:
    m = gain_margins(_inertia([1.0]), 1e-3, [1.0], [1.0], 1.0, [0.1])
    with pytest.raises(AttributeError):
        m.coupled = 2.0  # type: ignore[misc]
    assert replace(m, coupled=2.0).coupled == 2.0


# ------------------------------------------------- the sampled update (33) and the rate


def _lifted_update(m: float, d: float, kv: float, kp: float, alpha: float, h: float,
                   beta: float, ticks: int, causal: bool) -> np.ndarray:
    """The per-cycle map ``u ← u − β e`` of one joint, lifted over ``ticks`` ticks.

    Built from the joint's impulse response, simulated tick by tick (the ZOH step of
    ``m q̈ + d q̇ = τ`` integrated by a fine RK4, not the gain rule's closed form): ``e`` at
    tick ``k`` is ``Σ_{i<k} g_{k−i} u_i``; the causal update pairs ``u_k`` with ``e_{k+1}``.
    """
    def step(x: np.ndarray, tau: float) -> np.ndarray:
        def f(y: np.ndarray) -> np.ndarray:
            return np.array([y[1], (tau - d * y[1]) / m])

        sub = 50
        dt = h / sub
        for _ in range(sub):
            k1 = f(x)
            k2 = f(x + dt / 2 * k1)
            k3 = f(x + dt / 2 * k2)
            k4 = f(x + dt * k3)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    x = np.zeros(2)
    markov = np.zeros(ticks + 1)
    for k in range(ticks + 1):  # response of e = α q + q̇ to u = δ at tick 0
        tau = (1.0 if k == 0 else 0.0) - kp * x[0] - kv * x[1]
        x = step(x, tau)
        markov[k] = alpha * x[0] + x[1]  # e at tick k + 1
    lag = 0 if causal else 1  # causal: u_j reaches e_{i+1}; literal: e_i
    p = np.zeros((ticks, ticks))
    for i in range(ticks):
        for j in range(i + 1 - lag):
            p[i, j] = markov[i - j - lag]
    return np.eye(ticks) - beta * p


@pytest.mark.parametrize("update", ["causal", "literal"])
def test_learning_response_is_the_lifted_update_of_the_simulated_joint(update: str) -> None:
    """max_θ |1 − β w(θ)|, the rule's per-cycle gain, is the lifted map's norm (long cycles)."""
    from impactpb.config.gains_from_arm import learning_growth, learning_response, nyquist_gain

    m, d, h, ticks = 0.01, 0.05, 1e-3, 600
    kv, kp, alpha = 2 * 31.4 * m, 31.4**2 * m + 31.4 * d, 15.7
    beta = 0.5 * kp / alpha  # the rule's (35) value: literal grows at Nyquist, causal decays
    lifted = _lifted_update(m, d, kv, kp, alpha, h, beta, ticks, update == "causal")
    norm = np.linalg.norm(lifted, 2)
    growth = learning_growth(m, d, kv, kp, alpha, h, beta, update)
    assert norm == pytest.approx(1.0 + growth, abs=1e-4)
    assert (growth > 0.0) is (update == "literal")
    w = learning_response(m, d, kv, kp, alpha, h, update, np.array([1e-9, np.pi]))
    assert w[0].real == pytest.approx(alpha / kp, rel=1e-6)  # a slow error: q = u / Kp
    g = nyquist_gain(m, d, kv, kp, alpha, h)
    assert w[1].real == pytest.approx(-g if update == "causal" else g, rel=1e-9)


def test_auto_rate_is_the_lowest_with_the_full_bandwidth() -> None:
    """Td = 0.1 s asks for ω = 2π·5/Td = 314 rad/s, which needs Kv h/m = 2ωh ≤ 0.5."""
    from impactpb.config.controller_gains import AUTO_RATES

    over = [*AUTO, "sim.control_rate=auto", "reference.period=0.1", "reference.overrun=0.03"]
    exp = load_experiment("paper_2link", overrides=over)
    assert exp.config.sim.control_rate == "auto"
    built = exp.build()
    need = 4.0 * 2.0 * np.pi * 5.0 / 0.1  # 1257 Hz
    assert exp.config.sim.control_rate == min(r for r in AUTO_RATES if r >= need) == 1500.0
    assert built.settings.control_rate == 1500.0
    assert "control_rate: 1500.0" in exp.to_yaml()  # what was run
    again = exp.with_overrides(["reference.period=1.0", "reference.overrun=0.3"])
    assert again.config.sim.control_rate == "auto"
    again.build()
    assert again.config.sim.control_rate == 1000.0  # 1 s: 1 kHz gives the full bandwidth
    # the literal update's Nyquist bound holds β below (35) at 1 kHz on the undamped arm
    lit = load_experiment("paper_2link", overrides=[*AUTO, "sim.control_rate=auto",
                                                    "controller.update=literal"])
    lit.build()
    assert lit.config.sim.control_rate > 1000.0


def test_explicit_gains_with_auto_rate_keep_margin_2() -> None:
    exp = load_experiment("paper_2link", overrides=["sim.control_rate=auto"])
    exp.build()
    assert exp.config.sim.control_rate == 1000.0  # the paper's gains: margin > 2 at 1 kHz
    over = ["controller.kv=[80, 100, 50, 20, 20, 60]", "sim.control_rate=auto"]
    ur5 = load_experiment("ur5_hammer_table", overrides=over)
    ur5.build()  # refused at 1 kHz (test above), accepted at the rate auto picks
    rate = ur5.config.sim.control_rate
    assert isinstance(rate, float) and rate > 1000.0
