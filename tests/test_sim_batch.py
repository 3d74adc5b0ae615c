"""Batch runs reproduce single runs (one loop: the kernel steps every row alone; per-robot
event handling at each robot's own time).

Oracle: eight single runs of the same initial states; the batch log has tick rows only, so
the single runs' tick rows are compared.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

from impactpb.control import PassivityPD, RepetitiveController
from impactpb.errors import SimulationError
from impactpb.reference import CubicImpactReference, design_cubic_reference
from impactpb.robot import Robot
from impactpb.sim import InitialState, Plant, SimSettings, Trajectory, simulate
from impactpb.sim.trajectory import ROW_TICK
from impactpb.surfaces import Plane, Sphere

WALL = Plane((-0.2, 0.0, 0.0), (1.0, 0.0, 0.0))
FloatArray = NDArray[np.float64]


@pytest.fixture(scope="module")
def paper_setup(paper_robot: Robot) -> CubicImpactReference:
    designed = design_cubic_reference(
        paper_robot, WALL, [-0.2, -0.3, 0.0], [-0.7, 0.0, 0.0], 1.0, 0.3, [-1.4, -1.9], 0.5
    )
    return designed.reference


def _errors(batch: int) -> tuple[np.ndarray, np.ndarray]:
    """Initial errors around the paper's Δq(0) = (0.2π, 0.2π): the tips start 0.2-0.4 m out."""
    rng = np.random.default_rng(7)
    dq = 0.2 * np.pi * rng.uniform(0.5, 1.0, (batch, 2))
    ddq = rng.uniform(-2.0, 2.0, (batch, 2))
    return dq, ddq


def _compare(single: Trajectory, sliced: Trajectory, exact: bool = False) -> None:
    """Tick rows and impacts equal to 1e-12 (``exact``: bit for bit)."""
    ticks = single.kind == ROW_TICK
    if exact:
        for name in ("q", "v", "tau", "q_d", "v_d", "sdf", "phase", "force"):
            np.testing.assert_array_equal(getattr(single, name)[ticks], getattr(sliced, name),
                                          err_msg=name)
        for name in ("impact_t", "impact_v_post", "cycle_times"):
            np.testing.assert_array_equal(getattr(single, name), getattr(sliced, name),
                                          err_msg=name)
    assert ticks.sum() == sliced.t.size
    np.testing.assert_array_equal(single.t[ticks], sliced.t)
    for name in ("q", "v", "tau", "q_d", "v_d", "sdf", "phase", "force"):
        np.testing.assert_allclose(
            getattr(single, name)[ticks], getattr(sliced, name), rtol=0, atol=1e-12, err_msg=name
        )
    np.testing.assert_array_equal(single.in_contact[ticks], sliced.in_contact)
    assert single.n_impacts == sliced.n_impacts
    for name in (
        "impact_t", "impact_q", "impact_v_pre", "impact_v_post", "impact_ke_pre",
        "impact_ke_post", "impact_impulse", "impact_speed_pre", "impact_speed_post",
        "cycle_times", "contact_start", "contact_end",
    ):
        np.testing.assert_allclose(
            getattr(single, name), getattr(sliced, name), rtol=0, atol=1e-12, err_msg=name
        )


@pytest.mark.parametrize("controller_type", ["pd", "repetitive"])
def test_batch_of_eight_equals_eight_single_runs(
    paper_robot: Robot, paper_setup: CubicImpactReference, controller_type: str
) -> None:
    reference = paper_setup
    dq, ddq = _errors(8)
    plant = Plant(paper_robot, WALL, 0.5)
    settings = SimSettings(duration=2.5)

    def controller() -> PassivityPD | RepetitiveController:
        if controller_type == "pd":
            return PassivityPD([5.0, 2.0], [25.0, 4.0])
        return RepetitiveController([5.0, 2.0], [25.0, 4.0], alpha=5.0, beta=1.0, dt=1e-3,
                                    horizon=1.3)

    batch = simulate(plant, controller(), reference, InitialState.from_errors(reference, dq, ddq),
                     settings)
    assert batch.is_batch and batch.n_robots == 8
    counts = batch.impact_count
    assert counts.min() >= 2
    # the robots hit at different times, some of them inside the same RK4 step
    first = batch.impact_t[:, 0]
    assert np.unique(first).size == 8 and np.ptp(first) > 1e-3
    steps = np.floor(first / settings.step)
    assert np.unique(steps).size < 8
    for i in range(8):
        single = simulate(
            plant, controller(), reference, InitialState.from_errors(reference, dq[i], ddq[i]),
            settings,
        )
        assert not single.is_batch
        # the kernel steps each row alone and the reference's rows are its single
        # evaluations: bit for bit
        _compare(single, batch.robot(i), exact=True)


