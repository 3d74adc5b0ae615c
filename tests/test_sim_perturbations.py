"""Plant perturbations (``plant:``): applied by the simulator only, bit for bit off when absent."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from call_counter import count_calls
from numpy.typing import NDArray

import impactpb as ipb
from impactpb.control import PassivityPD
from impactpb.errors import ConfigError
from impactpb.sim import Plant, simulate
from impactpb.sim.native_ticks import native_plan
from impactpb.sim.perturbations import PerturbedIO, PlantPerturbations, start_run

FloatArray = NDArray[np.float64]


def _built(*sets: str, duration: float = 4.0) -> Any:
    return ipb.load_experiment("paper_2link", [f"sim.duration={duration}", *sets]).build()


def _restitutions(traj: Any) -> FloatArray:
    """Normal speed after / before of every impact of a trajectory [-]."""
    pre = np.asarray(traj.impact_speed_pre)
    post = np.asarray(traj.impact_speed_post)
    keep = pre > 1e-3
    return post[keep] / pre[keep]


class _Spy(PassivityPD):
    """The shipped PD that records the states it is given (what the controller measures)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.seen: list[tuple[FloatArray, FloatArray]] = []

    def torque(self, s: Any, q: Any, v: Any, q_d: Any, v_d: Any) -> FloatArray:
        self.seen.append((np.array(q[0]), np.array(v[0])))
        return super().torque(s, q, v, q_d, v_d)


def _spy_run(b: Any, **pert: Any) -> tuple[_Spy, Any]:
    ctrl = _Spy(n=2, kv=b.controller.kv.matrix, kp=b.controller.kp.matrix)
    plant = Plant(b.plant.robot, b.surface, b.plant.restitution, PlantPerturbations(**pert))
    traj = simulate(plant, ctrl, b.reference, b.initial, b.settings)
    return ctrl, traj


# ----------------------------------------------------------------------------- off


def test_an_empty_plant_section_changes_nothing_bit_for_bit() -> None:
    ref = _built().run()
    same = _built("plant={}").run()
    for key in ("t", "q", "v", "tau", "impact_t", "impact_v_post"):
        assert np.array_equal(getattr(ref, key), getattr(same, key)), key
    assert _built("plant={}").plant.perturbations is None


def test_native_ticks_are_refused_for_perturbed_measurements_or_friction() -> None:
    b = _built()

    def plan(pert: PlantPerturbations | None) -> Any:
        plant = Plant(b.plant.robot, b.surface, b.plant.restitution, perturbations=pert)
        return native_plan(b.settings, b.controller, b.reference, plant, 2)

    assert plan(None) is not None
    for pert in (PlantPerturbations(delay=1), PlantPerturbations(noise_v=0.01),
                 PlantPerturbations(coulomb=[0.1]),
                 PlantPerturbations(torque_limit=[5.0], delay=1)):
        assert plan(pert) is None, pert
    assert plan(PlantPerturbations(torque_limit=[5.0])) is not None
    assert plan(PlantPerturbations(restitution_range=(0.3, 0.7))) is not None


def _native_and_python(monkeypatch: pytest.MonkeyPatch, b: Any) -> tuple[Any, Any]:
    """The built experiment's run on the compiled ticks (checked to take them), then on the
    Python ticks."""
    from impactpb.sim.kernel import RobotKernel

    calls = count_calls(monkeypatch, RobotKernel, "run_ticks")
    fast = b.run()
    assert calls
    calls.clear()
    slow = dataclasses.replace(b, settings=dataclasses.replace(b.settings,
                                                               native_ticks=False)).run()
    assert not calls
    return fast, slow


def test_a_restitution_drawn_per_impact_keeps_the_native_ticks(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Only the event path (in Python) applies a sampled law: the compiled ticks run, and
    the run, its draws included, is the Python loop's."""
    b = _built("plant.restitution={uniform: [0.3, 0.7]}", "plant.seed=4", duration=6.0)
    fast, slow = _native_and_python(monkeypatch, b)
    ratio = _restitutions(fast)
    assert ratio.size >= 5 and np.ptp(ratio) > 0.05
    for name in ("t", "q", "v", "tau", "impact_t", "impact_v_post"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name), err_msg=name)


