"""Smoke test of the performance benchmark (benchmarks/): it runs and writes its keys.

Not a timing assertion: the tiniest preset (0.05 s simulated, B = 8, one repetition) only
checks that the floors, the MuJoCo baseline and the wiring to ``simulate`` produce the
documented results.json keys, and that the MuJoCo model matches the URDF.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))

pytest.importorskip("mujoco")

import aba_floor  # noqa: E402
import bench_sim  # noqa: E402
import mujoco_baseline  # noqa: E402
import paper_setup  # noqa: E402
import variants  # noqa: E402

KEYS = (
    "single_ratio_to_floor",
    "batch_ratio_to_floor",
    "mujoco_ratio",
    "aba_us",
    "single_floor_us_per_step",
    "batch_floor_us_per_robot_step",
    "mujoco_rk4_us_per_step",
    "mujoco_euler_us_per_step",
    "single_us_per_step",
    "batch_us_per_robot_step",
    "loadavg_start",
    "loadavg_end",
    "environment",
    "experiment_ratio_to_floor",
    "cpu_steal_fraction",
)


def test_tiny_preset_writes_the_keys(tmp_path: Path) -> None:
    out = tmp_path / "results.json"
    res = bench_sim.run(bench_sim.PRESETS["tiny"], out_path=out)
    saved = json.loads(out.read_text())
    for key in KEYS:
        assert key in saved, key
    assert saved["environment"]["date"] and saved["environment"]["pinocchio"]
    assert saved["aba_us"] > 0 and saved["mujoco_rk4_us_per_step"] > 0
    assert saved["batch_floor_us_per_robot_step"] > 0
    if res["simulator_available"]:
        assert saved["single_ratio_to_floor"] > 0
        assert saved["batch_ratio_to_floor"] > 0
        assert saved["mujoco_ratio"] > 0
        assert saved["experiment_ratio_to_floor"] > 0
        assert saved["experiment"]["impacts"] == 20  # the shipped paper run, whole
    else:
        assert "simulator not available" in saved["single"]["pd"]["error"]


def test_steal_fraction_is_the_steal_share_of_the_cpu_time_between_readings() -> None:
    # user, nice, system, idle, iowait, irq, softirq, steal [jiffies]
    start = [100, 0, 10, 500, 0, 0, 0, 40]
    end = [400, 0, 30, 600, 0, 0, 0, 190]  # 300 + 20 + 100 + 150 = 570 elapsed, 150 stolen
    assert bench_sim.steal_fraction(start, end) == round(150 / 570, 3)
    assert bench_sim.steal_fraction(None, end) is None
    assert bench_sim.steal_fraction(start, start) is None  # no time elapsed
    now = bench_sim.cpu_times()
    if now is not None:  # Linux
        assert len(now) == 8 and all(x >= 0 for x in now)


def test_mujoco_model_matches_urdf() -> None:
    check = mujoco_baseline.check_model(mujoco_baseline.build_model(), samples=5)
    assert check["mass"] < 1e-12 and check["com"] < 1e-12 and check["inertia"] < 1e-12
    assert check["mass_matrix"] < 1e-10 and check["bias_forces"] < 1e-10
    assert check["wall_normal"] == [1.0, 0.0, 0.0]
    assert check["gravity"] == list(paper_setup.GRAVITY)


def test_paper_reference_is_on_the_wall() -> None:
    model = paper_setup.load_2link()
    params = paper_setup.paper_reference(model)
    c = params.coefficients()
    td = params.period
    q_td = c[0] + c[1] * td + c[2] * td**2 + c[3] * td**3
    v_td = c[1] + 2 * c[2] * td + 3 * c[3] * td**2
    np.testing.assert_allclose(q_td, params.q_impact, atol=1e-12)
    np.testing.assert_allclose(v_td, params.v_pre, atol=1e-12)
    assert aba_floor.check_parallel_matches(model, batch=4) < 1e-9


def test_per_robot_pd_is_eq_20() -> None:
    var = variants.make_variants(3, seed=1)
    ctrl = variants.PerRobotPD(var.kv, var.kp)
    ctrl.reset(3)
    q, v = var.dq, var.ddq
    tau = ctrl.torque(np.zeros(3), q, v, np.zeros_like(q), np.zeros_like(v))
    np.testing.assert_allclose(tau, -var.kv * v - var.kp * q)
