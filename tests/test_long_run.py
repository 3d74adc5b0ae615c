"""Long-run stability of the repetitive controller (issue 13), on every shipped config using it.

The literal sampled law (33) (``controller.update: literal``, ``filter: none``) diverges on
long runs: the tick-to-tick alternating part of the learned feedforward grows 2-5 % per cycle
until the arm exceeds ``sim.max_speed`` (paper_2link at 446 s, double_pendulum_wall at 197 s,
ur5_hammer_table at 268 s, panda_strike_sphere at 253 s). As shipped (``update: causal``,
the Panda with its Gaussian Q-filter at 20 Hz) every config stays bounded and keeps
converging: max |Δq| over the last 100 s is at most twice its value over [15, 20] s (and
below 0.01 rad for paper_2link).

Durations (simulated, each at the config's own control rate): 600 s, except the Panda,
whose ticks run in Python (a sphere: no native ticks) at 5 kHz, 150 s (about 60-100 s of
wall time on this machine; 600 s would take 4-7 min). ``benchmarks/long_run_stability.py``
runs the full hour of every config.
"""

from __future__ import annotations

import numpy as np
import pytest

from impactpb.analysis import max_abs_error
from impactpb.config import load_experiment
from impactpb.errors import SimulationError
from impactpb.shipped import shipped_configs

#: Simulated duration of the slow test per config [s] (default 600).
DURATION = {"panda_strike_sphere": 150.0}
#: Absolute bounds on max |Δq| over the last 100 s [rad], besides the 2x rule.
ABSOLUTE = {"paper_2link": 0.01}

REPETITIVE = [name for name in shipped_configs()
              if load_experiment(name).config.controller.type == "repetitive"]


def test_every_shipped_repetitive_config_is_covered() -> None:
    assert set(REPETITIVE) == {"paper_2link", "double_pendulum_wall", "ur5_hammer_table",
                               "panda_strike_sphere"}


@pytest.mark.slow
@pytest.mark.parametrize("name", REPETITIVE)
def test_long_run_is_bounded_and_keeps_its_early_error(name: str) -> None:
    duration = DURATION.get(name, 600.0)
    experiment = load_experiment(name, overrides=[f"sim.duration={duration}"])
    rate = experiment.config.sim.control_rate
    every = max(1, round(rate / 1000.0))  # the error sampled at 1 kHz
    traj = experiment.with_overrides([f"sim.log_every={every}"]).run()
    assert traj.failure is None
    assert float(traj.t[-1]) == pytest.approx(duration, abs=1e-9)
    assert np.all(np.isfinite(traj.q)) and np.all(np.isfinite(traj.v))
    early = max_abs_error(traj, 15.0, 20.0)
    last = max_abs_error(traj, duration - 100.0)
    assert last <= 2.0 * early, f"max |dq|: {early:.3g} rad on [15, 20] s, {last:.3g} at the end"
    assert last <= ABSOLUTE.get(name, np.inf)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_2link", "double_pendulum_wall"])
def test_the_literal_law_diverges(name: str) -> None:
    """The issue itself, kept as a regression of the literal law (fast configs only)."""
    experiment = load_experiment(name, overrides=[
        "sim.duration=600", "sim.log_every=10",
        "controller.update=literal", "controller.filter=none",
    ])
    with pytest.raises(SimulationError) as info:
        experiment.run()
    assert info.value.diverged
    assert 100.0 < info.value.time < 500.0