@pytest.mark.parametrize(("name", "sets"), [
    ("studies/f_torque_1p2x", ()),
    ("studies/f_torque_1p2x_pd", ()),
    ("studies/f_torque_1p2x", ("controller.torque_limit=[5.0, 8.0]",)),
], ids=["repetitive", "pd", "and-a-controller-limit"])
def test_a_plant_torque_limit_alone_keeps_the_native_ticks(
    monkeypatch: pytest.MonkeyPatch, name: str, sets: tuple[str, ...]
) -> None:
    """The plant's saturation, its only perturbation, is applied by the compiled ticks (with
    the controller's own limit: the tighter one): the Python loop's run bit for bit."""
    b = ipb.load_experiment(name, ["sim.duration=6", *sets]).build()
    limit = b.plant.perturbations.torque_limit
    fast, slow = _native_and_python(monkeypatch, b)
    tau = np.abs(np.asarray(fast.tau))
    if sets:
        limit = np.minimum(limit, [5.0, 8.0])
    assert np.all(tau <= limit) and np.any(np.isclose(tau, limit).sum(axis=0) > 20)
    assert int(fast.impact_count) >= 4
    for field in ("t", "q", "v", "tau", "impact_t", "impact_v_post", "cycle_times"):
        np.testing.assert_array_equal(getattr(fast, field), getattr(slow, field), err_msg=field)


# ---------------------------------------------------------------------- restitution


def test_plant_restitution_is_the_plants_and_the_design_keeps_impact_restitution() -> None:
    b = _built("impact.restitution=0.2", "plant.restitution=0.5")
    assert b.plant.restitution == 0.5
    assert b.design.restitution == 0.2  # Φ̂ = Φ(q_r(Td)) with the assumed e
    ratio = _restitutions(b.run())
    assert ratio.size >= 3
    np.testing.assert_allclose(ratio, 0.5, atol=1e-9)


def test_per_impact_uniform_restitution_is_drawn_and_seeded() -> None:
    b = _built("plant.restitution={uniform: [0.3, 0.7]}", "plant.seed=4", duration=6.0)
    assert b.plant.perturbations.restitution_range == (0.3, 0.7)
    first = b.run()
    ratio = _restitutions(first)
    assert ratio.size >= 5
    assert np.all((ratio >= 0.3 - 1e-9) & (ratio <= 0.7 + 1e-9))
    assert np.ptp(ratio) > 0.02  # not one value
    again = _built("plant.restitution={uniform: [0.3, 0.7]}", "plant.seed=4",
                   duration=6.0).run()
    assert np.array_equal(again.impact_v_post, first.impact_v_post)  # a run repeated
    assert np.array_equal(b.run().impact_v_post, first.impact_v_post)  # built once, run twice
    other = _built("plant.restitution={uniform: [0.3, 0.7]}", "plant.seed=5",
                   duration=6.0).run()
    assert not np.array_equal(other.impact_v_post[:3], again.impact_v_post[:3])


# ------------------------------------------------------------ torque limit, delay, noise


def test_torque_limit_saturates_the_applied_torque() -> None:
    free = _built().run()
    peak = np.abs(free.tau).max(axis=0)
    limit = [0.5 * float(peak[0]), 0.5 * float(peak[1])]
    traj = _built(f"plant.torque_limit={limit}").run()
    assert np.all(np.abs(traj.tau) <= np.array(limit) + 1e-12)
    assert np.any(np.isclose(np.abs(traj.tau), limit))
    assert not np.allclose(traj.q, free.q)


def test_delay_hands_the_controller_the_state_of_d_ticks_before() -> None:
    b = _built(duration=0.05)
    spy, traj = _spy_run(b, delay=3)
    ticks = traj.kind == 0
    q_ticks = traj.q[ticks]
    seen = np.array([q for q, _ in spy.seen])
    np.testing.assert_array_equal(seen[:4], np.repeat(q_ticks[:1], 4, axis=0))
    np.testing.assert_array_equal(seen[3:40], q_ticks[:37])


