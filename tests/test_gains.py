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


def test_native_ticks_take_scalar_beta_only() -> None:
    built = load_experiment("paper_2link").build()
    settings = SimSettings(duration=1.0, control_rate=1000)
    args = (built.reference, built.surface, 2, 1)
    assert native_plan(settings, built.controller, *args) is not None
    vector = RepetitiveController([5.0, 2.0], [25.0, 4.0], 5.0, [1.0, 0.5], 1e-3, 1.3)
    assert native_plan(settings, vector, *args) is None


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
    # one scalar β cannot serve: the light joint's Nyquist bound is 1e4 times smaller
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
