"""Tests of the URDF's velocity / effort limits: reading, torque saturation, run report."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from impactpb.config import load_experiment
from impactpb.control import PassivityPD, RepetitiveController
from impactpb.errors import ConfigError, URDFError
from impactpb.outputs.robot_metrics import limit_fractions
from impactpb.robot import Robot
from impactpb.robot.limits import joint_limits
from impactpb.sim import SimSettings
from impactpb.sim.native_ticks import native_plan

ROOT = Path(__file__).resolve().parents[1]
#: A 0.1 rad error on every joint: Kp = 400 N·m/rad on the wrist asks 40 N·m > 28 N·m.
BIG_ERROR = ["initial.dq=[0.1, -0.1, -0.1, -0.1, 0.1, 0.1]", "sim.duration=0.3"]


def test_ur10_limits_read_with_yourdfpy_match_the_urdf() -> None:
    robot = Robot.from_example_robot_data("ur10")
    urdf = robot.urdf_limits()  # yourdfpy, cross-checked against the model
    assert urdf.source == "yourdfpy"
    np.testing.assert_array_equal(urdf.velocity, [2.16, 2.16, 3.15, 3.2, 3.2, 3.2])
    np.testing.assert_array_equal(urdf.effort, [330, 330, 150, 54, 54, 54])
    # what a run uses: the model's limits, the same numbers
    np.testing.assert_array_equal(robot.velocity_limits, urdf.velocity)
    np.testing.assert_array_equal(robot.effort_limits, urdf.effort)
    assert not robot.effort_limits.flags.writeable


def test_limits_disagreeing_with_pinocchio_are_refused() -> None:
    robot = Robot.from_example_robot_data("ur10")
    model = robot.model.copy()
    model.effortLimit[3] = 60.0
    with pytest.raises(URDFError, match="joint wrist_1_joint: effort limit 54 .* 60"):
        joint_limits(model, robot.joint_names, robot.urdf_path)
    # without a URDF the model's limits are the limits
    assert joint_limits(model, robot.joint_names, None).effort[3] == 60.0


def test_missing_limits_are_unlimited() -> None:
    robot = Robot.from_example_robot_data("double_pendulum")
    assert np.all(np.isinf(robot.velocity_limits)) and np.all(np.isinf(robot.effort_limits))


def test_controllers_saturate_the_commanded_torque() -> None:
    z = np.zeros((1, 2))
    q = np.array([[1.0, -1.0]])
    pd = PassivityPD([5.0, 2.0], [25.0, 4.0], torque_limit=[3.0, 1.0])
    np.testing.assert_array_equal(pd.torque(np.zeros(1), q, z, z, z), [[-3.0, 1.0]])
    rc = RepetitiveController([5.0, 2.0], [25.0, 4.0], 5.0, 1.0, 1e-3, 1.3, torque_limit=2.0)
    rc.reset(1)
    np.testing.assert_array_equal(rc.torque(np.zeros(1), q, z, z, z), [[-2.0, 2.0]])
    with pytest.raises(ConfigError, match="controller.torque_limit: expected positive"):
        PassivityPD([5.0, 2.0], [25.0, 4.0], torque_limit=[3.0, 0.0])


def test_native_ticks_take_saturated_controllers() -> None:
    """The compiled ticks clip τ as the controller does (their runs agree with the Python
    loop's in tests/test_sim_rollout.py)."""
    built = load_experiment("paper_2link").build()
    args = (SimSettings(duration=1.0, control_rate=1000), )
    sat = PassivityPD([5.0, 2.0], [25.0, 4.0], torque_limit=[3.0, 1.0])
    plain = PassivityPD([5.0, 2.0], [25.0, 4.0])
    assert native_plan(*args, plain, built.reference, built.plant, 2) is not None
    assert native_plan(*args, sat, built.reference, built.plant, 2) is not None


def test_torque_limit_urdf_holds_the_effort_limits_in_a_run() -> None:
    free = load_experiment("ur5_hammer_table", overrides=BIG_ERROR).run()
    exp = load_experiment("ur5_hammer_table",
                          overrides=[*BIG_ERROR, "controller.torque_limit=urdf"])
    built = exp.build()
    limits = np.asarray(built.robot.effort_limits)
    np.testing.assert_array_equal(built.controller.torque_limit, limits)
    sat = built.run()
    assert np.any(np.abs(free.tau).max(axis=0) > limits)  # without it the wrist breaks it
    assert np.all(np.abs(sat.tau).max(axis=0) <= limits)
    report = limit_fractions(free, built.robot)
    assert any(line.startswith("wrist_1_joint effort") for line in report["exceeded"])
    assert report["effort"]["fraction"][3] > 1.0
    assert not [ln for ln in limit_fractions(sat, built.robot)["exceeded"] if "effort" in ln]


def test_limit_fractions_none_where_unlimited() -> None:
    robot = Robot.from_example_robot_data("double_pendulum")
    traj = SimpleNamespace(v=np.array([[1.0, -3.0]]), tau=np.array([[2.0, 0.5]]))
    out = limit_fractions(traj, robot)
    assert out["velocity"]["fraction"] == [None, None] and out["exceeded"] == []
    np.testing.assert_array_equal(out["velocity"]["peak"], [1.0, 3.0])


def test_cli_warns_in_one_line_when_a_limit_is_exceeded(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "impactpb", "run", "ur5_hammer_table", "--out",
           str(tmp_path / "run"), "--no-figures"]
    for item in BIG_ERROR:
        cmd += ["--set", item]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, check=True)
    lines = [ln for ln in res.stderr.splitlines() if "URDF limits exceeded" in ln]
    assert len(lines) == 1 and "wrist_1_joint effort" in lines[0]
