"""First look at the simulator's cost per RK4 step, next to the ABA calls it makes.

For the paper's 2-link arm (robots/uemura_2link.urdf, gravity in the plane, wall x = -0.2,
e = 0.5) this measures, in one process:

* the wall time per simulated RK4 step of ``impactpb.sim.simulate`` at B = 1 and B = 1024,
  for a passive run (ZeroTorque, no reference), for the paper's PD (20) with the cubic
  reference and (B = 1) the repetitive controller (32)-(33) (the controller and reference
  are other modules: their cost is included); the B = 1 back end (``native`` or numpy) and,
  for the default thread setting (adaptive, ``SimSettings.threads=None``), how many
  ``abaInParallel`` calls ran with each thread count;
* the time of the dynamics calls one step makes: 4 ``pin.aba`` calls (WORLD convention, the
  variant the simulator uses) at B = 1, 4 ``pin.abaInParallel`` calls over the batch at
  B = 1024, timed on the same states the runs visited (for the adaptive default: the
  faster of 1 thread and all cores).

Run: ``.venv/bin/python benchmarks/first_look.py`` (about a minute on one core). The machine
is shared, so each number is the best of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from impactpb.control import PassivityPD, RepetitiveController, ZeroTorque
from impactpb.reference import design_cubic_reference
from impactpb.robot import Robot
from impactpb.sim import InitialState, Plant, SimSettings, Trajectory, native, simulate
from impactpb.surfaces import Plane

ROOT = Path(__file__).resolve().parent.parent
WORLD = pin.Convention.WORLD


def _best(fn: Any, repeat: int) -> tuple[float, Any]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _aba_floor(robot: Robot, q: np.ndarray, v: np.ndarray, repeat: int) -> float:
    """Seconds per 4 pin.aba calls, on the given (K, n) states."""
    model, data = robot.model, robot.model.createData()
    tau = np.zeros(robot.n)
    aba = pin.aba

    def run() -> None:
        for qi, vi in zip(q, v):
            aba(model, data, qi, vi, tau, WORLD)
            aba(model, data, qi, vi, tau, WORLD)
            aba(model, data, qi, vi, tau, WORLD)
            aba(model, data, qi, vi, tau, WORLD)

    seconds, _ = _best(run, repeat)
    return seconds / q.shape[0]


def _batch_floor(
    robot: Robot, q: np.ndarray, v: np.ndarray, threads: int | None, repeat: int
) -> float:
    """Seconds per 4 pin.abaInParallel calls on (B, n) batches (each of the K rows of q)."""
    batch = q.shape[1]
    pool = robot.batch_pool(batch, threads)
    out = np.empty((batch, robot.n))
    tau = np.zeros((batch, robot.n))

    def run() -> None:
        for qb, vb in zip(q, v):
            for _ in range(4):
                pin.abaInParallel(pool.threads, pool.pool, qb.T, vb.T, tau.T, out.T)

    seconds, _ = _best(run, repeat)
    return seconds / q.shape[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--single-duration", type=float, default=5.0, help="B = 1 run [s]")
    parser.add_argument("--batch-duration", type=float, default=1.2,
                        help="B = 1024 run [s] (past the first impacts at ~1.03 s)")
    parser.add_argument("--batch", type=int, default=1024)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    robot = Robot.from_urdf(
        ROOT / "robots" / "uemura_2link.urdf", tip_frame="tip", gravity=(0, -9.81, 0),
        damping=(0.0, 0.0),
    )
    wall = Plane((-0.2, 0.0, 0.0), (1.0, 0.0, 0.0))
    plant = Plant(robot, wall, 0.5)
    reference = design_cubic_reference(
        robot, wall, [-0.2, -0.3, 0.0], [-0.7, 0.0, 0.0], 1.0, 0.3, [-1.4, -1.9], 0.5
    ).reference
    dq0 = np.array([0.2 * np.pi, 0.2 * np.pi])
    ddq0 = np.array([np.pi, 2 * np.pi])
    rng = np.random.default_rng(0)
    dq_b = dq0 * rng.uniform(0.5, 1.0, (args.batch, 2))
    ddq_b = ddq0 * rng.uniform(-1.0, 1.0, (args.batch, 2))

    print(f"pinocchio {pin.__version__}, 2-link arm, control 1 kHz, 1 RK4 step per tick, "
          f"B = 1 back end: {native.backend()}")
    print(f"{'case':<36}{'steps':>7}{'µs/step':>11}{'ABA µs':>10}{'ratio':>8}"
          f"{'impacts':>9}")

    default_threads = robot.batch_pool(args.batch, None).threads
    b = args.batch
    cases: list[tuple[str, int, float, str, int | None]] = [
        ("B=1    passive (ZeroTorque)", 1, args.single_duration, "none", None),
        ("B=1    PD (20) + cubic reference", 1, args.single_duration, "pd", None),
        ("B=1    repetitive (32)-(33) + cubic", 1, args.single_duration, "rep", None),
        (f"B={b} passive, 1 thread", b, args.batch_duration, "none", 1),
        (f"B={b} PD + cubic ref., 1 thread", b, args.batch_duration, "pd", 1),
        (f"B={b} passive, adaptive 1|{default_threads}", b, args.batch_duration, "none", None),
        (f"B={b} PD + cubic, adaptive 1|{default_threads}", b, args.batch_duration, "pd", None),
    ]
    for label, batch, duration, kind, threads in cases:
        if batch == 1:
            initial = InitialState.from_errors(reference, dq0, ddq0)
        else:
            initial = InitialState.from_errors(reference, dq_b, ddq_b)
        settings = SimSettings(duration=duration, threads=threads)

        def run(initial: InitialState = initial, kind: str = kind,
                settings: SimSettings = settings) -> Trajectory:
            if kind == "none":
                return simulate(plant, ZeroTorque(2), None, initial, settings)
            if kind == "rep":
                ctrl = RepetitiveController([5.0, 2.0], [25.0, 4.0], 5.0, 1.0, 1e-3, 1.3)
                return simulate(plant, ctrl, reference, initial, settings)
            return simulate(plant, PassivityPD([5.0, 2.0], [25.0, 4.0]), reference, initial,
                            settings)

        seconds, traj = _best(run, args.repeat)
        steps = int(traj.meta["steps"])
        per_step = seconds / steps
        if batch == 1:
            floor = _aba_floor(robot, traj.q[:: max(1, traj.t.size // 2000)],
                               traj.v[:: max(1, traj.t.size // 2000)], args.repeat)
        else:
            rows = np.linspace(0, traj.t.size - 1, 20).astype(int)
            qs = np.ascontiguousarray(traj.q[:, rows].transpose(1, 0, 2))
            vs = np.ascontiguousarray(traj.v[:, rows].transpose(1, 0, 2))
            floor = min(_batch_floor(robot, qs, vs, th, args.repeat)
                        for th in ((threads,) if threads is not None else (1, None)))
        calls = traj.meta.get("threads_calls")
        print(f"{label:<36}{steps:>7}{per_step * 1e6:>11.2f}{floor * 1e6:>10.2f}"
              f"{per_step / floor:>8.2f}{traj.n_impacts:>9}"
              + (f"   abaInParallel calls by threads: {calls}" if calls else ""))
    print("ABA µs = 4 pin.aba calls (B = 1) or 4 pin.abaInParallel calls over the batch, "
          "i.e. the dynamics floor of one RK4 step; ratio = µs/step / ABA µs.")


if __name__ == "__main__":
    main()
