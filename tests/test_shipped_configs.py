"""The shipped experiment configs: they load, build, run, and the arm configs converge.

1. Every shipped config (:func:`impactpb.shipped.shipped_configs`: the YAML files in
   ``impactpb/configs/``, linked as ``configs/``) and every ``tests/data/configs/user_*.yaml``
   (found by listing, so a new config is covered automatically) loads and builds; its
   reference conditions are finite and the initial tip is on the free side of the surface.
2. Every shipped config runs for 1 s of simulated time without error.
3. The arms beyond the paper converge under the repetitive controller (32)-(33) on their
   full duration: max |Δq| over the last 5 s stays below a tolerance about 1.6-1.9 times
   the value measured when the configs were tuned (in the comments below), and every
   cycle satisfies assumption (19).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from impactpb.analysis import cycle_statistics, max_abs_error
from impactpb.config import load_experiment
from impactpb.shipped import config_path, shipped_configs

USER_CONFIGS_DIR = Path(__file__).resolve().parent / "data" / "configs"

SHIPPED = [config_path(name) for name in shipped_configs()]
USER = sorted(USER_CONFIGS_DIR.glob("user_*.yaml"))


def _id(path: Path) -> str:
    return f"configs/{path.name}" if path in SHIPPED else f"tests/data/configs/{path.name}"


def test_the_globs_find_the_configs() -> None:
    names = {p.name for p in SHIPPED + USER}
    assert {
        "paper_2link.yaml",
        "ur5_hammer_table.yaml",
        "panda_strike_sphere.yaml",
        "double_pendulum_wall.yaml",
        "user_three_link_table.yaml",
    } <= names


# ----------------------------------------------------------------------------- (1) build


@pytest.mark.parametrize("path", SHIPPED + USER, ids=_id)
def test_config_builds(path: Path) -> None:
    built = load_experiment(path).build()
    n = built.n
    assert n >= 1
    distance = np.asarray(built.initial_distance, dtype=float)
    assert np.all(np.isfinite(distance))
    assert np.all(distance > 0.0), f"initial tip not in free space: f = {distance}"
    q0 = np.asarray(built.initial.q, dtype=float)
    v0 = np.asarray(built.initial.v, dtype=float)
    assert q0.shape[-1] == n and v0.shape[-1] == n
    assert np.all(np.isfinite(q0)) and np.all(np.isfinite(v0))
    design = built.design
    if design is None:  # controller none with an absolute initial state
        assert built.reference is None
        return
    for name in (
        "c_wmax",
        "c_v",
        "normal_impact_speed",
        "normal_exit_speed",
        "max_travel",
        "min_singular_value",
    ):
        value = getattr(design, name)
        assert math.isfinite(value), f"{name} = {value}"
    assert design.c_wmax >= 1.0 - 1e-9  # eq. (13): the ratio is 1 at t = Td
    assert design.c_v > 0.0
    assert design.normal_impact_speed > 0.0
    assert design.max_travel > 0.0
    for name in ("q_impact", "v_pre", "v_post", "phi_hat"):
        assert np.all(np.isfinite(getattr(design, name))), name


# -------------------------------------------------------------------------- (2) short run


@pytest.mark.parametrize("path", SHIPPED, ids=_id)
def test_config_runs_for_one_second(path: Path) -> None:
    traj = load_experiment(path, overrides=["sim.duration=1.0"]).run()
    assert traj.failure is None
    assert traj.t[-1] == pytest.approx(1.0, abs=1e-9)
    assert np.all(np.isfinite(traj.q)) and np.all(np.isfinite(traj.v))


# ---------------------------------------------------------------------- (3) convergence

# config -> (tolerance on max |Δq| over the last 5 s [rad], value measured (update: causal) [rad],
#            fewest impacts expected over the run)
CONVERGENCE = {
    # UR5 on a table, 4 kHz; PD alone with the same gains: 0.035 rad
    config_path("ur5_hammer_table"): (0.010, 0.0062, 19),
    # Panda on a ball, 5 kHz; PD alone: 0.078 rad
    config_path("panda_strike_sphere"): (0.0075, 0.0038, 18),
    # double pendulum on a wall, 1 kHz; PD alone: 0.34 rad
    config_path("double_pendulum_wall"): (0.00035, 0.00019, 18),
    # user 3-link URDF on a table, 1 kHz; PD alone: 0.069 rad
    USER_CONFIGS_DIR / "user_three_link_table.yaml": (0.0075, 0.0038, 19),
}


@pytest.mark.parametrize("path", list(CONVERGENCE), ids=_id)
def test_repetitive_controller_converges(path: Path) -> None:
    tolerance, measured, min_impacts = CONVERGENCE[path]
    assert measured < tolerance <= 2.0 * measured
    experiment = load_experiment(path)
    config = experiment.config
    assert config.controller.type == "repetitive"
    assert config.sim.duration >= 15.0
    traj = experiment.run()
    assert traj.failure is None
    t_end = float(traj.t[-1])
    assert t_end == pytest.approx(config.sim.duration, abs=1e-9)
    error = max_abs_error(traj, t_end - 5.0)
    assert error < tolerance, f"max |dq| over the last 5 s = {error:.5f} rad"
    assert len(traj.impact_t) >= min_impacts
    stats = cycle_statistics(traj.cycle_times, config.reference.period, config.reference.overrun)
    assert stats.outside_assumption_19 == 0  # every T_i within (Td - Ts, Td + Ts), eq. (19)
    assert stats.last_relative_deviation < 0.01  # the last cycles settle at Td
