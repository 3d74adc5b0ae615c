"""One timing estimator for every figure of the benchmark: minimum over windows.

The machine is shared (2 cores, other engineers running tests), so a long timed run is
almost never free of disturbance, and a floor measured minutes before a simulation run saw
a different load. Two rules make the ratios comparable:

1. **Same estimator, same granularity.** Every job is cut into windows of the same work:
   ``SEGMENT_STEPS`` RK4 steps (0.1 s simulated at 1 kHz). Our simulator is cut by its
   progress callback, the MuJoCo loop by a time stamp every ``SEGMENT_STEPS`` steps, and a
   floor window is ``4 × SEGMENT_STEPS`` ABA calls. A deterministic job does the same work
   in window ``k`` in every repetition, so its estimate is ``Σ_k min_r t[r, k]``: the
   quietest observation of every window, summed. A floor window is one constant-cost loop,
   so its estimate is the minimum over all windows. The whole-run minimum and median are
   recorded alongside.
2. **Interleaving.** The jobs whose figures are divided by each other (ours, its floor,
   MuJoCo) are sampled in turns — ``for r in repetitions: for job in jobs: sample`` — so
   numerator and denominator see the same load.
"""

from __future__ import annotations

import statistics
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

SEGMENT_STEPS = 100  # RK4 steps per window (0.1 s simulated at 1 kHz)

Job = Callable[[], list[list[float]]]
"""A timing job: one call returns one or more runs, each a list of window times [s]."""


@dataclass
class Samples:
    """Runs of one deterministic job, each a list of window wall times [s].

    Attributes:
        runs: The recorded runs.
        error: Why the job stopped (an exception), if it did.
    """

    runs: list[list[float]] = field(default_factory=list)
    error: str | None = None

    def best(self) -> float:
        """``Σ_k min_r t[r, k]`` [s] (minimum of the totals if the runs differ in length)."""
        if len({len(r) for r in self.runs}) == 1:
            return sum(min(col) for col in zip(*self.runs))
        return self.run_min()

    def run_min(self) -> float:
        """Minimum over runs of the run's total [s]."""
        return min(sum(r) for r in self.runs)

    def run_median(self) -> float:
        """Median over runs of the run's total [s]."""
        return statistics.median(sum(r) for r in self.runs)

    def summary(self, scale: float) -> dict[str, Any]:
        """The estimates times ``scale`` (e.g. µs per robot-step per second of run)."""
        return {
            "value": self.best() * scale,
            "run_min": self.run_min() * scale,
            "run_median": self.run_median() * scale,
            "runs": len(self.runs),
            "windows_per_run": len(self.runs[0]),
        }


def interleave(
    jobs: dict[str, Job], repeats: int, budget_s: float | None = None
) -> dict[str, Samples]:
    """Sample every job once per round, ``repeats`` rounds (fewer if over ``budget_s``).

    A job that raises is dropped from the later rounds; its :attr:`Samples.error` says why.
    """
    samples = {name: Samples() for name in jobs}
    live = dict(jobs)
    t0 = time.perf_counter()
    for _ in range(repeats):
        for name, job in list(live.items()):
            try:
                samples[name].runs.extend(job())
            except Exception as err:  # noqa: BLE001 - report the row, keep the benchmark
                traceback.print_exc()
                samples[name].error = f"{type(err).__name__}: {err}"
                del live[name]
        if budget_s is not None and time.perf_counter() - t0 > budget_s:
            break
    return samples


def windows(fn: Callable[[int], float], calls: int, min_windows: int, slot_s: float) -> Job:
    """A floor job: time ``fn(calls)`` (returns seconds) for ≥ ``min_windows`` windows and
    until ``slot_s`` seconds passed; each window becomes a one-window run, per call [s]."""

    def job() -> list[list[float]]:
        out: list[list[float]] = []
        t0 = time.perf_counter()
        while len(out) < min_windows or time.perf_counter() - t0 < slot_s:
            out.append([fn(calls) / calls])
            if len(out) >= 50 * min_windows:
                break
        return out

    return job
