"""The stability quantities of the paper run, as the README states them, recomputed.

The README's "Stability quantities" section gives the per-cycle table of the paper run
(first 6 and last 3 cycles), the number of cycle starts at which V(t_si⁺) (21) and V2 (34)
rise, and the one cycle start at which V2 rises (horizontal plane, 1 kHz). Each number is
recomputed here from a run and compared at the precision printed; the rows are read from
README.md itself (a missing section fails).

Paper config, repetitive controller, vertical and horizontal: V2 with both integrals falls
at every cycle start, every cycle, no lag. Measured with the default ``update: causal``: it
holds at 2 kHz in both planes and at 1 kHz in the vertical plane; at 1 kHz in the
horizontal plane V2(t_s17⁺) = 1.6304 J after V2(t_s16⁺) = 1.6295 J (+0.00094 J), which
the strict xfail records (the paper's gains violate (35) on joint 2, so (35)-(38) do not
guarantee the decrease).
"""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from impactpb import analysis, reproduction
from impactpb.config import load_experiment

ROOT = Path(__file__).resolve().parents[1]
VERTICAL, HORIZONTAL = "[0, -9.81, 0]", "[0, 0, 0]"

def _section() -> str:
    text = (ROOT / "README.md").read_text()
    assert "### Stability quantities" in text, "the README has no 'Stability quantities'"
    return text.split("### Stability quantities", 1)[1].split("\n## ", 1)[0]


def _readme_rows() -> list[list[str]]:
    text = _section()
    rows = [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in text.splitlines() if re.match(r"\|\s*\d+\s*\|", line)]
    return [r for r in rows if len(r) == 9]


def _readme_counts() -> dict[str, tuple[int, int, int, int]]:
    text = _section()
    found = re.findall(r"\| (\w+), (\d) kHz \| (\d+) of (\d+) \| (\d+) of (\d+) \|", text)
    return {f"{p}, {k} kHz": (int(a), int(b), int(c), int(d)) for p, k, a, b, c, d in found}


def _agrees(value: float, printed: str) -> bool:
    """Whether ``value`` rounds to ``printed`` (half a unit of its last digit)."""
    mantissa, _, exponent = printed.partition("e")
    decimals = len(mantissa.partition(".")[2])
    unit = 10.0 ** (-decimals + (int(exponent) if exponent else 0))
    return abs(value - float(printed)) <= 0.5 * unit * (1 + 1e-9) + 1e-15


@cache
def _table(gravity: str, rate: float = 1000.0) -> analysis.CycleTable:
    exp = load_experiment(reproduction.PAPER_CONFIG,
                          overrides=[f"robot.gravity={gravity}", f"sim.control_rate={rate:g}"])
    built = exp.build()
    traj = built.run()
    c = built.controller
    return analysis.cycle_table(built.robot, traj, built.reference, c.kp.matrix,  # type: ignore[attr-defined]
                                c.kv.matrix, c.alpha, c.learning_gain.matrix)  # type: ignore[attr-defined]


def test_the_per_cycle_table_of_the_readme() -> None:
    table = _table(VERTICAL)
    rows = _readme_rows()
    assert len(rows) == 9 and len(table.rows) == 20
    for cells in rows:
        r = table.rows[int(cells[0]) - 1]
        for value, printed in zip((r.cycle_time, r.max_abs_dq, r.max_abs_dv, r.max_abs_dv_late,
                                   r.v_post), cells[1:6], strict=True):
            assert _agrees(value, printed), (r.index, value, printed)
        if cells[6] == "–":
            assert r.v2_post is None
        else:
            assert r.v2_post is not None and _agrees(r.v2_post, cells[6]), (r.index, r.v2_post)
        peak = cells[7].split()[0]
        assert _agrees(r.feedforward_peak, peak), (r.index, r.feedforward_peak, peak)
        if "ms" in cells[7]:
            ms = re.search(r"s = ([\d.]+) ms", cells[7])
            assert ms and _agrees(1000 * r.feedforward_peak_phase, ms.group(1))
        assert _agrees(r.desired_peak, cells[8])
    assert _agrees(table.v_initial, "20.97") and table.v2_initial is not None
    assert _agrees(table.v2_initial, "39.98")


@pytest.mark.parametrize("run", ["vertical, 1 kHz", "horizontal, 1 kHz", "vertical, 2 kHz",
                                 "horizontal, 2 kHz"])
def test_rises_of_v_and_v2_as_the_readme_counts(run: str) -> None:
    plane, rate = run.split(", ")
    table = _table(VERTICAL if plane == "vertical" else HORIZONTAL,
                   1000.0 * float(rate.split()[0]))
    assert (table.v_rises, table.v_compared, table.v2_rises, table.v2_compared) == \
        _readme_counts()[run]


def test_the_one_rise_of_v2_horizontal_1khz() -> None:
    """The README: V2(t_s17⁺) = 1.6304 J after V2(t_s16⁺) = 1.6295 J (+0.00094 J)."""
    v2 = np.array([_table(HORIZONTAL).v2_initial]
                  + [r.v2_post for r in _table(HORIZONTAL).rows], dtype=float)
    up = np.flatnonzero(np.diff(v2) > 0) + 1
    assert up.tolist() == [17]
    assert _agrees(v2[17], "1.6304") and _agrees(v2[16], "1.6295")
    assert _agrees(v2[17] - v2[16], "0.00094")


def _v2_at_cycle_starts(table: analysis.CycleTable) -> np.ndarray:
    values = [table.v2_initial] + [r.v2_post for r in table.rows]
    return np.array([v for v in values if v is not None], dtype=float)


@pytest.mark.parametrize(("gravity", "rate"), [
    pytest.param(VERTICAL, 1000.0, id="vertical-1kHz"),
    pytest.param(HORIZONTAL, 1000.0, id="horizontal-1kHz", marks=pytest.mark.xfail(
        strict=True, reason="measured: V2(t_s17+) = 1.6304 J > V2(t_s16+) = 1.6295 J")),
    pytest.param(VERTICAL, 2000.0, id="vertical-2kHz"),
    pytest.param(HORIZONTAL, 2000.0, id="horizontal-2kHz"),
])
def test_v2_falls_at_every_cycle_start(gravity: str, rate: float) -> None:
    """V2 (34), both integrals, falls from every cycle start to the next: no lag, no skip."""
    table = _table(gravity, rate)
    v2 = _v2_at_cycle_starts(table)
    assert v2.size == len(table.rows)  # V2(0) and every cycle start whose next cycle ended
    rises = np.flatnonzero(np.diff(v2) >= 0.0) + 1
    assert rises.tolist() == [], f"V2 rises at cycle starts {rises.tolist()}: {v2}"
    v = np.array([table.v_initial] + [r.v_post for r in table.rows])
    assert np.all(v2 >= v[: v2.size])  # the integrals are non-negative
