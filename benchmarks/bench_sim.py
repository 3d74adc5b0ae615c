"""Performance benchmark of impactpb's simulator; run by ``make bench``.

Cases, all measured in one run on this machine:

- (a) the paper experiment (2-link arm, wall ``f = x + 0.2``, 1 kHz control, RK4 with one
  substep, PD (20) and repetitive (32)-(33) controllers), B = 1: µs per RK4 step against
  the floor ``4 × t(pin.aba)``;
- (b) B = 1024 variants (random gains and initial errors, :mod:`variants`): µs per
  robot-step against the batched floor ``4 × t(pin.abaInParallel at B = 1024) / 1024``.
  The per-robot gains make it a user-written controller, so it runs the Python tick loop;
  (b′) is the batch impactpb itself builds (``batch:`` configs and sweeps vary the initial
  state only): the shipped PassivityPD with the paper's gains and the same random initial
  errors, whose ticks the kernel runs (``RobotKernel.run_ticks``);
- (c) MuJoCo loading the same URDF with a wall, the same PD in a Python loop, RK4 and
  Euler (:mod:`mujoco_baseline`);
- (d) growth: (a) and (b) for the 2-link, UR5 and Panda (n = 2, 6, 7) and
  B ∈ {1, 16, 256, 1024, 4096}, over a shorter simulated time.

Our cost of one step = wall time of ``simulate(...)`` / (control ticks × substeps), / B.
Every figure uses one estimator (:mod:`timing`): runs are cut into windows of 100 steps
(0.1 s simulated; floors: 400 ABA calls), the minimum over repetitions is taken per window
and summed, after an untimed warm-up; the whole-run minimum and median are recorded too.
The jobs a ratio divides (ours, its floor, MuJoCo) are sampled in turns in the same run, so
both sides see the same load of this shared machine; the load average is recorded.

Usage::

    python benchmarks/bench_sim.py            # full (several minutes), writes results.json
    python benchmarks/bench_sim.py --quick    # < 60 s: 2-link, B = 1 and 1024, a few s
    python benchmarks/bench_sim.py --profile  # pyinstrument profile of (a) → profile_single.txt
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import statistics
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import aba_floor
import mujoco_baseline
import numpy as np
import paper_setup as paper
import pinocchio as pin
import variants
from timing import SEGMENT_STEPS, Job, Samples, interleave, windows

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results.json"
PROFILE = HERE / "profile_single.txt"

# Home poses of the growth arms: the impact configuration of their (generic) task.
HOME = {
    "ur5": (0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0),
    "panda": (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
}
GROWTH_IMPACT_SPEED = 0.5  # [m/s], straight down onto a horizontal table through the tip
GROWTH_OMEGA = 30.0  # [rad/s], PD bandwidth of the growth arms: kp = M_ii ω², kv = 2 M_ii ω


@dataclass(frozen=True)
class Preset:
    """Durations [s simulated], repetitions and sizes of one benchmark mode.

    Attributes:
        name: ``full``, ``quick`` or ``tiny`` (the smoke test's).
        sim_a: Case (a) duration.
        sim_b: Case (b) duration.
        sim_mujoco: Case (c) duration.
        sim_growth: Case (d) duration (``0``: no growth case).
        reps: Timed repetitions of (a) and (c).
        reps_b: Timed repetitions of (b).
        batch: B of case (b).
        growth_robots: Arms of case (d).
        growth_batches: Batch sizes of case (d).
        warmup: Simulated duration of the untimed warm-up run of ours.
        case_budget_s: Stop the rounds of one interleaved block once it took this long
            [s] (at least one round; ``None``: all repetitions).
        floor_windows: Least floor windows per round, for B < 1024 and for B ≥ 1024.
    """

    name: str
    sim_a: float
    sim_b: float
    sim_mujoco: float
    sim_growth: float
    reps: int
    reps_b: int
    batch: int = 1024
    growth_robots: tuple[str, ...] = ("2link", "ur5", "panda")
    growth_batches: tuple[int, ...] = (1, 16, 256, 1024, 4096)
    warmup: float = 0.1
    case_budget_s: float | None = None
    floor_windows: tuple[int, int] = (5, 2)


PRESETS = {
    "full": Preset("full", 20.0, 20.0, 20.0, 2.0, 5, 3),
    "quick": Preset(
        "quick", 3.0, 1.2, 3.0, 0.0, 3, 6, case_budget_s=30.0, floor_windows=(3, 1)
    ),
    "tiny": Preset("tiny", 0.05, 0.05, 0.05, 0.0, 1, 1, batch=8, warmup=0.01),
}


SIM_THREADS: int | None = None  # SimSettings.threads: the simulator's default, as a user runs it


class SimulatorUnavailable(RuntimeError):
    """impactpb's simulator (or a module it needs) cannot be imported yet."""


def load_api() -> SimpleNamespace:
    """Import the parts of impactpb the benchmark drives (documented API, docs/architecture.md)."""
    try:
        from impactpb.control import PassivityPD, RepetitiveController
        from impactpb.reference import CubicImpactReference, design_cubic_reference
        from impactpb.robot import Robot
        from impactpb.sim import InitialState, Plant, SimSettings, simulate
        from impactpb.surfaces import Plane
    except ImportError as err:
        raise SimulatorUnavailable(f"simulator not available ({err})") from err
    return SimpleNamespace(
        PassivityPD=PassivityPD,
        RepetitiveController=RepetitiveController,
        CubicImpactReference=CubicImpactReference,
        design_cubic_reference=design_cubic_reference,
        Robot=Robot,
        InitialState=InitialState,
        Plant=Plant,
        SimSettings=SimSettings,
        simulate=simulate,
        Plane=Plane,
    )


# --------------------------------------------------------------------------- environment


def loadavg() -> list[float]:
    """1, 5 and 15 minute load averages."""
    return [round(x, 2) for x in os.getloadavg()]


def cpu_times() -> list[int] | None:
    """The machine's CPU time counters of ``/proc/stat`` (jiffies), or None off Linux.

    Order: user, nice, system, idle, iowait, irq, softirq, steal (time the hypervisor gave
    this virtual machine's CPUs to others).
    """
    try:
        first = Path("/proc/stat").read_text().splitlines()[0].split()
    except (OSError, IndexError):
        return None
    if first[0] != "cpu" or len(first) < 9:
        return None
    return [int(x) for x in first[1:9]]


def steal_fraction(start: list[int] | None, end: list[int] | None) -> float | None:
    """Share of the CPU time between two :func:`cpu_times` readings that was stolen."""
    if start is None or end is None:
        return None
    delta = [b - a for a, b in zip(start, end, strict=True)]
    total = sum(delta)
    return round(delta[7] / total, 3) if total > 0 else None


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def environment() -> dict[str, Any]:
    """Versions, machine and date."""
    import mujoco

    try:
        import impactpb

        ipb_version = impactpb.__version__
    except ImportError:  # pragma: no cover - the package is installed in the venv
        ipb_version = None
    return {
        "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": pin.__version__,
        "mujoco": mujoco.__version__,
        "impactpb": ipb_version,
        "platform": platform.platform(),
        "cpu": _cpu_model(),
        "cores": aba_floor.default_threads(),
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
    }


# --------------------------------------------------------------------------- our cases


@dataclass
class Case:
    """One ready-to-run simulation of ours.

    Attributes:
        label: Row label.
        robot: Robot name (``2link``, ``ur5``, ``panda``).
        n: Joints.
        batch: B.
        make: ``make(duration) -> (plant, controller, reference, initial, settings)``.
        threads: ``SimSettings.threads`` of the case.
        control_rate: [Hz].
        substeps: RK4 steps per control tick.
    """

    label: str
    robot: str
    n: int
    batch: int
    make: Callable[[float], tuple[Any, ...]]
    threads: int | None = None
    control_rate: float = paper.CONTROL_RATE
    substeps: int = 1


_ROBOTS: dict[str, Any] = {}


def get_robot(api: SimpleNamespace, name: str) -> Any:
    """The robot (cached: building it is setup, not stepping)."""
    if name not in _ROBOTS:
        if name == "2link":
            _ROBOTS[name] = api.Robot.from_urdf(
                paper.URDF_2LINK, tip_frame=paper.TIP_FRAME, gravity=paper.GRAVITY,
                damping=(0.0, 0.0),
            )
        else:
            _ROBOTS[name] = api.Robot.from_example_robot_data(name)
    return _ROBOTS[name]


def paper_case(
    api: SimpleNamespace, controller: str = "pd", batch: int = 1, threads: int | None = None,
    seed: int = 0, shipped: bool = False,
) -> Case:
    """Case (a) (``batch == 1``, the paper's gains and errors), (b) (random variants) or,
    with ``shipped``, (b′) (the paper's gains, random initial errors)."""
    robot = get_robot(api, "2link")
    surface = api.Plane(point=paper.WALL_POINT, normal=paper.WALL_NORMAL)
    params = paper.paper_reference(paper.load_2link())
    reference = api.CubicImpactReference(
        params.q_impact, params.v_post, params.v_pre, params.period, params.overrun
    )
    if batch == 1:
        kv, kp = np.array(paper.KV), np.array(paper.KP)
        dq, ddq = np.array(paper.DQ0), np.array(paper.DDQ0)
    else:
        var = variants.make_variants(batch, seed)
        kv, kp, dq, ddq = var.kv, var.kp, var.dq, var.ddq
        if shipped:
            kv, kp = np.array(paper.KV), np.array(paper.KP)

    def make(duration: float) -> tuple[Any, ...]:
        plant = api.Plant(robot, surface, paper.RESTITUTION)
        if batch > 1 and shipped:
            ctrl: Any = api.PassivityPD(kv, kp)
        elif batch > 1:
            ctrl = variants.PerRobotPD(kv, kp)
        elif controller == "pd":
            ctrl = api.PassivityPD(kv, kp)
        else:
            ctrl = api.RepetitiveController(
                kv, kp, paper.ALPHA, paper.BETA, paper.DT, params.period + params.overrun
            )
        initial = api.InitialState.from_errors(reference, dq, ddq)
        settings = api.SimSettings(
            duration=duration, control_rate=paper.CONTROL_RATE, substeps=1, threads=threads
        )
        return plant, ctrl, reference, initial, settings

    label = (f"(a) paper, {controller}" if batch == 1 else
             f"(b′) paper gains, random errors, shipped pd B={batch}" if shipped else
             f"(b) paper variants, pd B={batch}")
    if batch > 1 and threads is not None:
        label += f", threads={threads}"
    return Case(label, "2link", 2, batch, make, threads)


def growth_case(api: SimpleNamespace, name: str, batch: int, threads: int | None) -> Case:
    """Case (d) for UR5 / Panda: hammering a horizontal table through the home tip position.

    The impact configuration is the home pose, the wall the horizontal plane through its tip,
    the desired impact velocity ``GROWTH_IMPACT_SPEED`` straight down; PD gains per joint from
    ``M(q_home)`` (``kp = M_ii ω²``, ``kv = 2 M_ii ω``); initial state just off the table
    moving up (``q = q_r(0) + 0.02 s · q̇_r(0)``, ``q̇ = 1.2 q̇_r(0)``), varied ±20 % per robot.
    """
    if name == "2link":
        case = paper_case(api, "pd", batch, threads)
        case.label = f"(d) 2link B={batch}"
        return case
    robot = get_robot(api, name)
    q_home = np.array(HOME[name])
    tip = np.asarray(robot.tip_position(q_home))
    surface = api.Plane(point=tuple(tip), normal=(0.0, 0.0, 1.0))
    designed = api.design_cubic_reference(
        robot, surface, tip, (0.0, 0.0, -GROWTH_IMPACT_SPEED), paper.PERIOD, paper.OVERRUN,
        q_home, paper.RESTITUTION, phi_hat="exact",
    )
    reference = designed.reference
    m_diag = np.diag(robot.mass_matrix(q_home))
    kp0, kv0 = m_diag * GROWTH_OMEGA**2, 2.0 * m_diag * GROWTH_OMEGA
    _, v_r0, _ = reference.evaluate(0.0)
    v_r0 = np.asarray(v_r0)
    rng = np.random.default_rng(0)
    scale = rng.uniform(0.8, 1.2, (batch, robot.n))
    dq, ddq = 0.02 * v_r0 * scale, 0.2 * v_r0 * scale
    kv, kp = kv0 * scale, kp0 * scale
    if batch == 1:  # the nominal robot
        dq, ddq, kv, kp = 0.02 * v_r0, 0.2 * v_r0, kv0, kp0

    def make(duration: float) -> tuple[Any, ...]:
        plant = api.Plant(robot, surface, paper.RESTITUTION)
        ctrl: Any = api.PassivityPD(kv, kp) if batch == 1 else variants.PerRobotPD(kv, kp)
        initial = api.InitialState.from_errors(reference, dq, ddq)
        settings = api.SimSettings(
            duration=duration, control_rate=paper.CONTROL_RATE, substeps=1, threads=threads
        )
        return plant, ctrl, reference, initial, settings

    return Case(f"(d) {name} B={batch}", name, robot.n, batch, make, threads)


def count_impacts(traj: Any) -> int | None:
    """Total impacts of a Trajectory over all robots (``n_impacts``, else ``impact_count``)."""
    total = getattr(traj, "n_impacts", None)
    if total is None and getattr(traj, "impact_count", None) is not None:
        total = np.sum(traj.impact_count)
    return None if total is None else int(total)


def _timed_simulate(args: tuple[Any, ...]) -> tuple[Any, list[float]]:
    """One ``simulate`` call; returns the Trajectory and the wall time of each window [s].

    Windows are cut by the progress callback (every ``progress_interval`` = 0.1 s
    simulated = ``timing.SEGMENT_STEPS`` steps; the first also holds the setup inside
    ``simulate``, the last the building of the Trajectory), so they sum to the wall time of
    the whole call.
    """
    from impactpb.sim import simulate

    stamps: list[float] = []

    def tick(t: float, impacts: int) -> None:
        stamps.append(time.perf_counter())

    t0 = time.perf_counter()
    traj = simulate(*args, progress=tick)
    t1 = time.perf_counter()
    marks = [t0, *stamps, t1]
    return traj, [b - a for a, b in zip(marks[:-1], marks[1:])]


class OursJob:
    """One of our cases as a timing job: one call = one timed ``simulate`` run.

    The plant, controller and initial state are built before the clock starts; the warm-up
    run (``warmup`` s simulated) is untimed.
    """

    def __init__(self, case: Case, duration: float, warmup: float) -> None:
        """Prepare the case and run the warm-up."""
        from impactpb.sim import simulate

        self.case, self.duration = case, duration
        plant = case.make(warmup)[0]
        from impactpb.threads import resolve_threads

        del plant
        self.sim_threads = resolve_threads(case.batch, case.threads)
        simulate(*case.make(warmup))
        self.steps = int(round(duration * case.control_rate)) * case.substeps
        self.traj: Any = None
        self.load = loadavg()

    def __call__(self) -> list[list[float]]:
        """One timed run; its windows [s]."""
        args = self.case.make(self.duration)
        self.traj = None  # the row needs only the latest run
        self.traj, segments = _timed_simulate(args)
        return [segments]

    def row(self, samples: Samples) -> dict[str, Any]:
        """The results row: µs per robot-step and what the run did."""
        case, traj = self.case, self.traj
        impacts = count_impacts(traj) if traj is not None else None
        meta = dict(getattr(traj, "meta", {}) or {})
        out: dict[str, Any] = {
            "label": case.label,
            "robot": case.robot,
            "n": case.n,
            "batch": case.batch,
            "duration_s": self.duration,
            "steps": self.steps,
            "impacts": impacts,
            "impacts_per_robot": None if impacts is None else impacts / case.batch,
            "failure": getattr(traj, "failure", None),
            "sim_meta_steps": meta.get("steps"),
            "sim_threads": meta.get("threads") or self.sim_threads,
            "loadavg": self.load,
        }
        if samples.error:
            out["error"] = f"simulator failed: {samples.error}"
        if samples.runs:
            s = samples.summary(1e6 / self.steps / case.batch)
            out.update(
                us_per_robot_step=s["value"],
                us_per_robot_step_run_min=s["run_min"],
                us_per_robot_step_run_median=s["run_median"],
                runs=s["runs"],
                windows_per_run=s["windows_per_run"],
            )
        return out


class ExperimentJob:
    """The user's whole call as a timing job: ``load_experiment(config).run()``.

    Build (robot, reference design with its condition constants, controller) and the
    simulation of the shipped paper config, one window per run; per simulated step.
    """

    CONFIG = "paper_2link"

    def __init__(self) -> None:
        """Run it once untimed (imports, first-call costs)."""
        import impactpb as ipb

        self.load_experiment = ipb.load_experiment
        self.traj = self.load_experiment(self.CONFIG).run()
        self.steps = int(self.traj.meta["steps"])

    def __call__(self) -> list[list[float]]:
        """One timed call; one window [s]."""
        self.traj = None
        t0 = time.perf_counter()
        self.traj = self.load_experiment(self.CONFIG).run()
        return [[time.perf_counter() - t0]]

    def row(self, samples: Samples, floor_us: float) -> dict[str, Any]:
        """µs per simulated step of the whole call and its ratio to the B = 1 floor."""
        out: dict[str, Any] = {"label": f"experiment {self.CONFIG}: load + build + run",
                               "steps": self.steps,
                               "impacts": count_impacts(self.traj)}
        if samples.error:
            out["error"] = samples.error
        if samples.runs:
            us = samples.run_min() * 1e6 / self.steps
            out.update(us_per_step=us, floor_us_per_step=floor_us,
                       ratio_to_floor=_ratio(us, floor_us), runs=len(samples.runs))
        return out


def make_ours(
    label: str, build: Callable[[], Case], duration: float, warmup: float
) -> tuple[OursJob | None, dict[str, Any]]:
    """An :class:`OursJob`, or ``None`` and the error row saying why it cannot run."""
    try:
        return OursJob(build(), duration, warmup), {}
    except SimulatorUnavailable as err:
        return None, {"label": label, "available": False, "error": str(err)}
    except Exception as err:  # noqa: BLE001 - a failing row must not sink the benchmark
        traceback.print_exc()
        return None, {
            "label": label,
            "available": False,
            "error": f"simulator failed: {type(err).__name__}: {err}",
        }


# --------------------------------------------------------------------------- floors


_MODELS: dict[str, pin.Model] = {}


def floor_model(name: str) -> pin.Model:
    """The Pinocchio model of a benchmark arm (impactpb's loader for the example arms)."""
    if name not in _MODELS:
        if name == "2link":
            _MODELS[name] = paper.load_2link()
        else:
            from impactpb.robot import Robot

            _MODELS[name] = Robot.from_example_robot_data(name).model
    return _MODELS[name]


FLOOR_CALLS = aba_floor.ABA_PER_RK4_STEP * SEGMENT_STEPS  # ABA calls in one window


def floor_jobs(name: str, batch: int, least: tuple[int, int] = (5, 2)) -> dict[str, Job]:
    """Floor timing jobs of one arm at one B: ``aba`` (B = 1) or ``par_<threads>``.

    ``least``: the least windows per round for B < 1024 and for B ≥ 1024 (a round
    samples for at least 0.05 s (B = 1) or 0.3 s).
    """
    model = floor_model(name)
    if batch == 1:
        return {"aba": windows(aba_floor.aba_loop(model), FLOOR_CALLS, least[0], 0.05)}
    cores = aba_floor.default_threads()
    few = least[1] if batch >= 1024 else least[0]
    return {
        f"par_{th}": windows(
            aba_floor.aba_parallel_loop(model, batch, th), FLOOR_CALLS, few, 0.3
        )
        for th in sorted({1, min(cores, batch)})
    }


def record_floors(
    res: dict[str, Any], name: str, batch: int, samples: dict[str, Samples]
) -> dict[str, Any]:
    """The floor figures of one block, also stored in ``res["floors"]``.

    Returns a dict with ``floor_us_per_robot_step`` (4 × pin.aba at B = 1, else 4 × the
    faster abaInParallel / B) and, for a batch, ``threads_<k>`` per thread count. A floor
    measured again in a later block (the 2-link at B = 1 and 1024 in (d)) is stored under
    ``remeasured`` so the first stays in the table; each row keeps its own block's floor.
    """
    fl = res["floors"].setdefault(name, {"n": int(floor_model(name).nv), "batched": {}})
    k = aba_floor.ABA_PER_RK4_STEP
    if batch == 1:
        s = samples["aba"]
        out: dict[str, Any] = {
            "aba_us": s.best() * 1e6,
            "aba_us_median_window": statistics.median(r[0] for r in s.runs) * 1e6,
            "single_floor_us_per_step": k * s.best() * 1e6,
            "floor_us_per_robot_step": k * s.best() * 1e6,
            "aba_windows": len(s.runs),
        }
        if "aba_us" in fl:
            fl.setdefault("remeasured", {})["1"] = out
        else:
            fl.update(out)
            fl["parallel_max_abs_diff_vs_aba"] = aba_floor.check_parallel_matches(
                floor_model(name)
            )
        return out
    out = {}
    for key, s in samples.items():
        if key.startswith("par_") and s.runs:
            out[f"threads_{key[4:]}"] = {
                "us_per_robot": s.best() * 1e6 / batch,
                "median_window": statistics.median(r[0] for r in s.runs) * 1e6 / batch,
                "windows": len(s.runs),
            }
    best = min(r["us_per_robot"] for r in out.values())
    out["best_us_per_robot"] = best
    out["floor_us_per_robot_step"] = k * best
    if str(batch) in fl["batched"]:
        fl.setdefault("remeasured", {})[str(batch)] = out
    else:
        fl["batched"][str(batch)] = out
    return out


# --------------------------------------------------------------------------- profile


def profile_single(duration: float) -> Path:
    """pyinstrument profile of case (a) (PD) written as text to ``profile_single.txt``."""
    from pyinstrument import Profiler

    api = load_api()
    case = paper_case(api, "pd")
    from impactpb.sim import simulate

    simulate(*case.make(0.2))
    args = case.make(duration)
    t0 = time.perf_counter()
    simulate(*args)
    plain = time.perf_counter() - t0
    args = case.make(duration)
    profiler = Profiler(interval=0.0002)
    t0 = time.perf_counter()
    profiler.start()
    simulate(*args)
    profiler.stop()
    wall = time.perf_counter() - t0
    steps = int(round(duration * paper.CONTROL_RATE))
    header = (
        f"# pyinstrument profile of case (a): paper 2-link, PD, B = 1, {duration:g} s simulated, "
        f"{steps} RK4 steps\n# {environment()['date']}  load {loadavg()}  "
        f"wall {wall:.3f} s profiled = {wall / steps * 1e6:.1f} us/step; unprofiled "
        f"{plain:.3f} s = {plain / steps * 1e6:.1f} us/step (the sampler inflates every "
        f"frame; read the fractions)\n"
        f"# command: python benchmarks/bench_sim.py --profile\n\n"
    )
    PROFILE.write_text(header + profiler.output_text(unicode=False, color=False))
    return PROFILE


# --------------------------------------------------------------------------- main


def _ratio(num: Any, den: Any) -> float | None:
    try:
        return float(num) / float(den)
    except (TypeError, ValueError, ZeroDivisionError):
        return None


def _us(row: dict[str, Any]) -> float | None:
    return row.get("us_per_robot_step")


def _with_floor(row: dict[str, Any], floors_: dict[str, Any]) -> dict[str, Any]:
    """Add this block's floor and the ratio to ``row``, and (batches) the floor at the
    thread count the simulator used and the ratio to it."""
    if _us(row) is None:
        return row
    floor_us = float(floors_["floor_us_per_robot_step"])
    row["floor_us_per_robot_step"] = floor_us
    row["ratio_to_floor"] = _ratio(_us(row), floor_us)
    same: float | None = floor_us
    if row["batch"] > 1:
        per_robot = floors_.get(f"threads_{row['sim_threads']}", {}).get("us_per_robot")
        same = None if per_robot is None else aba_floor.ABA_PER_RK4_STEP * per_robot
    row["floor_same_threads_us_per_robot_step"] = same
    row["ratio_to_same_threads_floor"] = _ratio(_us(row), same)
    return row


def run(preset: Preset, out_path: Path = RESULTS) -> dict[str, Any]:
    """Run every case of ``preset`` and write ``results.json``; returns its content."""
    cores = aba_floor.default_threads()
    t_start = time.perf_counter()
    cpu_start = cpu_times()
    flag = {"full": "", "quick": " --quick"}.get(preset.name, f" ({preset.name} preset)")
    res: dict[str, Any] = {
        "mode": preset.name,
        "command": "python benchmarks/bench_sim.py" + flag,
        "preset": asdict(preset),
        "environment": environment(),
        "loadavg_start": loadavg(),
        "method": (
            "ours: wall(simulate) / (ticks x substeps) [/ B]; floors: 4 x pin.aba (B=1) or "
            "4 x abaInParallel / B (faster of 1 thread and all cores); every figure = sum "
            "over windows of 100 steps of the min over repetitions (floors: min over windows "
            "of 400 ABA calls), after an untimed warm-up; ours, its floor and MuJoCo sampled "
            "in turns in the same run (see benchmarks/timing.py)"
        ),
        "cores": cores,
        "sim_threads_setting": SIM_THREADS,
        "floors": {},
    }
    print(f"impactpb benchmark ({preset.name}), {cores} cores, load {res['loadavg_start']}")
    try:
        api: SimpleNamespace | None = load_api()
        reason = ""
    except SimulatorUnavailable as err:
        api, reason = None, str(err)

    def build(factory: Callable[[SimpleNamespace], Case]) -> Callable[[], Case]:
        def inner() -> Case:
            if api is None:
                raise SimulatorUnavailable(reason)
            return factory(api)

        return inner

    budget = preset.case_budget_s

    # (a) + (c): pin.aba floor, MuJoCo RK4 / Euler and ours (PD, repetitive), in turns
    print("(a) paper B = 1 and (c) MuJoCo, interleaved with the pin.aba floor ...", flush=True)
    jobs: dict[str, Job] = dict(floor_jobs("2link", 1, preset.floor_windows))
    mj = {i: mujoco_baseline.MujocoJob(i, preset.sim_mujoco) for i in ("rk4", "euler")}
    jobs.update({f"mj_{i}": job for i, job in mj.items()})
    ours: dict[str, OursJob] = {}
    res["single"] = {}
    for c in ("pd", "repetitive"):
        label = f"(a) paper, {c}"
        job, err_row = make_ours(label, build(lambda a, c=c: paper_case(a, c)), preset.sim_a,
                                 preset.warmup)
        if job is None:
            res["single"][c] = err_row
        else:
            ours[c] = jobs[c] = job
    experiment: ExperimentJob | None = None
    if api is not None:
        experiment = ExperimentJob()
        jobs["experiment"] = experiment
    load = loadavg()
    samples = interleave(jobs, preset.reps, budget)
    floor_single = record_floors(res, "2link", 1, samples)
    res["experiment"] = (
        {"available": False} if experiment is None
        else experiment.row(samples["experiment"], floor_single["floor_us_per_robot_step"])
    )
    res["mujoco"] = {"mujoco_version": mujoco_baseline.mujoco.__version__,
                     "duration_s": preset.sim_mujoco, "loadavg": load}
    for i, job in mj.items():
        s = samples[f"mj_{i}"].summary(1e6 / job.steps)
        res["mujoco"][i] = {
            "us_per_step": s["value"], "us_per_step_run_min": s["run_min"],
            "us_per_step_run_median": s["run_median"], "runs": s["runs"], "steps": job.steps,
            "impacts": job.last.impacts, "final_q": job.last.final_q,
        }
    res["mujoco"]["model_check"] = mujoco_baseline.check_model(mujoco_baseline.build_model())
    for c, job in ours.items():
        res["single"][c] = _with_floor(job.row(samples[c]), floor_single)

    # (b): B variants at 1 thread and at all cores, with both abaInParallel floors
    print(f"(b) paper variants B = {preset.batch}, interleaved with abaInParallel ...",
          flush=True)
    default_th = None
    if api is not None:  # the thread count SimSettings(threads=None) gives at this B
        from impactpb.threads import resolve_threads

        default_th = resolve_threads(preset.batch, SIM_THREADS)
    counts = sorted({1, min(cores, preset.batch), default_th or 1})
    jobs = dict(floor_jobs("2link", preset.batch, preset.floor_windows))
    ours = {}
    by_threads: dict[int, dict[str, Any]] = {}
    for th in counts:
        label = f"(b) paper variants, pd B={preset.batch}, threads={th}"
        if th == default_th:
            label += " (default)"
        job, err_row = make_ours(
            label, build(lambda a, th=th: paper_case(a, "pd", preset.batch, th)),
            preset.sim_b, preset.warmup,
        )
        if job is None:
            by_threads[th] = err_row
        else:
            job.case.label = label
            ours[th] = job
            jobs[f"ours_{th}"] = job
    shipped_job, shipped_row = make_ours(
        "(b′)", build(lambda a: paper_case(a, "pd", preset.batch, default_th, shipped=True)),
        preset.sim_b, preset.warmup,
    )
    if shipped_job is not None:
        jobs["shipped"] = shipped_job
    samples = interleave(jobs, preset.reps_b, budget)
    floor_b = record_floors(res, "2link", preset.batch, samples)
    for th, job in ours.items():
        by_threads[th] = _with_floor(job.row(samples[f"ours_{th}"]), floor_b)
    res["batch_shipped"] = (shipped_row if shipped_job is None
                            else _with_floor(shipped_job.row(samples["shipped"]), floor_b))
    res["batch_default_threads"] = default_th
    res["batch_by_threads"] = {str(th): row for th, row in by_threads.items()}
    res["batch"] = by_threads[default_th or 1]
    res["batch_1thread"] = by_threads[1]

    # (d): growth, each (robot, B) interleaved with its own floor
    if preset.sim_growth > 0:
        print(f"(d) growth, {preset.sim_growth:g} s simulated ...", flush=True)
        res["growth"] = {"duration_s": preset.sim_growth, "rows": []}
        for name in preset.growth_robots:
            for b in preset.growth_batches:
                print(f"  {name} B={b}", flush=True)
                label = f"(d) {name} B={b}"
                try:
                    jobs = dict(floor_jobs(name, b, preset.floor_windows))
                except Exception as err:  # noqa: BLE001
                    res["growth"]["rows"].append(
                        {"label": label, "error": f"floor: {type(err).__name__}: {err}"})
                    continue
                job, err_row = make_ours(
                    label, build(lambda a, name=name, b=b: growth_case(a, name, b, SIM_THREADS)),
                    preset.sim_growth, preset.warmup,
                )
                if job is not None:
                    jobs["ours"] = job
                samples = interleave(jobs, 3 if b <= 256 else 2, budget)
                floor_d = record_floors(res, name, b, samples)
                row = (
                    err_row if job is None
                    else _with_floor(job.row(samples["ours"]), floor_d)
                )
                res["growth"]["rows"].append(row)

    fl2 = res["floors"]["2link"]
    mj_rk4 = res["mujoco"]["rk4"]["us_per_step"]
    batch_us = _us(res["batch"])
    res.update(
        {
            "aba_us": fl2["aba_us"],
            "single_floor_us_per_step": fl2["single_floor_us_per_step"],
            "batch_floor_us_per_robot_step": floor_b["floor_us_per_robot_step"],
            "mujoco_rk4_us_per_step": mj_rk4,
            "mujoco_euler_us_per_step": res["mujoco"]["euler"]["us_per_step"],
            "single_us_per_step": _us(res["single"]["pd"]),
            "batch_us_per_robot_step": batch_us,
            "single_ratio_to_floor": res["single"]["pd"].get("ratio_to_floor"),
            "experiment_ratio_to_floor": res["experiment"].get("ratio_to_floor"),
            "batch_ratio_to_floor": res["batch"].get("ratio_to_floor"),
            "batch_shipped_ratio_to_floor": res["batch_shipped"].get("ratio_to_floor"),
            "batch_ratio_to_same_threads_floor": res["batch"].get(
                "ratio_to_same_threads_floor"
            ),
            "batch_1thread_us_per_robot_step": _us(res["batch_1thread"]),
            "batch_1thread_ratio_to_1thread_floor": res["batch_1thread"].get(
                "ratio_to_same_threads_floor"
            ),
            "mujoco_ratio": _ratio(_us(res["single"]["pd"]), mj_rk4),
            "mujoco_euler_ratio": _ratio(
                _us(res["single"]["pd"]), res["mujoco"]["euler"]["us_per_step"]
            ),
            "batch_throughput_vs_mujoco_per_core": _ratio(
                mj_rk4,
                None if batch_us is None else batch_us * res["batch"].get("sim_threads", 1),
            ),
            "simulator_available": api is not None,
            "loadavg_end": loadavg(),
            "cpu_steal_fraction": steal_fraction(cpu_start, cpu_times()),
            "total_wall_s": round(time.perf_counter() - t_start, 1),
        }
    )
    out_path.write_text(json.dumps(res, indent=2) + "\n")
    print(table(res))
    print(f"wrote {out_path} in {res['total_wall_s']} s")
    return res


def _fmt(x: Any, spec: str = ".2f") -> str:
    return "-" if x is None else format(x, spec)


def table(res: dict[str, Any]) -> str:
    """The results as Markdown: floors, MuJoCo and our cases (µs per robot-step, ratios)."""
    lines = ["| floor | n | B | pin.aba µs | abaInParallel µs/robot, 1 thread | all cores | "
             "floor µs / robot-step |", "|---|---|---|---|---|---|---|"]
    cores = res["cores"]
    for name, fl in res["floors"].items():
        if "aba_us" in fl:
            lines.append(f"| {name} | {fl['n']} | 1 | {fl['aba_us']:.3f} | | | "
                         f"{fl['single_floor_us_per_step']:.2f} |")
        for b, row in sorted(fl["batched"].items(), key=lambda item: int(item[0])):
            one = row.get("threads_1", {}).get("us_per_robot")
            many = row.get(f"threads_{min(cores, int(b))}", {}).get("us_per_robot")
            lines.append(f"| {name} | {fl['n']} | {b} | | {_fmt(one, '.3f')} | "
                         f"{_fmt(many if int(b) > 1 and cores > 1 else None, '.3f')} | "
                         f"{row['floor_us_per_robot_step']:.2f} |")
    lines += ["", "| case | n | B | threads | sim [s] | impacts | µs / robot-step | floor µs | "
              "ratio to floor | ratio to same-threads floor |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    mj = res["mujoco"]
    for integ in ("rk4", "euler"):
        r = mj[integ]
        lines.append(
            f"| MuJoCo Python PD loop, {integ.upper()} | 2 | 1 | 1 | {mj['duration_s']:g} | "
            f"{r['impacts']} | {r['us_per_step']:.2f} | | | |"
        )
    rows = [
        *res["single"].values(),
        *res["batch_by_threads"].values(),
        res["batch_shipped"],
        *res.get("growth", {}).get("rows", []),
    ]
    for r in rows:
        if _us(r) is None:
            lines.append(f"| {r['label']} | | | | | | {r.get('error', 'n/a')} | | | |")
            continue
        lines.append(
            f"| {r['label']} | {r['n']} | {r['batch']} | {r['sim_threads']} | "
            f"{r['duration_s']:g} | {r['impacts']} | {r['us_per_robot_step']:.2f} | "
            f"{_fmt(r.get('floor_us_per_robot_step'))} | {_fmt(r.get('ratio_to_floor'))} | "
            f"{_fmt(r.get('ratio_to_same_threads_floor'))} |"
        )
    lines.append("")
    lines.append(
        f"single_ratio_to_floor = {_fmt(res['single_ratio_to_floor'])}, "
        f"batch_ratio_to_floor (B={res['preset']['batch']}) = "
        f"{_fmt(res['batch_ratio_to_floor'])} (shipped pd: "
        f"{_fmt(res['batch_shipped_ratio_to_floor'])}), "
        f"mujoco_ratio (ours / MuJoCo RK4) = {_fmt(res['mujoco_ratio'])}; "
        f"load {res['loadavg_start']} → {res['loadavg_end']}, CPU time stolen by the "
        f"hypervisor {_fmt(res.get('cpu_steal_fraction'), '.1%')}"
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2-link, B = 1 and 1024, < 60 s")
    parser.add_argument("--profile", action="store_true",
                        help="only write the pyinstrument profile of case (a)")
    parser.add_argument("--no-growth", action="store_true", help="skip case (d)")
    parser.add_argument("--out", type=Path, default=RESULTS, help="results file")
    args = parser.parse_args(argv)
    if args.profile:
        try:
            path = profile_single(3.0 if args.quick else paper.DURATION)
        except SimulatorUnavailable as err:
            print(err, file=sys.stderr)
            return 1
        print(f"wrote {path}")
        return 0
    preset = PRESETS["quick" if args.quick else "full"]
    if args.no_growth:
        preset = replace(preset, sim_growth=0.0)
    run(preset, out_path=args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
