"""The adaptive Φ̂ of eq. (12): the RLS estimator, the adaptive reference, the paper target."""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import impactpb as ipb
from impactpb.errors import ConfigError
from impactpb.reference import AdaptiveCubicReference, CubicImpactReference, ImpactMapEstimator
from impactpb.reference.adaptive_phi import constraint_row

ROOT = Path(__file__).resolve().parents[1]


def _rank_one(e: float, rng: np.random.Generator, n: int = 3) -> tuple[Any, Any, Any]:
    """A random impact map I − (1+e) M⁻¹jᵀ(j M⁻¹jᵀ)⁻¹ j, its row and its M."""
    a = rng.standard_normal((n, n))
    mass = a @ a.T + n * np.eye(n)
    jn = rng.standard_normal(n)
    minv_j = np.linalg.solve(mass, jn)
    phi = np.eye(n) - (1.0 + e) * np.outer(minv_j, jn) / (jn @ minv_j)
    return phi, jn, mass


def test_constraint_row_is_the_row_space_of_phi_minus_identity() -> None:
    phi, jn, _ = _rank_one(0.4, np.random.default_rng(1))
    a = constraint_row(phi)
    assert abs(abs(a @ jn) / np.linalg.norm(jn) - 1.0) < 1e-12
    with pytest.raises(ConfigError, match="identity"):
        constraint_row(np.eye(3))


def test_one_impact_identifies_phi_and_e() -> None:
    rng = np.random.default_rng(2)
    phi, jn, _ = _rank_one(0.5, rng)
    guess, _, _ = _rank_one(0.5, rng)  # another arm's map: wrong direction and all
    est = ImpactMapEstimator(jn, np.eye(3) - 0.3 * (guess - np.eye(3)), 0.5, 1e-9)
    v = rng.standard_normal(3)
    v -= (jn @ v + 1.0) / (jn @ jn) * jn  # approaching: jn·v = −1
    assert est.update(v, phi @ v)
    np.testing.assert_allclose(est.phi, phi, atol=1e-7)
    assert est.restitution == pytest.approx(0.5, abs=1e-7)
    assert est.impacts == 1 and est.history == [est.restitution]


def test_forgetting_tracks_a_changed_restitution_and_reset_restores_the_guess() -> None:
    rng = np.random.default_rng(3)
    phi3, jn, _ = _rank_one(0.3, rng)
    phi7 = np.eye(3) + (phi3 - np.eye(3)) * (1.7 / 1.3)
    est = ImpactMapEstimator(jn, phi3, 0.5, 1.0)
    for _ in range(20):
        v = rng.standard_normal(3) - jn
        est.update(v, phi7 @ v)
    assert est.restitution == pytest.approx(0.7, abs=1e-5)
    slow = ImpactMapEstimator(jn, phi3, 1.0, 1e3)  # no forgetting, heavy prior: stays
    v = -jn
    slow.update(v, phi7 @ v)
    assert slow.restitution < 0.35
    est.reset()
    assert est.restitution == pytest.approx(0.3) and est.impacts == 0


def test_projection_keeps_the_planned_restitution_physical() -> None:
    rng = np.random.default_rng(4)
    phi, jn, _ = _rank_one(0.5, rng)
    est = ImpactMapEstimator(jn, phi, 0.5, 1e-9)
    v = -jn
    over = np.eye(3) + (phi - np.eye(3)) * (2.4 / 1.5)  # e = 1.4
    est.update(v, over @ v)
    assert est.restitution == pytest.approx(1.4, abs=1e-6)
    a = est.a
    assert -1.0 - a @ (est.phi - np.eye(3)) @ a == pytest.approx(1.0)  # clipped to 1
    assert not est.update(np.zeros(3), np.zeros(3))  # grazing: no information


def test_bad_estimator_settings_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="forgetting"):
        ImpactMapEstimator(np.ones(2), np.eye(2), 0.0, 1.0)
    with pytest.raises(ConfigError, match="prior_weight"):
        ImpactMapEstimator(np.ones(2), np.eye(2), 0.5, -1.0)
    with pytest.raises(ConfigError) as info:
        ipb.load_experiment("paper_2link", ["reference.phi_hat={type: adaptive, forgetting: 2}"])
    assert "reference.phi_hat" in str(info.value)


def test_the_adaptive_reference_redesigns_only_the_restart_velocity() -> None:
    b = ipb.load_experiment("paper_2link", ["reference.phi_hat=adaptive",
                                            "impact.restitution=0.2"]).build()
    ref, design = b.reference, b.design
    assert isinstance(ref, AdaptiveCubicReference)
    phi_true = ipb.impact_map(b.robot, design.q_impact, b.surface, 0.5)
    ref.start(2)
    v = np.asarray(design.v_pre)
    ref.observe_impact(1, 1.0, design.q_impact, v, phi_true @ v)
    new, old = ref.cubics[1], ref.cubics[0]
    assert old is ref.base and new is not old
    # one impact replaces the guess up to the prior's weight w0 / (w0 + z²) ≈ 1e-3 / z²
    np.testing.assert_allclose(new.v_post, phi_true @ v, rtol=1e-3)
    np.testing.assert_allclose(new.v_post, ref.phi_history[1][1] @ v, rtol=1e-14)
    np.testing.assert_array_equal(new.q_impact, old.q_impact)
    np.testing.assert_array_equal(new.v_pre, old.v_pre)
    q, _, _ = ref.evaluate(np.array([0.3, 0.3]))
    np.testing.assert_array_equal(q[0], old.evaluate(0.3)[0])
    np.testing.assert_array_equal(q[1], new.evaluate(0.3)[0])
    assert ref.restitution_estimates[1] == pytest.approx(0.5, abs=1e-3)
    ref.observe_impact(0, 0.05, design.q_impact, v, phi_true @ v)  # a bounce: outside (19)
    assert ref.cubics[0] is ref.base
    ref.start(1)
    assert ref.cubics == [ref.base] and ref.phi_history[0][0] is not None


