"""Native ticks (``SimSettings.native_ticks``): the compiled tick loop of the shipped PD and
repetitive controllers with the cubic reference on a plane or a sphere reproduces the Python
loop, for a single run and for a batch."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

import impactpb as ipb
from impactpb.config import BuiltExperiment
from impactpb.control import PassivityPD
from impactpb.errors import ConfigError, SimulationError
from impactpb.sim import InitialState, Plant, SimSettings, Trajectory, simulate
from impactpb.sim.kernel import RobotKernel
from impactpb.sim.native_ticks import NATIVE_TICKS_MAX, native_ticks_end
from impactpb.surfaces import Box, Plane, Sphere

TOL = 1e-12
FIELDS = ("t", "kind", "q", "v", "tau", "q_d", "v_d", "sdf", "phase", "force", "in_contact",
          "impact_t", "impact_v_post", "cycle_times")


def _built(name: str, duration: float = 5.0) -> BuiltExperiment:
    return ipb.load_experiment(name, overrides=[f"sim.duration={duration}"]).build()


def _run(
    b: BuiltExperiment, native: bool, **changes: Any
) -> tuple[Trajectory, Any, list[tuple[float, int]]]:
    """The run of ``b`` with the native ticks on or off; fresh controller state each time."""
    controller = changes.pop("controller", None) or b.controller
    plant = changes.pop("plant", None) or b.plant
    initial = changes.pop("initial", None) or b.initial
    settings = dataclasses.replace(b.settings, native_ticks=native, **changes)
    seen: list[tuple[float, int]] = []
    traj = simulate(
        plant, controller, b.reference, initial, settings,
        progress=lambda t, k: seen.append((t, k)),
    )
    return traj, controller, seen


def _spread(b: BuiltExperiment, batch: int, seed: int = 0) -> InitialState:
    """``batch`` initial states around the config's: ±0.05 rad, ±0.5 rad/s."""
    rng = np.random.default_rng(seed)
    q = np.asarray(b.initial.q, dtype=float).reshape(1, -1)
    v = np.asarray(b.initial.v, dtype=float).reshape(1, -1)
    return InitialState(q + rng.uniform(-0.05, 0.05, (batch, q.shape[1])),
                        v + rng.uniform(-0.5, 0.5, (batch, q.shape[1])))


def _assert_agree(a: Trajectory, b: Trajectory) -> None:
    for name in FIELDS:
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        assert x.shape == y.shape, name
        np.testing.assert_allclose(x.astype(float), y.astype(float), rtol=0, atol=TOL,
                                   err_msg=name)


def _assert_same_run(
    fast: Trajectory, slow: Trajectory, seen: tuple[list[Any], list[Any]], memory: np.ndarray,
    controller: Any,
) -> None:
    """The native and the Python run agree: rows, progress reports, step counts, memory."""
    _assert_agree(fast, slow)
    assert seen[0] == seen[1]
    assert fast.meta["steps"] == slow.meta["steps"]
    assert fast.meta["event_steps"] == slow.meta["event_steps"]
    if hasattr(controller, "memory"):
        assert np.abs(memory).max() > 0.0
        np.testing.assert_allclose(memory, controller.memory, rtol=0, atol=TOL)


@pytest.fixture
def kernel_calls(monkeypatch: pytest.MonkeyPatch) -> list[tuple[int, int]]:
    """Spy on RobotKernel.run_ticks: the (k0, k_end) of every call."""
    calls: list[tuple[int, int]] = []
    original = RobotKernel.run_ticks

    def spy(self: RobotKernel, plan: Any, log: Any, k0: int, k_end: int, *args: Any) -> Any:
        calls.append((k0, k_end))
        return original(self, plan, log, k0, k_end, *args)

    monkeypatch.setattr(RobotKernel, "run_ticks", spy)
    return calls


