"""Time of the user's whole call for the paper run: ``load_experiment("paper_2link").run()``.

Prints the best CPU time and the best wall time over ``--reps`` runs (after one warm-up
run), and where impactpb was imported from. To compare two versions, run it with each on
``PYTHONPATH`` in turns (CPU time is the steadier figure on a shared machine), e.g.::

    for i in 1 2 3; do
      PYTHONPATH=/path/old python benchmarks/paper_run_time.py
      PYTHONPATH=/path/new python benchmarks/paper_run_time.py
    done
"""

from __future__ import annotations

import argparse
import time

import impactpb as ipb


def main() -> None:
    """Run the paper experiment ``--reps`` times; print the best CPU and wall times."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=8)
    parser.add_argument("--config", default="paper_2link")
    args = parser.parse_args()
    experiment = ipb.load_experiment(args.config)
    experiment.run()  # warm-up
    cpu, wall = [], []
    for _ in range(args.reps):
        c0, w0 = time.process_time(), time.perf_counter()
        experiment.run()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    print(f"{args.config}: best CPU {min(cpu):.4f} s, best wall {min(wall):.4f} s "
          f"over {args.reps} runs (impactpb from {ipb.__file__})")


if __name__ == "__main__":
    main()