class _RowwiseReference:
    """A reference whose rows are computed one at a time (B-independent arithmetic).

    A user reference may evaluate a batch with other arithmetic than one phase (a matrix
    product): the results can differ in the last bit, and a slow landing (mm/s) turns such
    a 1e-16 m difference into one 4.5e-13 s step of the canonical event-time grid, a
    legitimate 1e-12-level difference. With B-independent inputs the batch must be
    *bitwise* identical to the single runs, which this wrapper lets the test require.
    (``CubicImpactReference`` itself is row-independent: see test_reference.)
    """

    def __init__(self, reference: CubicImpactReference) -> None:
        self.reference = reference
        self.n, self.period, self.overrun = reference.n, reference.period, reference.overrun

    def evaluate(self, s: float | ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        phases = np.asarray(s, dtype=np.float64)
        if phases.ndim == 0:
            return self.reference.evaluate(float(phases))
        rows = [self.reference.evaluate(float(x)) for x in phases]
        q, v, a = (np.array([row[k] for row in rows]) for k in range(3))
        return q, v, a


def test_batch_with_sustained_contact_is_bitwise_single_runs(
    paper_robot: Robot, paper_setup: CubicImpactReference
) -> None:
    """e = 0: robots land, rest and release at their own times inside the batch."""
    reference = _RowwiseReference(paper_setup)
    dq, ddq = _errors(4)
    plant = Plant(paper_robot, WALL, 0.0)
    settings = SimSettings(duration=2.0)
    ctrl = PassivityPD([5.0, 2.0], [25.0, 4.0])
    batch = simulate(plant, ctrl, reference, InitialState.from_errors(reference, dq, ddq), settings)
    assert batch.contact_start.size >= 4
    assert batch.in_contact.any(axis=1).all()
    for i in range(4):
        single = simulate(plant, ctrl, reference,
                          InitialState.from_errors(reference, dq[i], ddq[i]), settings)
        sliced = batch.robot(i)
        ticks = single.kind == ROW_TICK
        for name in ("q", "v", "tau", "force"):
            np.testing.assert_array_equal(getattr(single, name)[ticks], getattr(sliced, name))
        np.testing.assert_allclose(single.sdf[ticks], sliced.sdf, rtol=0, atol=1e-15)
        for name in ("impact_t", "impact_v_post", "contact_start", "contact_end"):
            np.testing.assert_array_equal(getattr(single, name), getattr(sliced, name))


class _UnstablePD(PassivityPD):
    """The PD, with negative damping (+50 q̇) on the robots listed: they diverge."""

    def __init__(self, unstable: list[int]) -> None:
        super().__init__([5.0, 2.0], [25.0, 4.0])
        self.unstable = unstable

    def torque(
        self, s: FloatArray, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> FloatArray:
        tau = super().torque(s, q, v, q_d, v_d)
        if q.shape[0] > 1:
            tau[self.unstable] += 50.0 * v[self.unstable]
        return tau


def test_a_diverging_robot_stops_alone_and_the_batch_finishes(
    paper_robot: Robot, paper_setup: CubicImpactReference
) -> None:
    reference = paper_setup
    dq, ddq = _errors(3)
    plant = Plant(paper_robot, WALL, 0.5)
    settings = SimSettings(duration=1.5, max_speed=200.0)
    with pytest.raises(SimulationError) as info:
        simulate(plant, _UnstablePD([1]), reference,
                 InitialState.from_errors(reference, dq, ddq), settings)
    err = info.value
    assert err.robot == 1
    assert "max_speed" in err.cause or "NaN" in err.cause
    assert 0.0 < err.time < 1.5
    traj = err.trajectory
    assert isinstance(traj, Trajectory) and traj.is_batch
    assert traj.t[-1] == pytest.approx(1.5)  # the others finished
    assert traj.fail_time[1] == err.time and np.isnan(traj.fail_time[[0, 2]]).all()
    assert traj.failure is not None and "robot 1" in traj.failure
    dead = traj.t > traj.fail_time[1]
    for name in ("q", "v", "tau", "q_d", "v_d", "sdf", "phase"):
        assert np.isnan(getattr(traj, name)[1, dead]).all(), name
    alive = traj.t < traj.fail_time[1]
    assert np.isfinite(traj.q[1, alive]).all()
    for i in (0, 2):  # the healthy robots are unaffected (the controller is stateless)
        single = simulate(plant, PassivityPD([5.0, 2.0], [25.0, 4.0]), reference,
                          InitialState.from_errors(reference, dq[i], ddq[i]), settings)
        _compare(single, traj.robot(i))


def test_batch_results_do_not_depend_on_the_thread_count(
    paper_robot: Robot, paper_setup: CubicImpactReference
) -> None:
    """1, 2 and default threads give the same bits (each robot is stepped alone)."""
    reference = paper_setup
    dq, ddq = _errors(300)
    plant = Plant(paper_robot, WALL, 0.5)
    runs = []
    for threads in (1, 2, None):
        runs.append(simulate(
            plant, PassivityPD([5.0, 2.0], [25.0, 4.0]), reference,
            InitialState.from_errors(reference, dq, ddq),
            SimSettings(duration=1.5, threads=threads),
        ))
    assert runs[0].impact_count.sum() >= 300
    for run, threads in zip(runs, (1, 2, 2), strict=True):
        assert run.meta["threads"] == threads  # the default: all cores from 256 robots on
    for other in runs[1:]:
        for name in ("q", "v", "tau", "sdf", "impact_t", "impact_v_post", "cycle_times"):
            np.testing.assert_array_equal(getattr(runs[0], name), getattr(other, name),
                                          err_msg=name)


def test_batch_on_a_curved_surface_equals_single_runs(paper_robot: Robot) -> None:
    """A sphere (evaluated on all tips at once): batch = single runs to 1e-12."""
    ball = Sphere((-0.5, -0.3, 0.0), 0.3)  # through the paper's impact point, normal +x there
    reference = design_cubic_reference(
        paper_robot, ball, [-0.2, -0.3, 0.0], [-0.7, 0.0, 0.0], 1.0, 0.3, [-1.4, -1.9], 0.5
    ).reference
    dq, ddq = _errors(4)
    plant = Plant(paper_robot, ball, 0.5)
    settings = SimSettings(duration=2.5)
    ctrl = PassivityPD([5.0, 2.0], [25.0, 4.0])
    batch = simulate(plant, ctrl, reference, InitialState.from_errors(reference, dq, ddq),
                     settings)
    assert batch.impact_count.min() >= 2
    for i in range(4):
        single = simulate(plant, ctrl, reference,
                          InitialState.from_errors(reference, dq[i], ddq[i]), settings)
        _compare(single, batch.robot(i))


_FORKED: dict[str, tuple[Robot, CubicImpactReference]] = {}  # inherited by forked workers


def _forked_batch(_: int) -> tuple[int, int]:
    robot, reference = _FORKED["setup"]
    dq, ddq = _errors(300)
    traj = simulate(Plant(robot, WALL, 0.5), PassivityPD([5.0, 2.0], [25.0, 4.0]), reference,
                    InitialState.from_errors(reference, dq, ddq),
                    SimSettings(duration=0.3, threads=2))
    return int(traj.meta["threads"]), int(traj.n_robots)


def test_a_forked_worker_runs_batches_single_threaded(
    paper_robot: Robot, paper_setup: CubicImpactReference
) -> None:
    """GNU OpenMP hangs in a forked child after the parent used it: workers run 1 thread."""
    import multiprocessing

    _FORKED["setup"] = (paper_robot, paper_setup)  # a Robot with its pools does not pickle
    parent_threads, _ = _forked_batch(0)  # a parallel region in the parent
    assert parent_threads == 2
    with multiprocessing.get_context("fork").Pool(2) as pool:
        results = pool.map_async(_forked_batch, [0, 1]).get(timeout=120)
    assert results == [(1, 300), (1, 300)]


def _first_impact_groups(batch: Trajectory, step: float) -> list[list[int]]:
    """Robots whose first impact falls in the same RK4 step, groups of two or more."""
    steps = np.floor(batch.impact_t[:, 0] / step)
    return [list(np.flatnonzero(steps == s)) for s in np.unique(steps)
            if np.count_nonzero(steps == s) > 1]


def test_impacts_in_one_step_go_through_the_law_together(
    paper_robot: Robot, paper_setup: CubicImpactReference, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The robots that hit inside the same step meet the law as one batched call."""
    from impactpb.impact import ImpactLaw

    reference = paper_setup
    dq, ddq = _errors(8)
    rows: list[int] = []
    original = ImpactLaw.apply

    def counted(self: ImpactLaw, q: ArrayLike, v: ArrayLike, *args: object, **kw: object) -> object:
        rows.append(1 if np.ndim(q) == 1 else int(np.shape(q)[0]))
        return original(self, q, v, *args, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(ImpactLaw, "apply", counted)
    settings = SimSettings(duration=1.2)
    batch = simulate(Plant(paper_robot, WALL, 0.5), PassivityPD([5.0, 2.0], [25.0, 4.0]),
                     reference, InitialState.from_errors(reference, dq, ddq), settings)
    groups = _first_impact_groups(batch, settings.step)
    assert groups  # some robots hit inside the same step
    assert sum(rows) == batch.n_impacts
    assert max(rows) >= max(len(g) for g in groups)
    assert len(rows) < batch.n_impacts


def test_a_failing_impact_fails_its_robot_alone(
    paper_robot: Robot, paper_setup: CubicImpactReference, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A law error at one robot's impact (here a forced one) in a batched call of several
    robots fails that robot only; the others of the same call go on as before."""
    from impactpb.errors import ImpactError
    from impactpb.impact import ImpactLaw

    reference = paper_setup
    dq, ddq = _errors(8)
    plant = Plant(paper_robot, WALL, 0.5)
    settings = SimSettings(duration=1.2)

    def run() -> Trajectory:
        return simulate(plant, PassivityPD([5.0, 2.0], [25.0, 4.0]), reference,
                        InitialState.from_errors(reference, dq, ddq), settings)

    clean = run()
    group = _first_impact_groups(clean, settings.step)[0]
    bad, good = group[0], group[1:]
    bad_q = clean.impact_q[bad, 0]
    original = ImpactLaw.apply

    def failing(self: ImpactLaw, q: ArrayLike, v: ArrayLike, *args: object, **kw: object) -> object:
        if np.any(np.all(np.atleast_2d(q) == bad_q, axis=1)):
            raise ImpactError("a forced failure")
        return original(self, q, v, *args, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(ImpactLaw, "apply", failing)
    with pytest.raises(SimulationError) as info:
        run()
    err = info.value
    assert err.robot == bad and "forced failure" in err.cause
    assert err.time == pytest.approx(clean.impact_t[bad, 0], abs=settings.step)
    traj = err.trajectory
    assert isinstance(traj, Trajectory) and np.isnan(traj.fail_time[good]).all()
    for i in good:
        for name in ("q", "v", "impact_t", "impact_v_post"):
            np.testing.assert_array_equal(getattr(traj, name)[i], getattr(clean, name)[i],
                                          err_msg=f"{name} of robot {i}")