def _native_then_python(
    b: BuiltExperiment, kernel_calls: list[tuple[int, int]], ticks: int, **changes: Any
) -> tuple[Trajectory, Trajectory]:
    """Run ``b`` with the native ticks (at least ``ticks`` of them compiled), then in the
    Python loop (none compiled); assert they are the same run; return both."""
    fast, controller, seen_fast = _run(b, True, **changes)
    memory = np.array(getattr(controller, "memory", np.zeros(1)))
    assert sum(e - k for k, e in kernel_calls) > ticks
    kernel_calls.clear()
    slow, controller, seen_slow = _run(b, False, **changes)
    assert not kernel_calls
    _assert_same_run(fast, slow, (seen_fast, seen_slow), memory, controller)
    return fast, slow


@pytest.mark.parametrize("name", ["paper_2link_pd", "paper_2link"])
def test_native_ticks_reproduce_the_python_loop(
    name: str, kernel_calls: list[tuple[int, int]]
) -> None:
    b = _built(name)
    fast, controller, seen_fast = _run(b, True)
    memory = np.array(getattr(controller, "memory", np.zeros(1)))
    history = [np.array(h) for h in getattr(controller, "cycle_history", ())]
    assert kernel_calls and sum(e - k for k, e in kernel_calls) > 4000
    kernel_calls.clear()
    slow, controller, seen_slow = _run(b, False)
    assert not kernel_calls
    assert int(fast.impact_count) == int(slow.impact_count) >= 3
    _assert_same_run(fast, slow, (seen_fast, seen_slow), memory, controller)
    for h_fast, h_slow in zip(history, getattr(controller, "cycle_history", ()), strict=True):
        np.testing.assert_allclose(h_fast, h_slow, rtol=0, atol=TOL)


@pytest.mark.parametrize("overrides", [
    ["controller.filter=gaussian", "controller.filter_cutoff=40", "controller.leakage=0.01"],
    ["controller.update=literal", "controller.filter=none"],
    ["controller.update=literal", "controller.filter=gaussian"],
    ["controller.beta=[1.0, 0.37]"],
], ids=["causal-gaussian-leakage", "literal", "literal-gaussian", "per-joint-beta"])
def test_native_ticks_reproduce_the_python_loop_with_every_learning_rule(
    overrides: list[str], kernel_calls: list[tuple[int, int]],
) -> None:
    """The update rules and the Q-filter act at cycle commits, in Python, on the buffers the
    native ticks write, and a per-joint β scales the increments: both paths give the same
    run and the same memory."""
    b = ipb.load_experiment("paper_2link", overrides=["sim.duration=5", *overrides]).build()
    fast, controller, _ = _run(b, True)
    assert kernel_calls
    memory = np.array(controller.memory)
    offset = np.array(controller.cycle_memory.phase_offset)
    slow, controller, _ = _run(b, False)
    assert int(fast.impact_count) == int(slow.impact_count) >= 3
    _assert_agree(fast, slow)
    assert np.abs(memory).max() > 0.0
    np.testing.assert_allclose(memory, controller.memory, rtol=0, atol=TOL)
    np.testing.assert_array_equal(offset, controller.cycle_memory.phase_offset)


@pytest.mark.parametrize("name", ["paper_2link_pd", "paper_2link"])
def test_native_ticks_saturate_the_torque_as_the_python_loop(
    name: str, kernel_calls: list[tuple[int, int]]
) -> None:
    """controller.torque_limit: the kernel clips τ as Controller.torque does."""
    limit = np.array([3.0, 2.5])
    b = ipb.load_experiment(name, overrides=["sim.duration=5",
                                             "controller.torque_limit=[3.0, 2.5]"]).build()
    fast, slow = _native_then_python(b, kernel_calls, 4000)
    tau = np.abs(np.asarray(fast.tau))
    assert np.all(tau <= limit) and np.all(np.isclose(tau, limit).sum(axis=0) > 50)
    assert int(fast.impact_count) == int(slow.impact_count) >= 3


