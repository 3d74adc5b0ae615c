"""The Pinocchio floor: what one RK4 step costs in Pinocchio's C++ alone.

An RK4 step needs four forward-dynamics evaluations, so the floor of one simulated step is

- single robot: ``4 × t(pin.aba(model, data, q, v, tau))`` (Python call included: a
  Python-driven simulator cannot call ABA more cheaply than that);
- batch of ``B``: ``4 × t(pin.abaInParallel(threads, pool, Q, V, TAU, A)) / B`` per robot,
  ``pool = pin.ModelPool(model, B)``, arrays ``(n, B)`` float64 in Fortran order.

Inputs are realistic: configurations within ±π, velocities within ±3 rad/s, torques of the
size of the gravity torques, fixed across the timing loop (so the cost is not dominated by
drawing random numbers). :func:`aba_loop` / :func:`aba_parallel_loop` give the timing loops
the benchmark samples in windows (:mod:`timing`); :func:`time_aba` /
:func:`time_aba_parallel` are stand-alone figures (minimum over ``repeats`` loops after a
warm-up loop, median returned as well).
"""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import pinocchio as pin

ABA_PER_RK4_STEP = 4


@dataclass(frozen=True)
class Timing:
    """A repeated timing.

    Attributes:
        min_us: Minimum over the repetitions [µs].
        median_us: Median over the repetitions [µs].
        repeats: Number of timed repetitions.
        calls: Calls per repetition.
    """

    min_us: float
    median_us: float
    repeats: int
    calls: int

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return asdict(self)


def default_threads() -> int:
    """All the cores this process may use (the simulator's default ``threads``)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def realistic_inputs(
    model: pin.Model, batch: int, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(n, batch)`` Fortran-ordered q [rad], v [rad/s], tau [N·m] of realistic size."""
    rng = np.random.default_rng(seed)
    n = model.nv
    q = rng.uniform(-np.pi, np.pi, (n, batch))
    q = np.clip(q, model.lowerPositionLimit[:, None], model.upperPositionLimit[:, None])
    v = rng.uniform(-3.0, 3.0, (n, batch))
    data = model.createData()
    tau = np.empty((n, batch))
    for j in range(batch):  # torques of the size of gravity, so accelerations are moderate
        tau[:, j] = pin.computeGeneralizedGravity(model, data, q[:, j]) * rng.uniform(
            0.5, 1.5, n
        )
    return np.asfortranarray(q), np.asfortranarray(v), np.asfortranarray(tau)


def _loop_time(fn: Any, calls: int, repeats: int) -> Timing:
    fn(max(1, calls // 10))  # warm-up
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(calls)
        samples.append((time.perf_counter() - t0) / calls * 1e6)
    return Timing(min(samples), statistics.median(samples), repeats, calls)


def time_aba(model: pin.Model, calls: int = 20000, repeats: int = 7) -> Timing:
    """Time one ``pin.aba(model, data, q, v, tau)`` call [µs]."""
    data = model.createData()
    qs, vs, taus = realistic_inputs(model, 1)
    q, v, tau = qs[:, 0].copy(), vs[:, 0].copy(), taus[:, 0].copy()
    aba = pin.aba

    def run(k: int) -> None:
        for _ in range(k):
            aba(model, data, q, v, tau)

    return _loop_time(run, calls, repeats)


def time_aba_parallel(
    model: pin.Model,
    batch: int,
    threads: int | None = None,
    robot_calls: int = 400_000,
    repeats: int = 7,
) -> Timing:
    """Time one ``pin.abaInParallel`` call on a batch and return it **per robot** [µs].

    Args:
        model: The arm.
        batch: ``B``.
        threads: Threads for ``abaInParallel`` (``None``: all cores; capped at ``B``,
            since the pool holds ``B`` model/data pairs).
        robot_calls: Robot-evaluations per repetition (sets the loop length).
        repeats: Timed repetitions.
    """
    threads = min(threads or default_threads(), batch)
    pool = pin.ModelPool(model, batch)
    q, v, tau = realistic_inputs(model, batch)
    acc = np.zeros((model.nv, batch), order="F")
    aba_par = pin.abaInParallel

    def run(k: int) -> None:
        for _ in range(k):
            aba_par(threads, pool, q, v, tau, acc)

    calls = max(20, robot_calls // batch)
    per_call = _loop_time(run, calls, repeats)
    return Timing(per_call.min_us / batch, per_call.median_us / batch, repeats, calls)


def aba_loop(model: pin.Model) -> Callable[[int], float]:
    """``loop(k)`` runs ``k`` ``pin.aba`` calls on fixed realistic inputs, returns seconds."""
    data = model.createData()
    qs, vs, taus = realistic_inputs(model, 1)
    q, v, tau = qs[:, 0].copy(), vs[:, 0].copy(), taus[:, 0].copy()
    aba = pin.aba

    def loop(k: int) -> float:
        t0 = time.perf_counter()
        for _ in range(k):
            aba(model, data, q, v, tau)
        return time.perf_counter() - t0

    loop(100)  # warm-up
    return loop


def aba_parallel_loop(model: pin.Model, batch: int, threads: int) -> Callable[[int], float]:
    """``loop(k)`` runs ``k`` ``pin.abaInParallel`` calls on a batch, returns seconds.

    ``pool = pin.ModelPool(model, batch)``; arrays ``(n, batch)`` Fortran order; ``threads``
    is capped at ``batch``.
    """
    threads = min(threads, batch)
    pool = pin.ModelPool(model, batch)
    q, v, tau = realistic_inputs(model, batch)
    acc = np.zeros((model.nv, batch), order="F")
    aba_par = pin.abaInParallel

    def loop(k: int) -> float:
        t0 = time.perf_counter()
        for _ in range(k):
            aba_par(threads, pool, q, v, tau, acc)
        return time.perf_counter() - t0

    loop(2)  # warm-up
    return loop


def check_parallel_matches(model: pin.Model, batch: int = 16) -> float:
    """Max ``|abaInParallel − aba|`` over a batch (a sanity check of the batched call)."""
    data = model.createData()
    pool = pin.ModelPool(model, batch)
    q, v, tau = realistic_inputs(model, batch, seed=1)
    acc = np.zeros((model.nv, batch), order="F")
    pin.abaInParallel(min(default_threads(), batch), pool, q, v, tau, acc)
    single = np.stack(
        [pin.aba(model, data, q[:, j], v[:, j], tau[:, j]) for j in range(batch)], axis=1
    )
    return float(np.max(np.abs(acc - single)))
