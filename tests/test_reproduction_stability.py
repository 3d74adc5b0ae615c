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
guarantee the decrease). That rise sits in the first grid cell of cycle 18, whose first tick
came 0.13 ms after its impact; over 60 s it stays the only one, and V2 falls at every cycle
start at 2 and 5 kHz in both planes.
"""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path
from typing import Any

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
def _run(gravity: str, rate: float = 1000.0, duration: float = 20.0) -> tuple[Any, Any]:
    """The built paper experiment (repetitive) in one plane at one rate, and its run."""
    exp = load_experiment(reproduction.PAPER_CONFIG,
                          overrides=[f"robot.gravity={gravity}", f"sim.control_rate={rate:g}",
                                     f"sim.duration={duration:g}"])
    built = exp.build()
    return built, built.run()


@cache
def _table(gravity: str, rate: float = 1000.0, duration: float = 20.0) -> analysis.CycleTable:
    built, traj = _run(gravity, rate, duration)
    c = built.controller
    return analysis.cycle_table(built.robot, traj, built.reference, c.kp.matrix,
                                c.kv.matrix, c.alpha, c.learning_gain.matrix)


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


def test_the_rise_of_v2_sits_in_the_first_millisecond_of_cycle_18() -> None:
    """The README: cycle 18's first tick came 0.13 ms after its impact (0.80-0.95 ms in the
    three cycles before), and the grid point s = 0 adds +0.0094 J to the applied integral
    of (34) while the rest of the cycle removes 0.0089 J (recomputed here from the log:
    the feedforward u = τ + Kv Δq̇ + Kp Δq at the ticks, linearly interpolated onto the
    grid k·dt, ½ Δuᵀ β⁻¹ Δu · dt per grid point)."""
    built, traj = _run(HORIZONTAL)
    c, robot, ref = built.controller, built.robot, built.reference
    ticks = np.asarray(traj.kind) == 0
    t = np.asarray(traj.t)[ticks]
    dq, ddq = traj.q - traj.q_d, traj.v - traj.v_d
    u = (traj.tau + ddq @ np.asarray(c.kv.matrix).T + dq @ np.asarray(c.kp.matrix).T)[ticks]
    starts = np.concatenate([[0.0], traj.impact_t])
    dt = 1e-3
    grid = np.arange(round((ref.period + ref.overrun) / dt) + 1) * dt
    u_d = robot.inverse_dynamics(*ref.evaluate(grid))
    w = np.linalg.inv(np.asarray(c.learning_gain.matrix))

    def cycle(i: int) -> tuple[float, np.ndarray]:  # cycle i (1-based): first tick phase, cells
        rows = (t > starts[i - 1]) & (t <= starts[i])
        phase = t[rows] - starts[i - 1]
        ui = np.stack([np.interp(grid, phase, u[rows, j]) for j in range(u.shape[1])], axis=1)
        du = ui - u_d
        cells = 0.5 * np.einsum("gi,ij,gj->g", du, w, du) * dt
        return float(phase[0]), np.where(grid <= starts[i] - starts[i - 1], cells, 0.0)

    first = {i: cycle(i) for i in (15, 16, 17, 18)}
    assert _agrees(1000 * first[18][0], "0.13")
    before = [1000 * first[i][0] for i in (15, 16, 17)]
    assert _agrees(min(before), "0.80") and _agrees(max(before), "0.95")
    change = first[18][1] - first[17][1]
    assert _agrees(change[0], "0.0094") and _agrees(change[1:].sum(), "-0.0089")


@pytest.mark.parametrize(("gravity", "rate", "rises"), [
    pytest.param(VERTICAL, 1000.0, [], id="vertical-1kHz"),
    pytest.param(HORIZONTAL, 1000.0, [17], id="horizontal-1kHz"),
    pytest.param(VERTICAL, 2000.0, [], id="vertical-2kHz"),
    pytest.param(HORIZONTAL, 2000.0, [], id="horizontal-2kHz"),
    pytest.param(VERTICAL, 5000.0, [], id="vertical-5kHz"),
    pytest.param(HORIZONTAL, 5000.0, [], id="horizontal-5kHz"),
])
def test_v2_over_60_s_as_the_readme_says(gravity: str, rate: float, rises: list[int]) -> None:
    """The README: over 60 s V2 falls at every one of the 59 (vertical) and 58 (horizontal)
    cycle starts at 2 and 5 kHz, and at 1 kHz the rise at t_s17 (horizontal) stays the only
    one."""
    table = _table(gravity, rate, 60.0)
    v2 = _v2_at_cycle_starts(table)
    assert table.v2_compared == (59 if gravity == VERTICAL else 58) == v2.size - 1
    assert (np.flatnonzero(np.diff(v2) >= 0.0) + 1).tolist() == rises
    assert table.v2_rises == len(rises)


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
