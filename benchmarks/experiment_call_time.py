"""Wall time of the user's whole call, ``ipb.load_experiment(CONFIG, ...).run()``, per config.

Reading the YAML, building the arm, deriving the gains, designing the reference and the
simulation, for every shipped config (``configs/*.yaml`` and ``configs/zoo/*.yaml``) over a
short run; the best of ``--repeats`` calls after one untimed call per config (imports and
first-use costs), with the simulation's own wall time beside it, and the best simulation
wall time of the same built experiment with ``SimSettings.native_ticks = False`` (every
tick in the Python loop; about the first where the run cannot take the compiled ticks).

Usage::

    python benchmarks/experiment_call_time.py               # 3 s runs, best of 3
    python benchmarks/experiment_call_time.py --duration 1 --repeats 5
"""

from __future__ import annotations

import argparse
import dataclasses
import time
import warnings
from pathlib import Path

import impactpb as ipb

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def python_ticks_time(path: Path, duration: float, repeats: int) -> float:
    """Best simulation wall time [s] of the config with every tick in the Python loop."""
    built = ipb.load_experiment(path, [f"sim.duration={duration}"]).build()
    python = dataclasses.replace(built, settings=dataclasses.replace(built.settings,
                                                                     native_ticks=False))
    return min(float(python.run().meta["wall_time"]) for _ in range(repeats))


def call_time(path: Path, duration: float, repeats: int) -> tuple[float, float]:
    """Best wall time of the whole call and the simulation's wall time in it [s]."""
    best, sim = float("inf"), float("nan")
    for _ in range(repeats):
        t0 = time.perf_counter()
        traj = ipb.load_experiment(path, [f"sim.duration={duration}"]).run()
        wall = time.perf_counter() - t0
        if wall < best:
            best, sim = wall, float(traj.meta["wall_time"])
    return best, sim


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=3.0, help="simulated time [s]")
    parser.add_argument("--repeats", type=int, default=3, help="timed calls per config")
    args = parser.parse_args()
    paths = sorted(CONFIGS.glob("*.yaml")) + sorted((CONFIGS / "zoo").glob("*.yaml"))
    print(f"| config | whole call [s] | of which simulate [s] | simulate, Python ticks [s] | "
          f" ({args.duration:g} s runs, best of {args.repeats})")
    print("|---|---|---|---|")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # URDF limit warnings of the zoo arms
        for path in paths:
            call_time(path, args.duration, 1)  # untimed: imports, first use
            best, sim = call_time(path, args.duration, args.repeats)
            python = python_ticks_time(path, args.duration, args.repeats)
            print(f"| {path.relative_to(CONFIGS).with_suffix('')} | {best:.3f} | {sim:.3f} | "
                  f"{python:.3f} |", flush=True)


if __name__ == "__main__":
    main()
