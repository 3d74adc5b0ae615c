"""MuJoCo as a second plant (impactpb.mujoco_engine): the model, the contact rule, the loop."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

import impactpb as ipb
from impactpb.control import ZeroTorque
from impactpb.errors import ConfigError
from impactpb.sim import InitialState, Plant, SimSettings, simulate

mujoco = pytest.importorskip("mujoco")

from impactpb.mujoco_engine import damping_ratio, simulate_mujoco, solref  # noqa: E402
from impactpb.mujoco_engine.contact import SOLIMP  # noqa: E402
from impactpb.mujoco_engine.mjcf import compare_models, robot_mjcf  # noqa: E402


@pytest.mark.parametrize("name", ["paper_2link", "panda_strike_sphere", "ur5_hammer_table"])
def test_the_mjcf_is_pinocchio_s_model(name: str) -> None:
    built = ipb.load_experiment(name).build()
    xml = robot_mjcf(built.robot, built.plant.surface, 1e-3, solref(0.5, 4e-3, 1e-3), SOLIMP)
    diff = compare_models(built.robot, mujoco.MjModel.from_xml_string(xml))
    assert diff["mass"] <= 1e-9
    assert diff["mass_matrix"] <= 1e-9
    assert diff["bias_forces"] <= 1e-9
    assert diff["tip"] <= 1e-9


def test_free_flight_agrees_with_the_native_plant() -> None:
    """Controller none, the wall out of reach: both RK4 plants give the same q(t)."""
    built = ipb.load_experiment("paper_2link").build()
    far = ipb.Plane(point=[-5.0, 0.0, 0.0], normal=[1.0, 0.0, 0.0])
    plant = Plant(built.robot, far, 0.5)
    initial = InitialState([0.3, -0.4], [2.0, -1.0])
    settings = SimSettings(duration=1.0)
    ours = simulate(plant, ZeroTorque(2), None, initial, settings)
    theirs = simulate_mujoco(plant, ZeroTorque(2), None, initial, settings)
    assert ours.n_impacts == theirs.n_impacts == 0
    assert np.abs(np.asarray(ours.q) - np.asarray(theirs.q)).max() <= 1e-6
    assert theirs.meta["engine"] == "mujoco"


def test_the_contact_rule_inverts_the_spring_damper_restitution() -> None:
    for e in (0.1, 0.5, 0.9):
        z = damping_ratio(e)
        assert math.exp(-z * math.pi / math.sqrt(1 - z * z)) == pytest.approx(e, rel=1e-12)
    assert damping_ratio(0.0) == 1.0
    k, b = solref(0.0, 2e-3, 1e-4)
    assert k == pytest.approx(-(math.pi / 2e-3) ** 2) and b == pytest.approx(-2 * math.pi / 2e-3)
    with pytest.raises(ValueError, match="at least 4 MuJoCo steps"):
        solref(0.5, 2e-3, 1e-3)


def test_one_bounce_keeps_about_the_restitution() -> None:
    """A spinning pendulum hits a wall once: same impact time, e close to the rule's."""
    robot = ipb.Robot.from_urdf(ipb.shipped.robot_path("pendulum_1link"), tip_frame="tip",
                                gravity=(0, 0, 0), damping=(0.0,))
    plant = Plant(robot, ipb.Plane(point=[0.3, 0.0, 0.0], normal=[-1.0, 0.0, 0.0]), 0.5)
    initial = InitialState([math.pi / 2], [-3.0])
    settings = SimSettings(duration=1.0, substeps=10)
    theirs = simulate_mujoco(plant, ZeroTorque(1), None, initial, settings, contact_time=2e-3)
    ours = simulate(plant, ZeroTorque(1), None, initial, settings)
    assert theirs.n_impacts == ours.n_impacts == 1
    assert abs(theirs.impact_t[0] - ours.impact_t[0]) <= 1e-4
    e_eff = float(theirs.impact_speed_post[0] / theirs.impact_speed_pre[0])
    assert 0.45 <= e_eff <= 0.65  # the rule's e = 0.5; MuJoCo's impedance adds a little


def test_the_paper_run_converges_on_a_2_ms_contact() -> None:
    built = ipb.load_experiment("paper_2link").build()
    settings = dataclasses.replace(built.settings, substeps=4)
    traj = simulate_mujoco(built.plant, built.controller, built.reference, built.initial,
                           settings, contact_time=2e-3)
    t = np.asarray(traj.t)
    late = (t >= 15.0) & (t <= 20.0)
    assert traj.n_impacts >= 15
    assert np.abs(np.asarray(traj.q) - np.asarray(traj.q_d))[late].max() <= 0.02


def test_what_mujoco_cannot_represent_is_a_config_error() -> None:
    built = ipb.load_experiment("paper_2link").build()
    inverted = Plant(built.robot, ipb.Inverted(ipb.Sphere(center=[0, 0, 0], radius=2.0)), 0.5)
    with pytest.raises(ConfigError, match="no MuJoCo geometry"):
        simulate_mujoco(inverted, ZeroTorque(2), None, InitialState([0.3, -0.4], [0, 0]),
                        SimSettings(duration=0.01))
    with pytest.raises(ConfigError, match="one robot"):
        simulate_mujoco(built.plant, ZeroTorque(2), None,
                        InitialState([[0.3, -0.4], [0.2, -0.4]], [[0, 0], [0, 0]]),
                        SimSettings(duration=0.01))


def test_a_tip_inside_the_surface_is_refused() -> None:
    from impactpb.errors import PenetrationError

    built = ipb.load_experiment("paper_2link").build()
    q = np.asarray(built.initial.q)[0]
    x = built.robot.tip_position(q)
    inside = Plant(built.robot, ipb.Plane(point=x + [0.01, 0.0, 0.0], normal=[1.0, 0.0, 0.0]),
                   0.5)
    with pytest.raises(PenetrationError, match="inside the surface"):
        simulate_mujoco(inside, ZeroTorque(2), None, InitialState(q, [0.0, 0.0]),
                        SimSettings(duration=0.01, substeps=2))


def test_plant_engine_mujoco_from_the_config(tmp_path: Any) -> None:
    from impactpb.cli import main

    sets = ["plant.engine=mujoco", "plant.contact_time=0.004", "sim.duration=2.5"]
    traj = ipb.load_experiment("paper_2link", overrides=sets).run()
    assert traj.meta["engine"] == "mujoco" and traj.meta["contact_time"] == 0.004
    assert traj.n_impacts >= 2
    args = [a for s in sets for a in ("--set", s)]
    assert main(["run", "paper_2link", *args, "--out", str(tmp_path / "r"), "--no-figures"]) == 0
    assert ipb.outputs.load_run(tmp_path / "r").metrics["impacts"] == traj.n_impacts
    with pytest.raises(ConfigError, match="plant.engine"):
        ipb.load_experiment("paper_2link", overrides=[*sets, "plant.delay=1"]).run()