def test_native_ticks_with_log_every_and_a_batch_of_one() -> None:
    b = _built("paper_2link", 3.0)
    _assert_agree(_run(b, True, log_every=3)[0], _run(b, False, log_every=3)[0])
    batch = dataclasses.replace(
        b, initial=InitialState(b.initial.q, b.initial.v)  # (1, n): batch layout
    )
    assert batch.initial.batched
    fast, slow = _run(batch, True)[0], _run(batch, False)[0]
    for name in ("q", "v", "tau", "impact_t"):
        np.testing.assert_allclose(getattr(fast, name), getattr(slow, name), rtol=0, atol=TOL)


@pytest.mark.parametrize(("name", "threads"), [("paper_2link", 2), ("paper_2link_pd", 1)])
def test_native_ticks_reproduce_the_python_loop_in_a_batch(
    name: str, threads: int, kernel_calls: list[tuple[int, int]]
) -> None:
    """Twelve robots from spread initial states: the same rows, impacts, memory and step
    counts as the Python loop; and each robot's run is its run alone."""
    b = _built(name, 3.0)
    spread = _spread(b, 12)
    fast, slow = _native_then_python(b, kernel_calls, 1000, initial=spread, threads=threads)
    assert int(np.sum(fast.impact_count)) == int(np.sum(slow.impact_count)) >= 24
    alone = InitialState(spread.q[5], spread.v[5])
    one = _run(b, True, initial=alone)[0]
    for field in ("q", "v", "tau", "impact_t"):
        x = np.asarray(getattr(fast.robot(5), field))
        y = np.asarray(getattr(one, field))
        if field != "impact_t":  # the single layout also has event rows
            y = y[np.asarray(one.kind) == 0]
        np.testing.assert_array_equal(x, y, err_msg=field)


def test_a_batch_with_sustained_contact_reproduces_the_python_loop(
    kernel_calls: list[tuple[int, int]],
) -> None:
    """Plastic impacts (e = 0) bring robots into sustained contact, where the ticks go back to
    Python while any robot is in contact: the same run as the Python loop throughout."""
    b = ipb.load_experiment("paper_2link_pd", overrides=["sim.duration=3",
                                                         "impact.restitution=0"]).build()
    spread = _spread(b, 6, seed=1)
    fast = _run(b, True, initial=spread)[0]
    assert kernel_calls
    slow = _run(b, False, initial=spread)[0]
    assert fast.contact_start.size > 0 and np.array_equal(fast.contact_start,
                                                          slow.contact_start)
    _assert_agree(fast, slow)


def test_a_native_call_is_bounded_in_robot_ticks(kernel_calls: list[tuple[int, int]]) -> None:
    """One GIL-free call runs at most NATIVE_TICKS_MAX robot-ticks (Ctrl-C waits for it),
    at least one tick: 64 robots far from any surface take calls of 156 ticks."""
    assert native_ticks_end(0, 10**6, 1e-3, None) == NATIVE_TICKS_MAX
    assert native_ticks_end(5, 10**6, 1e-3, None, 1024) == 5 + NATIVE_TICKS_MAX // 1024
    assert native_ticks_end(5, 10**6, 1e-3, None, 10 * NATIVE_TICKS_MAX) == 6
    b = _built("paper_2link_pd", 1.0)
    far = Plant(b.plant.robot, Plane((-5.0, 0.0, 0.0), (1.0, 0.0, 0.0)), b.plant.restitution)
    traj = _run(b, True, plant=far, initial=_spread(b, 64), progress_interval=10.0)[0]
    assert int(np.sum(traj.impact_count)) == 0
    lengths = [e - k for k, e in kernel_calls]
    assert max(lengths) == NATIVE_TICKS_MAX // 64 and sum(lengths) == 999


# a sphere of radius 10 m touching the paper's wall f = x + 0.2 at the impact point
BALL = Sphere((-10.2, -0.3, 0.0), 10.0)


