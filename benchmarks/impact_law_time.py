"""Time of one impact of the impact law (eq. (6)) on the simulator's path: ``ImpactLaw.apply``.

The simulator applies the law to the impacts of one step together: one state in a single
run, one per robot that hit in that step in a batch. The cost per impact is timed for 1,
10 and 100 states in one call. Arms: the paper's 2-link arm at its wall and the Panda of
example-robot-data at a table, each at a fixed configuration (``check_contact=False``: the
tip need not be on the plane for the timing).

Usage::

    python benchmarks/impact_law_time.py            # µs per call, best of 5 × 3000
"""

from __future__ import annotations

import timeit

import numpy as np
import paper_setup as paper

import impactpb as ipb
from impactpb.impact import ImpactLaw
from impactpb.surfaces import Plane


def per_call_us(law: ImpactLaw, q: np.ndarray, v: np.ndarray, number: int = 3000) -> float:
    """Best of 5 timings of ``number`` calls, per call [µs]."""
    runs = timeit.repeat(lambda: law.apply(q, v, check_contact=False), number=number, repeat=5)
    return min(runs) / number * 1e6


BATCHES = (1, 10, 100)  # states per call


def main() -> None:
    arms = {
        "2link": (ipb.Robot.from_urdf(paper.URDF_2LINK, tip_frame=paper.TIP_FRAME,
                                      gravity=paper.GRAVITY), np.array([0.3, 1.2]),
                  Plane(point=paper.WALL_POINT, normal=paper.WALL_NORMAL)),
        "panda": (ipb.Robot.from_example_robot_data("panda"),
                  np.array([0.1, 0.2, 0.3, -1.5, 0.1, 1.8, 0.5]),
                  Plane(point=[0.0, 0.0, 0.3], normal=[0.0, 0.0, 1.0])),
    }
    for name, (robot, q, plane) in arms.items():
        law = ImpactLaw(robot, plane, paper.RESTITUTION)
        times = []
        for b in BATCHES:
            qb = q if b == 1 else np.tile(q, (b, 1))
            vb = np.ones(qb.shape)
            times.append(per_call_us(law, qb, vb, number=max(30, 3000 // b)) / b)
        print(f"{name} (n = {robot.n}): ImpactLaw.apply, µs per impact, "
              + ", ".join(f"{t:.1f} ({b} per call)" for t, b in zip(times, BATCHES, strict=True)))


if __name__ == "__main__":
    main()