def test_noise_is_gaussian_with_the_given_std_and_seeded() -> None:
    b = _built(duration=2.0)
    spy, traj = _spy_run(b, noise_q=1e-3, noise_v=1e-1, seed=7)
    q_ticks = traj.q[traj.kind == 0][:-1]
    v_ticks = traj.v[traj.kind == 0][:-1]
    seen_q = np.array([q for q, _ in spy.seen])[: len(q_ticks)]
    seen_v = np.array([v for _, v in spy.seen])[: len(v_ticks)]
    assert np.std(seen_q - q_ticks) == pytest.approx(1e-3, rel=0.05)
    assert np.std(seen_v - v_ticks) == pytest.approx(1e-1, rel=0.05)
    assert abs(np.mean(seen_q - q_ticks)) < 1e-4
    spy2, _ = _spy_run(b, noise_q=1e-3, noise_v=1e-1, seed=7)
    assert np.array_equal(spy.seen[10][0], spy2.seen[10][0])


def test_perturbed_io_measures_delays_and_saturates() -> None:
    pert = PlantPerturbations(delay=2, torque_limit=np.array([1.0, 2.0]))
    io = PerturbedIO(pert, 1, 2, np.random.default_rng(0))
    states = [np.full((1, 2), float(k)) for k in range(5)]
    got = [float(io.measure(s, s)[0][0, 0]) for s in states]
    assert got == [0.0, 0.0, 0.0, 1.0, 2.0]
    np.testing.assert_array_equal(io.actuate(np.array([[3.0, -3.0]])), [[1.0, -2.0]])


# ------------------------------------------------------------------ friction, masses


def test_coulomb_friction_is_a_smoothed_sign_held_over_the_step() -> None:
    pert = PlantPerturbations(coulomb=np.array([0.3, 0.1]), coulomb_speed=0.01)
    io = PerturbedIO(pert, 1, 2, np.random.default_rng(0))
    v = np.array([[1.0, -0.005]])
    tau = io.plant_torque(np.zeros((1, 2)), v)
    np.testing.assert_allclose(tau, [[-0.3 * np.tanh(100.0), -0.1 * np.tanh(-0.5)]])
    free = _built().run()
    rubbed = _built("plant.friction={coulomb: 0.5}").run()
    assert not np.allclose(free.q, rubbed.q)


def test_viscous_friction_and_mass_scale_change_the_plant_arm_only() -> None:
    b = _built("plant.robot={mass_scale: [1.2, 0.8]}", "plant.friction={viscous: 0.1}")
    nominal = _built()
    q = np.array(nominal.design.q_impact)
    m_nom = np.asarray(nominal.robot.mass_matrix(q))
    assert np.array_equal(b.robot.mass_matrix(q), m_nom)  # the design's arm
    np.testing.assert_allclose(b.plant.robot.damping, [0.1, 0.1])
    masses = [b.plant.robot.model.inertias[j].mass for j in (1, 2)]
    np.testing.assert_allclose(masses, [3.0 * 1.2, 2.0 * 0.8])
    np.testing.assert_array_equal(b.design.q_impact, nominal.design.q_impact)
    assert not np.allclose(b.plant.robot.mass_matrix(q), m_nom)


# ------------------------------------------------------------------------- config


@pytest.mark.parametrize(
    ("setting", "field"),
    [
        ("plant.restitution=1.5", "plant.restitution"),
        ("plant.restitution={uniform: [0.7, 0.3]}", "plant.restitution"),
        ("plant.torque_limit=[1.0, 2.0, 3.0]", "plant.torque_limit"),
        ("plant.torque_limit=-1.0", "plant.torque_limit"),
        ("plant.delay=-1", "plant.delay"),
        ("plant.noise={q: -0.1}", "plant.noise.q"),
        ("plant.robot={mass_scale: [1.0, 1.0, 1.0]}", "plant.robot.mass_scale"),
        ("plant.wind=3", "plant"),
    ],
)
def test_bad_plant_settings_name_the_field(setting: str, field: str) -> None:
    with pytest.raises(ConfigError) as info:
        _built(setting)
    assert field in str(info.value)


