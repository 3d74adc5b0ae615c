"""The compiled step alone against its floor: ``RobotKernel.step`` vs 4 × ``abaInParallel``.

Case (b) of :mod:`bench_sim` divides the whole batch run (kernel, Python tick, event path,
log) by the floor ``4 × t(pin.abaInParallel) / B``. This script isolates the first term: one
``RobotKernel.step`` of a batch of ``B`` paper arms (RK4: four ABA calls per robot, plus the
tip position and velocity at the end state) against ``4 × pin.abaInParallel`` on the same
states, both with 1 and with all threads, sampled in turns (rounds of ``calls`` calls each)
so both see the same load. It prints µs per robot-step and the ratio per round.

Usage::

    python benchmarks/kernel_floor.py                 # B = 1024, 4 rounds
    python benchmarks/kernel_floor.py --batch 4096 --rounds 6
"""

from __future__ import annotations

import argparse
import time

import aba_floor
import numpy as np
import paper_setup as paper
import pinocchio as pin

import impactpb as ipb
from impactpb.sim.kernel import RobotKernel


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--batch", type=int, default=1024, help="B (default 1024)")
    parser.add_argument("--rounds", type=int, default=4, help="rounds (default 4)")
    parser.add_argument("--calls", type=int, default=200, help="calls per sample (200)")
    args = parser.parse_args(argv)
    batch, calls = args.batch, args.calls
    robot = ipb.Robot.from_urdf(paper.URDF_2LINK, tip_frame=paper.TIP_FRAME,
                                gravity=paper.GRAVITY, damping=(0.0, 0.0))
    kernel = RobotKernel(robot)
    model = paper.load_2link()
    qf, vf, tauf = aba_floor.realistic_inputs(model, batch)
    q, v, tau = (np.ascontiguousarray(a.T) for a in (qf, vf, tauf))
    q1, v1, tip = np.empty_like(q), np.empty_like(v), np.empty((batch, 6))
    pool = pin.ModelPool(model, batch)
    acc = np.zeros((model.nv, batch), order="F")
    cores = aba_floor.default_threads()

    def ours(threads: int) -> float:
        t0 = time.perf_counter()
        for _ in range(calls):
            kernel.step(q, v, tau, paper.DT, q1, v1, tip, threads)
        return (time.perf_counter() - t0) / calls / batch * 1e6

    def floor(threads: int) -> float:
        t0 = time.perf_counter()
        for _ in range(calls):
            pin.abaInParallel(threads, pool, qf, vf, tauf, acc)
        return aba_floor.ABA_PER_RK4_STEP * (time.perf_counter() - t0) / calls / batch * 1e6

    ours(1), floor(1)  # warm-up
    print(f"B = {batch}, µs per robot-step: kernel / floor (ratio), 1 thread and {cores}")
    for r in range(args.rounds):
        k1, f1, kn, fn = ours(1), floor(1), ours(cores), floor(cores)
        print(f"round {r + 1}: 1 thread {k1:.3f} / {f1:.3f} ({k1 / f1:.2f}), "
              f"{cores} threads {kn:.3f} / {fn:.3f} ({kn / fn:.2f})")


if __name__ == "__main__":
    main()
