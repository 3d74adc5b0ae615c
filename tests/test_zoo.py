"""The arm zoo (configs/zoo/): every fixed-base catalogue arm strikes a surface, zero tuning.

Each config leaves the gains and the control rate to the rule of docs/gains.md
(``gains: auto``, ``sim.control_rate: auto``) and the joint damping to the URDF. The quick
test runs each for 2 s; the slow one checks the issue's 15 s targets on every arm
(configs/zoo/README.md gives the table; ``scripts/zoo_table.py`` reproduces it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from impactpb.config import load_experiment
from impactpb.robot import Robot

ZOO = Path(__file__).resolve().parents[1] / "impactpb" / "configs" / "zoo"
CONFIGS = sorted(ZOO.glob("*.yaml"))


def test_one_config_per_catalogue_arm() -> None:
    assert {p.stem for p in CONFIGS} == {info.name for info in Robot.available_example_robots()}


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_zoo_arm_runs_2s_with_derived_gains(path: Path) -> None:
    exp = load_experiment(path, overrides=["sim.duration=2.0"])
    c = exp.config.controller
    assert c.type == "repetitive" and c.kv is None  # nothing hand-tuned
    assert exp.config.sim.control_rate == "auto"  # nor the rate
    assert exp.config.robot.damping is None  # the URDF's damping as written
    built = exp.build()
    assert 1000.0 <= built.settings.control_rate <= 10000.0
    assert exp.config.sim.control_rate == built.settings.control_rate  # resolved, reported
    traj = built.run()
    assert np.all(np.isfinite(traj.q))
    assert np.isfinite(traj.impact_t).sum() >= 1
    # the error after the first impact is below the initial transient's
    err = np.abs(traj.q - traj.q_d).max(axis=1)
    assert err[traj.t >= 1.5].max() < max(0.2, err[traj.t < 0.5].max())


@pytest.mark.slow
@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_zoo_arm_meets_the_15s_targets(path: Path) -> None:
    traj = load_experiment(path).run()
    late = traj.t >= 10.0
    assert np.abs(traj.q - traj.q_d)[late].max() <= 0.02
    assert np.isfinite(traj.impact_t).sum() >= 10
