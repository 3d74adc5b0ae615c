"""Tests of impactpb.outputs: metrics, run directories written and read back."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from config_data import VALID

from impactpb import outputs
from impactpb.config import load_experiment
from impactpb.errors import InputError, SimulationError


def synthetic(n_t: int = 1201, dt: float = 0.01) -> SimpleNamespace:
    """A 12 s single-robot log with known errors: |Δq| = 0.5·exp(−t) on joint 0."""
    t = np.arange(n_t) * dt
    q_d = np.stack([np.sin(t), np.cos(t)], axis=1)
    err = 0.5 * np.exp(-t)
    q = q_d + np.stack([err, -0.5 * err], axis=1)
    v_d = np.stack([np.cos(t), -np.sin(t)], axis=1)
    v = v_d + 0.1
    sdf = 0.3 - 0.31 * np.abs(np.sin(t))  # min -0.01 m
    impact_t = np.array([1.0, 2.1, 3.0, 4.05])
    return SimpleNamespace(
        t=t, q=q, v=v, tau=np.zeros_like(q), q_d=q_d, v_d=v_d, sdf=sdf,
        impact_t=impact_t, impact_q=np.zeros((4, 2)),
        impact_v_pre=np.array([[1.0, 0.0], [0.5, 0.5], [2.0, 0.0], [1.0, 1.0]]),
        impact_v_post=np.array([[0.5, 0.0], [0.4, 0.4], [1.0, 0.0], [1.0, 1.0]]),
        cycle_times=np.diff(np.r_[0.0, impact_t]),
    )


class QuadraticRobot:
    """Stands in for Robot.kinetic_energy: KE = ½ |v|² (unit mass matrix)."""

    def kinetic_energy(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return 0.5 * np.sum(np.asarray(v) ** 2, axis=-1)


def test_metrics_of_a_known_log() -> None:
    traj = synthetic()
    m = outputs.compute_metrics(traj, QuadraticRobot(), period=1.0, overrun=0.3,  # type: ignore[arg-type]
                                wall_time=1.5)
    assert m["status"] == "ok" and m["failure"] is None
    assert m["impacts"] == 4
    assert m["impact_times"] == [1.0, 2.1, 3.0, 4.05]
    np.testing.assert_allclose(m["cycle_times"], [1.0, 1.1, 0.9, 1.05])
    assert m["cycles_outside_19"] == 0
    assert m["simulated_time"] == pytest.approx(12.0)
    assert m["wall_time"] == 1.5 and m["steps"] == 1200 and m["batch_size"] == 1
    # max |Δq| per second: joint 0 dominates, 0.5 e^{-k} at the start of second k
    per_s = np.array(m["max_abs_dq_per_second"])
    assert per_s.shape == (12,)
    np.testing.assert_allclose(per_s, 0.5 * np.exp(-np.arange(12.0)), rtol=1e-9)
    assert m["max_abs_dq_last_5s"] == pytest.approx(0.5 * np.exp(-7.0), rel=1e-12)
    assert m["final_error"]["max_abs_dq"] == pytest.approx(0.5 * np.exp(-12.0), rel=1e-12)
    np.testing.assert_allclose(m["final_error"]["ddq"], [0.1, 0.1])
    assert m["min_signed_distance"] == pytest.approx(0.3 - 0.31 * np.max(np.abs(np.sin(
        traj.t))))
    # KE+ − KE−: -0.375, -0.09, -1.5, 0 → max 0 (the elastic last impact)
    assert m["max_energy_gain_at_impact"] == pytest.approx(0.0, abs=1e-15)
    assert set(m["versions"]) == {"impactpb", "pinocchio", "numpy", "python"}
    json.dumps(m, allow_nan=False)  # strict JSON


def test_cycles_outside_assumption_19_are_counted() -> None:
    traj = synthetic()
    traj.impact_t = np.array([0.5, 2.0, 3.0])
    traj.cycle_times = np.array([0.5, 1.5, 1.0])
    m = outputs.compute_metrics(traj, None, period=1.0, overrun=0.3)  # type: ignore[arg-type]
    assert m["cycles_outside_19"] == 2
    assert m["max_energy_gain_at_impact"] is None  # no robot given


def test_metrics_without_reference_have_null_errors() -> None:
    traj = synthetic()
    traj.q_d = np.full_like(traj.q, np.nan)
    traj.v_d = np.full_like(traj.v, np.nan)
    m = outputs.compute_metrics(traj)  # type: ignore[arg-type]
    assert m["final_error"] is None and m["max_abs_dq_last_5s"] is None
    assert m["max_abs_dq_per_second"] is None
    assert "cycles_outside_19" not in m
    text = json.dumps(m, allow_nan=False)
    assert "NaN" not in text


def test_metrics_of_a_failed_run() -> None:
    traj = synthetic(n_t=101)
    err = SimulationError(0.99, "joint speed 2.1e3 rad/s beyond max_speed", robot=None,
                          trajectory=traj)
    m = outputs.compute_metrics(traj, failure=err)  # type: ignore[arg-type]
    assert m["status"] == "failed"
    assert m["failure"] == {"time": 0.99, "cause": "joint speed 2.1e3 rad/s beyond max_speed",
                            "robot": None}
    assert m["simulated_time"] == pytest.approx(1.0)


def test_batch_metrics_per_robot_and_worst_case() -> None:
    a, b = synthetic(), synthetic()
    b.q = b.q + np.array([0.0, 0.2])  # robot 1 has a constant extra error on joint 1
    b.sdf = b.sdf - 0.05

    class Batch(SimpleNamespace):
        def robot(self, i: int) -> SimpleNamespace:
            return [a, b][i]

    batch = Batch(t=a.t, q=np.stack([a.q, b.q]), v=np.stack([a.v, b.v]))
    m = outputs.compute_metrics(batch, QuadraticRobot(), 1.0, 0.3)  # type: ignore[arg-type]
    assert m["batch_size"] == 2 and len(m["robots"]) == 2
    assert m["robots"][0]["max_abs_dq_last_5s"] == pytest.approx(0.5 * np.exp(-7.0))
    worst = m["worst"]
    assert worst["max_abs_dq_last_5s"] == pytest.approx(
        m["robots"][1]["max_abs_dq_last_5s"]) and worst["max_abs_dq_last_5s"] > 0.19
    assert worst["min_signed_distance"] == pytest.approx(m["robots"][1]["min_signed_distance"])
    assert worst["impacts_min"] == worst["impacts_max"] == 4
    assert isinstance(worst["impacts_min"], int) and worst["impacts_total"] == 8
    assert worst["failed_robots"] == []
    json.dumps(m, allow_nan=False)


def test_write_metrics_replaces_nan_by_null(tmp_path: Path) -> None:
    p = outputs.write_metrics(tmp_path / "m.json", {"a": float("nan"), "b": np.arange(3),
                                                    "c": {"d": np.float64(np.inf)}})
    assert json.loads(p.read_text()) == {"a": None, "b": [0, 1, 2], "c": {"d": None}}


def test_load_run_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such run directory"):
        outputs.load_run(tmp_path / "nope")
    (tmp_path / "config.yaml").write_text("name: x\n")
    with pytest.raises(InputError, match=r"not a run directory \(trajectory\.npz is missing\)"):
        outputs.load_run(tmp_path)


def test_unwritable_output_is_an_input_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    exp = load_experiment(VALID)
    with pytest.raises(InputError, match="cannot write the run"):
        outputs.write_run(blocker / "sub", exp, None)


# ================================================================ a real run, written back


@pytest.fixture(scope="module")
def real_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any, Any, dict[str, Any]]:
    exp = load_experiment(VALID, overrides=["sim.duration=1.1", "initial.dq=[0.05, 0.05]"])
    built = exp.build()
    traj = built.run()
    out = tmp_path_factory.mktemp("run")
    metrics = outputs.write_run(out, exp, traj, built.robot, wall_time=0.25)
    return out, exp, traj, metrics


def test_run_directory_layout(real_run: tuple[Path, Any, Any, dict[str, Any]]) -> None:
    out, exp, traj, metrics = real_run
    for name in ("config.yaml", "trajectory.npz", "metrics.json"):
        assert (out / name).is_file(), name
    on_disk = json.loads((out / "metrics.json").read_text())
    assert on_disk == metrics
    assert on_disk["impacts"] == int(np.isfinite(np.asarray(traj.impact_t)).sum()) >= 1
    assert on_disk["min_signed_distance"] >= -1e-9  # no tunnelling
    assert on_disk["max_energy_gain_at_impact"] <= 1e-12  # eq. (7)
    assert on_disk["wall_time"] == 0.25
    with np.load(out / "trajectory.npz") as npz:
        for key in ("t", "q", "v", "tau", "q_d", "v_d", "sdf", "impact_t", "impact_q",
                    "impact_v_pre", "impact_v_post", "cycle_times"):
            assert key in npz.files, key


def test_load_run_round_trip(real_run: tuple[Path, Any, Any, dict[str, Any]]) -> None:
    out, exp, traj, metrics = real_run
    record = outputs.load_run(out)
    assert record.experiment == exp
    assert record.metrics == metrics
    for key in ("t", "q", "v", "tau", "q_d", "v_d", "sdf", "impact_t", "cycle_times"):
        np.testing.assert_array_equal(np.asarray(getattr(record.trajectory, key)),
                                      np.asarray(getattr(traj, key)), err_msg=key)


# ================================================================ stability: cycles, conditions


@pytest.fixture(scope="module")
def paper_metrics(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], Any, Any]:
    from impactpb import shipped

    exp = load_experiment(shipped.config_path("paper_2link"), overrides=["sim.duration=5.5"])
    built = exp.build()
    traj = built.run()
    out = tmp_path_factory.mktemp("paper")
    metrics = outputs.write_run(out, exp, traj, built.robot, built=built)
    assert json.loads((out / "metrics.json").read_text()) == metrics
    return metrics, built, traj


def test_metrics_cycles_are_the_analysis_table(paper_metrics) -> None:  # type: ignore[no-untyped-def]
    from impactpb import analysis

    metrics, built, traj = paper_metrics
    c = built.controller
    table = analysis.cycle_table(built.robot, traj, built.reference, c.kp.matrix, c.kv.matrix,
                                 c.alpha, c.learning_gain.matrix)
    cycles = metrics["cycles"]
    assert len(cycles) == metrics["impacts"] == len(table.rows) == 5
    for got, row in zip(cycles, table.rows, strict=True):
        assert set(got) == {"index", "t_start", "t_end", "cycle_time", "max_abs_dq",
                            "max_abs_dv", "max_abs_dv_late", "v_post", "v2_post",
                            "feedforward_peak", "feedforward_peak_phase",
                            "feedforward_peak_time", "desired_peak"}
        assert got["cycle_time"] == pytest.approx(row.cycle_time, rel=1e-12)
        assert got["v_post"] == pytest.approx(row.v_post, rel=1e-12)
        assert got["max_abs_dv_late"] <= got["max_abs_dv"]
    np.testing.assert_allclose([x["cycle_time"] for x in cycles], metrics["cycle_times"])
    assert cycles[-1]["v2_post"] is None and cycles[0]["v2_post"] > cycles[0]["v_post"]
    summary = metrics["cycle_summary"]
    assert summary["c12"] is None and summary["c12_applies"] is False  # repetitive: no (31)
    assert summary["v_compared"] == 5 and summary["v2_compared"] == 4
    assert len(summary["ratios"]) == 4 and summary["window"] == analysis.DV_WINDOW


def test_metrics_conditions_block(paper_metrics) -> None:  # type: ignore[no-untyped-def]
    metrics, built, _ = paper_metrics
    cond = metrics["conditions"]
    assert cond["13"] == {"c_wmax": pytest.approx(built.design.c_wmax), "holds": True}
    assert cond["14"]["holds"] and cond["14"]["c_v"] == pytest.approx(built.design.c_v)
    assert cond["19"] == {"cycles_outside": 0, "holds": True}
    # (21): Kp + αKv − α²R(q) ≻ 0 along the reference, against an independent minimum
    from impactpb.config.gains_from_arm import inertia_along_reference

    mats = inertia_along_reference(built.robot, built.reference).matrices
    k = np.diag([25.0, 4.0]) + 5.0 * np.diag([5.0, 2.0])
    lam = min(np.linalg.eigvalsh(k - 25.0 * r).min() for r in mats)
    assert cond["21"]["min_eigenvalue"] == pytest.approx(lam) and cond["21"]["holds"]
    j1, j2 = cond["35"]["per_joint"]
    assert (j1["kv_plus_d_minus_beta"], j1["alpha_kp_minus_beta_alpha2"]) == (4.0, 100.0)
    assert (j2["kv_plus_d_minus_beta"], j2["alpha_kp_minus_beta_alpha2"]) == (1.0, -5.0)
    assert j2["margin_p"] == pytest.approx(0.8) and not j2["holds"] and j1["holds"]
    assert cond["35"]["holds"] is False


def test_a_decimated_log_leaves_v2_out_and_says_why() -> None:
    """V (21) is read at the event rows, so unchanged; V2's quadrature needs every tick.

    On the 20 s paper run V2 falls at all 19 cycle starts; from a log of one tick in 10
    the same analysis would report it rising at some of them.
    """
    from impactpb import analysis, shipped
    from impactpb.outputs.stability import _analysis_alpha, stability_gains

    runs = {}
    for every in (1, 10):
        exp = load_experiment(shipped.config_path("paper_2link"),
                              overrides=[f"sim.log_every={every}"])
        built = exp.build()
        traj = built.run()
        runs[every] = (outputs.compute_metrics(traj, built.robot, 1.0, 0.3, built=built),
                       built, traj)
    full, coarse = runs[1][0], runs[10][0]
    summary = coarse["cycle_summary"]
    assert summary["v2_rises"] is None and summary["v2_compared"] is None
    assert "sim.log_every = 10" in summary["v2_note"]
    assert all(c["v2_post"] is None for c in coarse["cycles"])
    assert "v2_note" not in full["cycle_summary"]
    assert (full["cycle_summary"]["v2_rises"], full["cycle_summary"]["v2_compared"]) == (0, 19)
    assert [c["v_post"] for c in coarse["cycles"]] == pytest.approx(
        [c["v_post"] for c in full["cycles"]], rel=1e-12)
    _, built, traj = runs[10]
    g = stability_gains(built)
    would = analysis.cycle_table(built.robot, traj, built.reference, g.kp, g.kv,
                                 _analysis_alpha(g), g.beta)
    assert would.v2_compared == 19 and would.v2_rises > 0


def test_pd_metrics_estimate_c12_and_have_no_35(tmp_path: Path) -> None:
    from impactpb import shipped

    exp = load_experiment(shipped.config_path("paper_2link_pd"), overrides=["sim.duration=4.5"])
    built = exp.build()
    metrics = outputs.compute_metrics(built.run(), built.robot, 1.0, 0.3, built=built)
    summary = metrics["cycle_summary"]
    assert summary["c12_applies"] and 0.0 < summary["c12"] < 1.0 and summary["c13"] > 0.0
    v = [summary["v_initial"]] + [c["v_post"] for c in metrics["cycles"]]
    assert all(b <= summary["c12"] * a + summary["c13"] + 1e-12 for a, b in zip(v, v[1:]))
    assert metrics["conditions"]["35"] is None and metrics["conditions"]["21"]["holds"]
    assert all(c["v2_post"] is None for c in metrics["cycles"])
    # (21) per joint: α_max/α for V's α (½ min λ(R⁻¹Kv)), α_max = (Kv + √(Kv² + 4 M Kp))/2M
    from impactpb.config.gains_from_arm import inertia_along_reference

    mats = inertia_along_reference(built.robot, built.reference).matrices
    kv, kp = np.array([5.0, 2.0]), np.array([25.0, 4.0])
    alpha = 0.5 * min(np.linalg.eigvals(np.linalg.solve(r, np.diag(kv))).real.min()
                      for r in mats)
    m_max = np.max([np.diag(r) for r in mats], axis=0)
    bound = (kv + np.sqrt(kv**2 + 4.0 * m_max * kp)) / (2.0 * m_max)
    c21 = metrics["conditions"]["21"]
    assert c21["alpha"] == pytest.approx(alpha)
    assert [j["margin"] for j in c21["per_joint"]] == pytest.approx(bound / alpha)


def test_metrics_without_the_built_experiment_have_no_stability_block() -> None:
    m = outputs.compute_metrics(synthetic(), QuadraticRobot(), 1.0, 0.3)  # type: ignore[arg-type]
    assert "cycles" not in m and "conditions" not in m and "cycle_summary" not in m


def test_metrics_survive_a_numerical_failure_of_the_margins(paper_metrics, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """A run's files are written even when the gains' margins cannot be computed."""
    import impactpb.config.controller_gains as cg

    _, built, traj = paper_metrics

    def broken(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise np.linalg.LinAlgError("Array must not contain infs or NaNs")

    monkeypatch.setattr(cg, "controller_gains", broken)
    m = outputs.compute_metrics(traj, built.robot, 1.0, 0.3, built=built)
    assert m["conditions"]["21"] is None and m["conditions"]["35"] is None
    assert m["conditions"]["13"]["holds"] and m["cycles"] is None
    from impactpb.outputs.stability import stability_gains

    with pytest.raises(np.linalg.LinAlgError):
        stability_gains(built)  # impactpb check: strict