@pytest.mark.parametrize("name", ["paper_2link_pd", "paper_2link"])
def test_native_ticks_on_a_sphere_reproduce_the_python_loop(
    name: str, kernel_calls: list[tuple[int, int]]
) -> None:
    b = _built(name)
    plant = Plant(b.plant.robot, BALL, b.plant.restitution)
    fast, slow = _native_then_python(b, kernel_calls, 4000, plant=plant)
    assert int(fast.impact_count) == int(slow.impact_count) >= 3


def test_native_ticks_on_the_shipped_sphere_in_a_batch(
    kernel_calls: list[tuple[int, int]],
) -> None:
    """The Panda striking its sphere (n = 7, 5 kHz), four robots on two threads."""
    b = _built("panda_strike_sphere", 1.2)
    spread = _spread(b, 4, seed=2)
    fast, slow = _native_then_python(b, kernel_calls, 4000, initial=spread, threads=2)
    assert int(np.sum(fast.impact_count)) == int(np.sum(slow.impact_count)) >= 4


def test_ineligible_runs_use_the_python_loop_and_say_why(
    kernel_calls: list[tuple[int, int]],
) -> None:
    b = _built("paper_2link_pd", 3.0)
    assert _run(b, True)[0].meta["tick_loop"] == "compiled" and kernel_calls
    kernel_calls.clear()
    # a box whose face x = -0.2 is the paper's wall around the impact point
    block = Box((-1.2, -0.3, 0.0), (1.0, 5.0, 5.0))
    kv = np.array([[5.0, 0.1], [0.1, 2.0]])
    for changes, why in [
        ({"plant": Plant(b.plant.robot, block, b.plant.restitution)}, "the surface Box"),
        ({"controller": PassivityPD(kv, np.diag([25.0, 4.0]))}, "not diagonal"),
        ({"substeps": 2}, "sim.substeps > 1"),
    ]:
        traj, _, _ = _run(b, True, **changes)
        assert int(traj.impact_count) >= 2 and not kernel_calls
        assert why in traj.meta["tick_loop"], changes
    assert _run(b, False)[0].meta["tick_loop"] == "SimSettings.native_ticks is off"


def test_divergence_inside_native_ticks_is_reported_at_its_tick(
    kernel_calls: list[tuple[int, int]],
) -> None:
    b = _built("paper_2link_pd", 2.0)
    far = Plant(b.plant.robot, Plane((-5.0, 0.0, 0.0), (1.0, 0.0, 0.0)), b.plant.restitution)
    wild = PassivityPD([30.0, 30.0], [25.0, 4.0])  # |q̇| passes 100 rad/s at t ≈ 1.18 s
    errors = []
    for native in (True, False):
        with pytest.raises(SimulationError, match="max_speed") as info:
            _run(b, native, plant=far, controller=wild, max_speed=100.0)
        errors.append(info.value)
    fast, slow = errors
    assert fast.time == slow.time and 0.5 < fast.time < 2.0
    k0, k_end = kernel_calls[-1]  # the tick that diverged ran in the kernel
    assert k0 < round(fast.time * 1000) <= k_end
    assert fast.cause == slow.cause
    ft, st = fast.trajectory, slow.trajectory
    assert ft.t[-1] <= fast.time and ft.t.size > 10
    _assert_agree(ft, st)


def test_native_ticks_setting_is_validated() -> None:
    with pytest.raises(ConfigError, match="native_ticks"):
        SimSettings(duration=1.0, native_ticks="yes")  # type: ignore[arg-type]
    assert "native_ticks" not in SimSettings(duration=1.0).as_dict()


@pytest.mark.parametrize("interval", [0.0004, 0.0123, 1.0])
def test_native_ticks_report_progress_as_the_python_loop(interval: float) -> None:
    b = _built("paper_2link", 2.5)
    fast = _run(b, True, progress_interval=interval)[2]
    slow = _run(b, False, progress_interval=interval)[2]
    assert fast == slow and len(fast) > 2