def test_the_estimator_imports_no_model() -> None:
    for name in ("adaptive_phi.py", "adaptive.py"):
        tree = ast.parse((ROOT / "impactpb" / "reference" / name).read_text())
        mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        mods |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        assert not any(m and (m.startswith("pinocchio") or m.startswith("impactpb.robot")
                              or m.startswith("impactpb.impact")) for m in mods), name


def _last5(traj: Any) -> float:
    t = traj.t
    dq = np.abs(traj.q - traj.q_d).max(axis=1)
    return float(dq[t >= t[-1] - 5.0].max())


def _late_torque(traj: Any) -> tuple[float, float]:
    """Joint 1's max |τ| over the last 5 s [N·m], and how long after an impact it falls [s]."""
    t = np.asarray(traj.t)
    late = np.where(t >= t[-1] - 5.0)[0]
    k = late[np.argmax(np.abs(np.asarray(traj.tau)[late, 0]))]
    impacts = np.asarray(traj.impact_t)
    return float(abs(traj.tau[k, 0])), float(t[k] - impacts[impacts <= t[k]].max())


def _last_cycle(traj: Any) -> float:
    """Max |Δq| [rad] between the last two impacts."""
    t, impacts = np.asarray(traj.t), np.asarray(traj.impact_t)
    dq = np.abs(traj.q - traj.q_d).max(axis=1)
    return float(dq[(t >= impacts[-2]) & (t < impacts[-1])].max())


def test_paper_target_adaptive_phi_from_a_wrong_restitution_guess() -> None:
    """Guess e = 0.2, plant e = 0.5, 20 s: within 1.1x of the exact Φ̂, ê within 0.02.

    The causal learning update (33) brings the wrong fixed Φ̂ of e = 0.2 to about the exact
    run's error within 20 s too (0.0048 rad), by learning a torque spike that cancels the wrong
    restart velocity after every impact (joint 1: 17.2 N·m against 3.6 exact, 3.8 adaptive),
    and its error levels off (0.0040 rad in cycle 19 against 0.0033 adaptive): what the
    adaptive Φ̂ spares is that spike and that floor.
    """
    exact = ipb.load_experiment("paper_2link").run()
    b = ipb.load_experiment("paper_2link", ["impact.restitution=0.2", "plant.restitution=0.5",
                                            "reference.phi_hat=adaptive"]).build()
    traj = b.run()
    est = b.reference.estimators[0]
    assert abs(est.restitution - 0.5) < 0.02
    phi_exact = ipb.load_experiment("paper_2link").build().design.phi
    rel = np.linalg.norm(est.phi - phi_exact) / np.linalg.norm(phi_exact)
    assert rel < 0.02
    assert _last5(traj) <= 1.1 * _last5(exact)
    fixed = ipb.load_experiment("paper_2link", ["impact.restitution=0.2",
                                                "plant.restitution=0.5"]).run()
    (tau_exact, _), (tau_adaptive, _) = _late_torque(exact), _late_torque(traj)
    tau_fixed, after_impact = _late_torque(fixed)
    assert tau_adaptive <= 1.1 * tau_exact
    assert tau_fixed >= 3.0 * tau_exact and after_impact < 0.01  # the restart spike
    assert _last_cycle(traj) < 0.9 * _last_cycle(fixed)


def test_cubic_reference_is_untouched_by_a_fixed_phi_hat() -> None:
    b = ipb.load_experiment("paper_2link").build()
    assert type(b.reference) is CubicImpactReference


def test_a_batch_adapts_per_robot_under_noise() -> None:
    b = ipb.load_experiment("paper_2link", [
        "impact.restitution=0.2", "plant.restitution=0.5", "reference.phi_hat=adaptive",
        "plant.noise={q: 1.0e-4, v: 1.0e-2}", "sim.duration=4.0",
        "batch={size: 2, seed: 3, vary: {initial.dq: {uniform: [0.5, 0.7]}}}",
    ]).build()
    traj = b.run()
    ref = b.reference
    assert len(ref.estimators) == 2
    e0, e1 = ref.restitution_estimates
    assert e0 != e1  # each robot its own pairs and noise
    assert abs(e0 - 0.5) < 0.05 and abs(e1 - 0.5) < 0.05
    assert ref.cubics[0] is not ref.cubics[1]
    assert np.all(np.isfinite(traj.q))
