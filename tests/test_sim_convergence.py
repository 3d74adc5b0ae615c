"""Step convergence of a controlled run with impacts (``docs/architecture.md``, digital control).

The paper's 2-link arm hammering the wall x = −0.2 under the PD (20) for 10 s, e = 0.5,
1 kHz control: halving the RK4 step (substeps 1 → 2) must change the final state by less
than the stated tolerance, 1e-8 rad and 1e-7 rad/s, and the impact times by less than
1e-9 s; the 2 → 4 change must be about 16 times smaller (RK4 is 4th order, the located
impacts do not degrade it).
"""

from __future__ import annotations

import numpy as np

from impactpb.control import PassivityPD
from impactpb.reference import design_cubic_reference
from impactpb.robot import Robot
from impactpb.sim import InitialState, Plant, SimSettings, Trajectory, simulate
from impactpb.surfaces import Plane

#: Stated tolerances of the substeps 1 → 2 change of the final state of the 10 s run.
Q_TOL = 1e-8  # [rad]
V_TOL = 1e-7  # [rad/s]
T_TOL = 1e-9  # [s], impact times


def test_halving_the_step_changes_a_10s_run_below_tolerance(paper_robot: Robot) -> None:
    wall = Plane((-0.2, 0.0, 0.0), (1.0, 0.0, 0.0))
    reference = design_cubic_reference(
        paper_robot, wall, [-0.2, -0.3, 0.0], [-0.7, 0.0, 0.0], 1.0, 0.3, [-1.4, -1.9], 0.5
    ).reference
    plant = Plant(paper_robot, wall, 0.5)
    initial = InitialState.from_errors(reference, [0.2 * np.pi] * 2, [np.pi, 2 * np.pi])
    runs: dict[int, Trajectory] = {}
    for substeps in (1, 2, 4):
        runs[substeps] = simulate(
            plant, PassivityPD([5.0, 2.0], [25.0, 4.0]), reference, initial,
            SimSettings(duration=10.0, substeps=substeps),
        )
    counts = {k: r.n_impacts for k, r in runs.items()}
    assert counts[1] == counts[2] == counts[4] >= 9

    def change(a: int, b: int) -> tuple[float, float, float]:
        ra, rb = runs[a], runs[b]
        return (
            float(np.abs(ra.q[-1] - rb.q[-1]).max()),
            float(np.abs(ra.v[-1] - rb.v[-1]).max()),
            float(np.abs(ra.impact_t - rb.impact_t).max()),
        )

    dq12, dv12, dt12 = change(1, 2)
    dq24, dv24, _ = change(2, 4)
    assert dq12 < Q_TOL and dv12 < V_TOL and dt12 < T_TOL, (dq12, dv12, dt12)
    assert 8.0 < dq12 / dq24 < 32.0 and 8.0 < dv12 / dv24 < 32.0, (dq12 / dq24, dv12 / dv24)