def test_start_run_without_perturbations_keeps_the_plants_law() -> None:
    b = _built()
    io, law = start_run(None, b.plant.impact_law, 1, 2)
    assert io is None and law is b.plant.impact_law
    io, law = start_run(PlantPerturbations(restitution_range=(0.3, 0.7)), law, 1, 2)
    assert io is None and law is not b.plant.impact_law


def test_plant_robot_from_another_urdf_is_that_arm(tmp_path: Path) -> None:
    """A URDF whose link2 is 20 % heavier is the plant the mass scale [1, 1.2] makes."""
    import re

    from impactpb.shipped import robot_path

    text = robot_path("uemura_2link").read_text()
    masses = re.findall(r'<mass value="([0-9.eE+-]+)"', text)
    heavier = text.replace(f'<mass value="{masses[1]}"',
                           f'<mass value="{float(masses[1]) * 1.2!r}"', 1)
    urdf = tmp_path / "heavier_2link.urdf"
    urdf.write_text(heavier)
    base = ["sim.duration=2"]
    by_urdf = ipb.load_experiment("paper_2link", overrides=[*base, f"plant.robot.urdf={urdf}"])
    by_scale = ipb.load_experiment("paper_2link",
                                   overrides=[*base, "plant.robot.mass_scale=[1.0, 1.2]"])
    a, b = by_urdf.build(), by_scale.build()
    assert a.plant.robot is not a.robot  # the design and the controller keep the nominal arm
    np.testing.assert_allclose(a.plant.robot.mass_matrix([0.3, -0.2]),
                               b.plant.robot.mass_matrix([0.3, -0.2]), rtol=1e-12)
    ta, tb = a.run(), b.run()
    np.testing.assert_allclose(np.asarray(ta.q), np.asarray(tb.q), rtol=0, atol=1e-9)
    assert a.experiment.config.plant.robot.urdf == str(urdf)


def test_plant_robot_urdf_with_other_joints_is_refused(tmp_path: Path) -> None:
    from impactpb.shipped import robot_path

    text = robot_path("uemura_2link").read_text().replace('name="joint2"', 'name="elbow"')
    urdf = tmp_path / "renamed.urdf"
    urdf.write_text(text)
    with pytest.raises(ConfigError, match="plant.robot.urdf: .*not the nominal arm's"):
        ipb.load_experiment("paper_2link", overrides=[f"plant.robot.urdf={urdf}"]).build()


def test_sampled_restitution_draws_one_e_per_impact_of_a_batch() -> None:
    """Impacts handed to the law together draw one e each, in order, from the run's stream."""
    from impactpb.impact import ImpactLaw
    from impactpb.sim.perturbations import SampledRestitutionLaw

    b = _built()
    base = b.plant.impact_law
    law = SampledRestitutionLaw(base, 0.3, 0.7, np.random.default_rng(11))
    rng = np.random.default_rng(2)
    qb = rng.uniform(-1.0, 1.0, (3, 2))
    vb = rng.normal(size=(3, 2))
    with pytest.raises(ipb.ImpactError):  # the law still checks the contact
        law.apply(qb, vb)
    assert law.draws == []  # the failed call applied no impact
    law = SampledRestitutionLaw(base, 0.3, 0.7, np.random.default_rng(11))
    q_wall = np.array([b.reference.q_impact] * 3)
    batch = law.apply(q_wall, vb)
    single = law.apply(q_wall[0], vb[0])
    expected = np.random.default_rng(11).uniform(0.3, 0.7, 4)
    np.testing.assert_array_equal(law.draws, expected)
    for j in range(3):
        own = ImpactLaw(base.robot, base.surface, float(expected[j])).apply(q_wall[j], vb[j])
        np.testing.assert_allclose(batch.robot(j).v_post, own.v_post, rtol=0, atol=1e-14)
    own = ImpactLaw(base.robot, base.surface, float(expected[3])).apply(q_wall[0], vb[0])
    np.testing.assert_allclose(single.v_post, own.v_post, rtol=0, atol=1e-14)
