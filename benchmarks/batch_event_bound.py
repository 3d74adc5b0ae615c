"""How much of the B = 1024 batch ratio is the event path: a lower bound of the Python tick.

Cases (b) and (b′) of :mod:`bench_sim` (the paper arm, B = 1024 robots, 1.2 s) are timed
twice each, interleaved with the batched ``pin.abaInParallel`` floor, by the estimator of
:mod:`timing`:

- as they run;
- with the event path skipped: every robot keeps the end of its free step, so the tips go
  through the wall and no impact is applied. The physics of that run is wrong; its time is
  what the tick loop costs when the event path costs nothing, a lower bound of any event
  path (Python or compiled) behind the same tick loop.

The last column is the wall time the run spent in the event path, per impact (best run).

Usage::

    python benchmarks/batch_event_bound.py            # 5 rounds
    python benchmarks/batch_event_bound.py --rounds 8
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import bench_sim as bs
from timing import Job, interleave

import impactpb.sim.loop as loop

BATCH = 1024
DURATION_S = 1.2
WARMUP_S = 0.2


@contextmanager
def events_replaced(replacement: Callable[..., None]) -> Iterator[None]:
    """Within the block the tick loop's event path (``loop._Run._events``) is ``replacement``,
    called as ``replacement(original, run, *args)``."""
    original = loop._Run._events
    loop._Run._events = (  # type: ignore[method-assign]
        lambda run, *args: replacement(original, run, *args)
    )
    try:
        yield
    finally:
        loop._Run._events = original  # type: ignore[method-assign]


def _skip(original: Any, run: Any, t0: float, h: float, tau: Any, f1: Any, fd1: Any,
          third: Any, margin: Any, need: Any) -> None:
    """No event path: every robot keeps the end of its free step."""
    run.f, run.fd, run.third = f1, fd1, third
    run.state.reverse()
    run.read_only.reverse()


class EventTimedJob:
    """A :class:`bench_sim.OursJob` whose runs also record the wall time spent in the event
    path [s]."""

    def __init__(self, job: bs.OursJob) -> None:
        self.job = job
        self.event_times: list[float] = []

    def __call__(self) -> list[list[float]]:
        spent = [0.0]

        def timed(original: Any, run: Any, *args: Any) -> None:
            t0 = time.perf_counter()
            original(run, *args)
            spent[0] += time.perf_counter() - t0

        with events_replaced(timed):
            out = self.job()
        self.event_times.append(spent[0])
        return out


class SkippedJob:
    """A :class:`bench_sim.OursJob` run with the event path skipped."""

    def __init__(self, job: bs.OursJob) -> None:
        self.job = job

    def __call__(self) -> list[list[float]]:
        with events_replaced(_skip):
            return self.job()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds")
    rounds = parser.parse_args().rounds
    api = bs.load_api()
    threads = bs.aba_floor.default_threads()
    jobs: dict[str, Job] = dict(bs.floor_jobs("2link", BATCH, (5, 2)))
    ours: dict[str, EventTimedJob] = {}
    for name, shipped in (("(b)", False), ("(b′)", True)):
        case = bs.paper_case(api, "pd", BATCH, None, shipped=shipped)
        ours[name] = EventTimedJob(bs.OursJob(case, DURATION_S, WARMUP_S))
        jobs[name] = ours[name]
        jobs[f"{name} no event path"] = SkippedJob(bs.OursJob(case, DURATION_S, WARMUP_S))
    samples = interleave(jobs, rounds)
    floor = (bs.aba_floor.ABA_PER_RK4_STEP * 1e6 / BATCH
             * min(samples[f"par_{th}"].best() for th in {1, threads}))
    print(f"floor (4 × abaInParallel / B, best of 1 and {threads} threads): "
          f"{floor:.3f} µs per robot-step; {rounds} rounds\n")
    print("| case | µs / robot-step | ratio to floor | median-run ratio | event path µs/impact |")
    print("|---|---|---|---|---|")
    for name in ("(b)", "(b′)"):
        steps = ours[name].job.steps  # steps of one run
        full, bare = (samples[k].summary(1e6 / steps / BATCH)
                      for k in (name, f"{name} no event path"))
        impacts = bs.count_impacts(ours[name].job.traj)
        per_impact = min(ours[name].event_times) / impacts * 1e6 if impacts else None
        for label, s, extra in ((name, full, per_impact), (f"{name} no event path", bare, None)):
            print(f"| {label} | {s['value']:.3f} | {s['value'] / floor:.2f} | "
                  f"{s['run_median'] / floor:.2f} | {'' if extra is None else f'{extra:.0f}'} |")


if __name__ == "__main__":
    main()
