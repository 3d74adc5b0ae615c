"""The accuracy monitor (impactpb.sim.accuracy): step doubling and the energy balance.

The estimate is checked against what it estimates: the energy a passive e = 1 run really
loses or gains (the impacts conserve it, so any drift is integration error).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import impactpb as ipb
from impactpb.cli import main
from impactpb.errors import ConfigError, SimulationError
from impactpb.sim import SimSettings
from impactpb.sim.accuracy import ENERGY_TOL, ERROR_Q_TOL

PASSIVE = ["controller.type=none", "impact.restitution=1.0", "sim.duration=10"]


def _passive(rate: float, *extra: str) -> tuple[Any, Any]:
    built = ipb.load_experiment(
        "paper_2link", overrides=[*PASSIVE, f"sim.control_rate={rate}", *extra]
    ).build()
    return built, built.run()


def _energy_drift(built: Any, traj: Any) -> float:
    """max |E(t) − E(0)| over the run, relative to the largest |E| seen [-]."""
    robot = built.robot
    q, v = np.asarray(traj.q), np.asarray(traj.v)
    energy = np.array([robot.kinetic_energy(a, b) + robot.potential_energy(a)
                       for a, b in zip(q, v, strict=True)])
    return float(np.abs(energy - energy[0]).max() / np.abs(energy).max())


def test_the_paper_run_is_accurate() -> None:
    traj = ipb.load_experiment("paper_2link_pd").run()
    acc = traj.meta["accuracy"]
    assert acc["ok"] is True
    assert acc["sampled_steps"] >= 10
    assert acc["error_q"] < 1e-6 < ERROR_Q_TOL
    assert acc["energy_error"] < 1e-6 < ENERGY_TOL


@pytest.mark.parametrize("rate", [10.0, 100.0])
def test_coarse_passive_runs_are_flagged(rate: float) -> None:
    built, traj = _passive(rate)
    acc = traj.meta["accuracy"]
    drift = _energy_drift(built, traj)
    assert drift > 0.05  # the run really is wrong
    assert acc["ok"] is False
    assert acc["energy_error"] > ENERGY_TOL and acc["error_q"] > ERROR_Q_TOL
    # the estimate is of the size of what it estimates
    assert drift / 5.0 <= acc["energy_error"] <= drift * 5.0


def test_a_fine_passive_run_is_not_flagged_and_bounds_its_drift() -> None:
    built, traj = _passive(1000.0)
    acc = traj.meta["accuracy"]
    assert acc["ok"] is True
    assert _energy_drift(built, traj) <= acc["energy_error"]


def test_strict_accuracy_fails_with_the_trajectory_and_the_advice() -> None:
    with pytest.raises(SimulationError, match="raise sim.substeps or sim.control_rate") as err:
        _passive(10.0, "sim.accuracy=strict")
    assert err.value.trajectory is not None
    assert err.value.trajectory.meta["accuracy"]["ok"] is False


def test_accuracy_setting_is_validated() -> None:
    with pytest.raises(ConfigError, match="sim.accuracy"):
        SimSettings(duration=1.0, accuracy="loose")
    with pytest.raises(ConfigError, match="sim.accuracy"):
        ipb.load_experiment("paper_2link", overrides=["sim.accuracy=loose"])


def test_cli_warns_on_an_inaccurate_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["run", "paper_2link", "--out", str(tmp_path / "r"), "--no-figures"]
    sets = [a for s in [*PASSIVE, "sim.control_rate=10"] for a in ("--set", s)]
    assert main([*args, *sets]) == 0
    assert "warning: inaccurate integration" in capsys.readouterr().err
    assert main([*args, *sets, "--set", "sim.accuracy=strict", "--overwrite"]) == 1
    metrics = ipb.outputs.load_run(tmp_path / "r").metrics
    assert metrics["status"] == "failed"
    assert metrics["accuracy"]["ok"] is False
