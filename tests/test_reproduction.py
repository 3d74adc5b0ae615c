"""Regression test of the Section V reproduction (issue: the paper's result, measured).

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
