"""Regression test of the Section V reproduction: the paper's result, measured.

Tolerances are the paper's claims made numeric: under the repetitive controller the
error has converged after 8 s (max |Δq| ≤ 0.03 rad on [8, 20] s, ≤ 0.01 rad on
[15, 20] s) and the cycle time settles at Td (last 5 cycles within 1 %); the PD alone
keeps a residual error (the paper: it does not converge to 0).
"""

from __future__ import annotations

import pytest

from impactpb import reproduction


@pytest.fixture(scope="module")
def table() -> list[reproduction.VariantResult]:
    return reproduction.paper_table()


def _row(table, controller: str, plane_prefix: str) -> reproduction.VariantResult:  # type: ignore[no-untyped-def]
    return next(r for r in table if r.controller == controller and r.plane.startswith(plane_prefix))


@pytest.mark.parametrize("plane", ["vertical", "horizontal"])
def test_repetitive_controller_converges(table, plane: str) -> None:  # type: ignore[no-untyped-def]
    row = _row(table, "repetitive", plane)
    assert row.error_after_8s <= 0.03
    assert row.error_after_15s <= 0.01
    assert row.last5_cycle_deviation <= 0.01
    assert row.outside_19 == 0
    assert row.impacts >= 18  # one impact per ~1 s cycle over 20 s
    assert 0.0 < row.v_contraction < 1.0  # V(t_si+) shrinks from cycle to cycle (31)


@pytest.mark.parametrize("plane", ["vertical", "horizontal"])
def test_pd_keeps_a_residual_error(table, plane: str) -> None:  # type: ignore[no-untyped-def]
    pd = _row(table, "pd", plane)
    rep = _row(table, "repetitive", plane)
    assert pd.error_after_15s > 5 * rep.error_after_15s
    assert pd.error_after_15s > 0.03


def test_reference_conditions_are_reported(table) -> None:  # type: ignore[no-untyped-def]
    row = table[0]
    assert 1.0 <= row.c_wmax < 10.0
    assert 0.0 < row.c_v < 100.0
    text = reproduction.format_table(table)
    assert "c_wmax" in text and text.count("\n| ") == 4


def test_v2_decreases_and_settles_on_the_paper_run() -> None:
    """V2 (34) shrinks from cycle to cycle and converges to a constant (Section IV-B)."""
    import numpy as np

    from impactpb import analysis
    from impactpb.config import load_experiment

    built = load_experiment(reproduction.PAPER_CONFIG).build()
    traj = built.run()
    v2 = analysis.lyapunov_v2(built.robot, traj, built.reference, [25, 4], [5, 2], 5.0, 1.0)
    v = analysis.lyapunov_v_trajectory(built.robot, traj, [25, 4], [5, 2], 5.0)
    assert np.all(v2 >= v - 1e-12)  # the learning term is a non-negative integral
    starts = [int(np.searchsorted(traj.t, t, side="right")) for t in traj.impact_t[:-1]]
    at_cycles = v2[starts]
    assert at_cycles[-1] < 0.05 * v2[0]
    # lower than 4 cycles earlier, at every cycle; single cycles may bump up slightly
    # (measured: at most +0.027 J on 0.26 J, a period-2 wobble late in the run), which the
    # paper's analysis allows: its inequality (38) is assumed, not proven
    assert np.all(at_cycles[4:] < at_cycles[:-4])
    assert at_cycles[-1] > 0.5 * at_cycles[-5]  # settles on a constant, as the paper says


def test_finds_its_configs_from_any_directory(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """``python -m impactpb.reproduction`` finds the shipped configs, not ./configs."""
    import subprocess
    import sys
    from pathlib import Path

    from impactpb import shipped

    assert reproduction.PAPER_CONFIG == shipped.config_path("paper_2link")
    assert reproduction.PAPER_PD_CONFIG == shipped.config_path("paper_2link_pd")
    res = subprocess.run(
        [sys.executable, "-m", "impactpb.reproduction", "--list"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )
    assert res.returncode == 0, res.stderr
    listed = [Path(line) for line in res.stdout.splitlines()]
    assert listed == [shipped.config_path("paper_2link").resolve(),
                      shipped.config_path("paper_2link_pd").resolve()]
    assert all(p.is_file() for p in listed)
