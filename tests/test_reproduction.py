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


#: The stability columns of the Section V table as the README prints them (1 kHz):
#: V rises, V2 rises, c12 and c13 of (31) (PD only), max |Δq̇| for t ≥ 15 s (whole cycles,
#: after the window past the impact).
README_STABILITY = {
    ("repetitive", "vertical"): ("3 of 20", "0 of 19", None, None, "0.396", "0.081"),
    ("repetitive", "horizontal"): ("7 of 19", "0 of 18", None, None, "0.471", "0.112"),
    ("pd", "vertical"): ("9 of 19", None, "0.00334", "2.92", "5.814", "0.520"),
    ("pd", "horizontal"): ("2 of 19", None, "0.0158", "0.0984", "1.498", "0.109"),
}


def _agrees(value: float, printed: str) -> bool:
    decimals = len(printed.partition(".")[2])
    return abs(value - float(printed)) <= 0.5 * 10.0 ** -decimals * (1 + 1e-9)


@pytest.mark.parametrize("variant", list(README_STABILITY))
def test_stability_columns_of_the_table(table, variant) -> None:  # type: ignore[no-untyped-def]
    """V and V2 rises, c12 of (31) only for the PD, Δq̇ after 15 s: the README's numbers."""
    row = _row(table, *variant)
    v, v2, c12, c13, dv, dv_late = README_STABILITY[variant]
    assert f"{row.v_rises} of {row.v_compared}" == v
    assert (None if row.v2_rises is None else f"{row.v2_rises} of {row.v2_compared}") == v2
    if c12 is None:
        assert row.c12 is None and row.c13 is None  # (31) is the PD's
    else:
        assert row.c12 is not None and row.c13 is not None
        assert f"{row.c12:.3g}" == c12 and f"{row.c13:.3g}" == c13
        assert all(r.v_rises >= 0 for r in table)
    assert _agrees(row.max_dv_after_15s, dv) and _agrees(row.max_dv_late_after_15s, dv_late)
    assert row.max_dv_late_after_15s < row.max_dv_after_15s  # the spike is after the impact
    text = reproduction.format_table(table)
    assert f"| {v} |" in text and f"| {dv} | {dv_late} |" in text


def test_rate_study_stops_where_the_table_stops_changing(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """The continuous-time limit: doubling the rate until the errors change ≤ tol."""
    def fake(configs, rate):  # type: ignore[no-untyped-def]
        err = 0.005 + 1.0 / rate  # converges as 1/rate
        return [reproduction.VariantResult("repetitive", "vertical (g = 9.81)", err, err, 20,
                                           0, 0.0, 0.9, 2.0, 5.0, control_rate=rate)]

    monkeypatch.setattr(reproduction, "paper_table", fake)
    tables, limit = reproduction.rate_study([1000, 2000], tol=1e-4, max_rate=1e6)
    # from 2000 Hz: 1/r − 1/(2r) = 1/(2r) is 2.5e-4, 1.25e-4, then 6.25e-5 ≤ 1e-4 at 16 kHz
    assert sorted(tables) == [1000.0, 2000.0, 4000.0, 8000.0, 16000.0]
    assert limit == 16000.0
    tables, limit = reproduction.rate_study([1000], tol=1e-9, max_rate=4000)
    assert limit is None and sorted(tables) == [1000.0, 2000.0, 4000.0]
    text = reproduction.format_rate_study(*reproduction.rate_study([1000], tol=1e-3))
    assert "2000 Hz (continuous limit)" in text and "| 1000 Hz |" in text


def test_10khz_row_reaches_the_target() -> None:
    """The README: at 10 kHz the vertical paper run: max |Δq| on [15, 20] s = 0.0048 ≤ 0.005 rad."""
    row = reproduction.run_variant(reproduction.PAPER_CONFIG, "[0, -9.81, 0]", 10000.0)
    assert row.control_rate == 10000.0
    assert row.error_after_15s <= 0.005
    assert f"{row.error_after_15s:.4f}" == "0.0048"
    assert f"{row.error_after_8s:.4f}" == "0.0174"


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
