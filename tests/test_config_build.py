"""Tests of Experiment.build (impactpb.config.build_*): parts, sizes, errors, batches."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from config_data import DATA, PASSIVE, VALID, raw_valid, write

from impactpb.config import Experiment, load_experiment
from impactpb.errors import ConfigError, PenetrationError, ReferenceDesignError, URDFError

# ================================================================== build (needs the robot)


@pytest.fixture(scope="module")
def built() -> Any:
    return load_experiment(VALID).build()


def test_build_returns_inspectable_parts(built: Any) -> None:
    from impactpb.control import RepetitiveController
    from impactpb.reference import CubicImpactReference
    from impactpb.robot import Robot
    from impactpb.sim import Plant, SimSettings
    from impactpb.surfaces import Plane

    assert isinstance(built.robot, Robot) and built.n == 2
    assert isinstance(built.surface, Plane)
    assert isinstance(built.plant, Plant)
    assert isinstance(built.reference, CubicImpactReference)
    assert isinstance(built.controller, RepetitiveController)
    assert isinstance(built.settings, SimSettings)
    assert built.settings.duration == 0.5 and built.settings.control_rate == 1000.0
    assert built.design.reference is built.reference
    assert built.design.c_wmax > 0 and built.design.c_v > 0
    # q(0) = q_r(0) + dq, v(0) = q̇_r(0) + ddq
    q_r0, v_r0, _ = built.reference.evaluate(0.0)
    np.testing.assert_array_equal(np.asarray(built.initial.q).reshape(-1), q_r0 + [0.1, 0.1])
    np.testing.assert_array_equal(np.asarray(built.initial.v).reshape(-1), v_r0 + [0.5, 1.0])
    assert built.batch_size == 1 and built.initial_distance[0] > 0
    # the reference's impact point is the config's
    np.testing.assert_allclose(built.robot.tip_position(q_r0), [-0.2, -0.3, 0.0], atol=1e-9)


@pytest.mark.parametrize(
    ("overrides", "field", "message"),
    [
        (["controller.kv=[5, 2, 1]"], "controller.kv",
         "expected 2 values for a 2-joint robot, got 3 (from --set)"),
        (["controller.kp=[[1, 0, 0], [0, 1, 0], [0, 0, 1]]"], "controller.kp",
         "expected a scalar, 2 values or a 2x2 matrix for a 2-joint robot, got shape (3, 3)"),
        (["reference.q_seed=[0, 0, 0]"], "reference.q_seed",
         "expected 2 values for a 2-joint robot, got 3 (from --set)"),
        (["robot.damping=[0.1]"], "robot.damping",
         "expected 2 finite values >= 0 [N·m·s/rad] for a 2-joint robot, got [0.1]"),
        (["robot.armature=[0.1, 0, 0]"], "robot.armature",
         "expected 2 finite values >= 0 [kg·m^2] for a 2-joint robot, got [0.1, 0.0, 0.0]"),
        (["initial.dq=[0.1, 0.1, 0.1]", "initial.ddq=[0, 0, 0]"], "initial.dq",
         "expected 2 values for a 2-joint robot, got 3 (from --set)"),
        (["reference.phi_hat=[[1, 0, 0], [0, 1, 0], [0, 0, 1]]"], "reference.phi_hat",
         "expected a 2x2 matrix for a 2-joint robot, got 3x3 (from --set)"),
        (["robot.tip_frame=tipp"], "robot.tip_frame", "unknown tip frame 'tipp'"),
        (["robot.locked_joints=[joint9]"], "robot.locked_joints",
         "unknown joint 'joint9'; movable joints: joint1, joint2"),
        (["batch={size: 2, vary: {initial.dq: {uniform: [[0, 0, 0], 1]}}}"],
         "batch.vary.initial.dq.uniform[0]", "expected a number or 2 values"),
    ],
)
def test_build_checks_sizes_against_the_robot(
    overrides: list[str], field: str, message: str
) -> None:
    exp = load_experiment(VALID, overrides=overrides)
    with pytest.raises(ConfigError) as info:
        exp.build()
    assert info.value.field == field
    assert info.value.message.startswith(message), info.value.message


def test_build_size_error_points_at_the_file_line(tmp_path: Path) -> None:
    raw = raw_valid()
    raw["controller"]["kv"] = [5, 2, 1]
    path = write(tmp_path, raw)
    line = next(i for i, text in enumerate(path.read_text().splitlines(), 1) if "kv:" in text)
    with pytest.raises(ConfigError) as info:
        load_experiment(path).build()
    assert str(info.value) == ("controller.kv: expected 2 values for a 2-joint robot, got 3 "
                               f"(exp.yaml, line {line})")


def test_unknown_robot_and_bad_urdf() -> None:
    raw = raw_valid()
    raw["robot"] = {"example_robot_data": "ur55"}
    with pytest.raises(ConfigError, match=r"^robot\.example_robot_data: unknown arm 'ur55' "
                                          r"\(known names: .*ur5.*\)"):
        Experiment.from_dict(raw).build()
    raw = raw_valid()
    raw["robot"]["urdf"] = str(DATA / "negative_mass_2link.urdf")
    with pytest.raises(URDFError, match=r"negative_mass_2link\.urdf: link 'link2' has a "
                                        r"negative mass -2\.0 kg"):
        Experiment.from_dict(raw).build()
    raw["robot"]["urdf"] = str(DATA / "missing.urdf")
    with pytest.raises(ConfigError, match=r"^robot\.urdf: .*missing\.urdf: file not found"):
        Experiment.from_dict(raw).build()


def test_reference_design_errors_name_the_field() -> None:
    with pytest.raises(ReferenceDesignError, match=r"^reference\.impact_point: impact point "
                       r"\[-0\.1, -0\.3, 0\.0\] m is not on the surface"):
        load_experiment(VALID, overrides=["reference.impact_point=[-0.1, -0.3, 0]"]).build()
    with pytest.raises(ReferenceDesignError,
                       match=r"^reference\.impact_point: .*cannot be reached"):
        load_experiment(VALID, overrides=["surface.point=[-2, 0, 0]",
                                          "reference.impact_point=[-2, 0, 0]"]).build()
    with pytest.raises(ReferenceDesignError,
                       match=r"^reference\.impact_velocity: .*does not enter"):
        load_experiment(VALID, overrides=["reference.impact_velocity=[0.6, 0, 0]"]).build()


def test_initial_state_inside_the_surface() -> None:
    with pytest.raises(PenetrationError, match=r"^initial\.dq: the initial tip is inside the "
                                               r"surface: f = -0\.\d+ m < 0"):
        load_experiment(VALID, overrides=["initial.dq=[-1.0, 0]"]).build()
    with pytest.raises(PenetrationError, match=r"^initial\.q: the initial tip is inside"):
        load_experiment(PASSIVE, overrides=["initial.q=[-2.5, 0]"]).build()


def test_passive_build_has_no_reference() -> None:
    from impactpb.control import ZeroTorque

    b = load_experiment(PASSIVE).build()
    assert b.reference is None and b.design is None
    assert isinstance(b.controller, ZeroTorque)
    np.testing.assert_array_equal(np.asarray(b.initial.q).reshape(-1), [-1.0, -1.0])


def test_batch_samples_are_seeded_and_in_bounds() -> None:
    sets = ["batch={size: 5, seed: 7, vary: {initial.dq: {uniform: [[0.05, 0], [0.1, 0.2]]}, "
            "initial.ddq: {normal: [0, 0.5]}}}"]
    b1 = load_experiment(VALID, overrides=sets).build()
    b2 = load_experiment(VALID, overrides=sets).build()
    assert b1.batch_size == 5
    q1, q2 = np.asarray(b1.initial.q), np.asarray(b2.initial.q)
    assert q1.shape == (5, 2)
    np.testing.assert_array_equal(q1, q2)
    np.testing.assert_array_equal(np.asarray(b1.initial.v), np.asarray(b2.initial.v))
    assert b1.reference is not None
    q_r0, _, _ = b1.reference.evaluate(0.0)
    dq = q1 - q_r0
    assert np.all(dq[:, 0] >= 0.05 - 1e-15) and np.all(dq[:, 0] <= 0.1 + 1e-15)
    assert np.all(dq[:, 1] >= -1e-15) and np.all(dq[:, 1] <= 0.2 + 1e-15)
    assert len({tuple(r) for r in dq}) == 5  # independent samples
    b3 = load_experiment(VALID, overrides=[sets[0].replace("seed: 7", "seed: 8")]).build()
    assert not np.array_equal(np.asarray(b3.initial.q), q1)
