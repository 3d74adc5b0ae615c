"""The stability quantities of the paper run, as the README states them, recomputed.

The README's "Stability quantities" section gives the per-cycle table of the paper run
(first 6 and last 3 cycles), the number of cycle starts at which V(t_si⁺) (21) and V2 (34)
rise, and how the integrals of (34) are evaluated on the log. Each number is recomputed
here from a run and compared at the precision printed; the rows are read from README.md
itself (a missing section fails).

Paper config, repetitive controller, vertical and horizontal: V2 with both integrals falls
at every cycle start, every cycle, no lag (default ``update: causal``), at 1 and 2 kHz and,
over 60 s, at 1, 2 and 5 kHz. The paper's gains violate (35) on joint 2, so (35)-(38) do
not guarantee it: it is measured. The integrals are evaluated by the second-order rule of
``impactpb.analysis.lyapunov2``; the first-order rule it replaced (the first tick's value
held back to phase 0, whole-dt grid weights) shows one rise, at t_s17 (horizontal, 1 kHz),
and a quadratic end rule changes no sign over 20 s. Both alternatives are applied here by
replacing the module's end rule and weights, so the README's comparison is recomputed.
"""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from impactpb import analysis, reproduction
from impactpb.analysis import lyapunov2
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
def _run(gravity: str, rate: float = 1000.0, duration: float = 20.0,
         update: str = "causal") -> tuple[Any, Any]:
    """The built paper experiment (repetitive) in one plane at one rate, and its run."""
    exp = load_experiment(reproduction.PAPER_CONFIG,
                          overrides=[f"robot.gravity={gravity}", f"sim.control_rate={rate:g}",
                                     f"sim.duration={duration:g}",
                                     f"controller.update={update}"])
    built = exp.build()
    return built, built.run()


def _cycle_table(gravity: str, rate: float, duration: float,
                 update: str = "causal") -> analysis.CycleTable:
    built, traj = _run(gravity, rate, duration, update)
    c = built.controller
    return analysis.cycle_table(built.robot, traj, built.reference, c.kp.matrix,
                                c.kv.matrix, c.alpha, c.learning_gain.matrix)


@cache
def _table(gravity: str, rate: float = 1000.0, duration: float = 20.0,
           update: str = "causal") -> analysis.CycleTable:
    return _cycle_table(gravity, rate, duration, update)


def _held_values(phase: np.ndarray, u: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """The former end rule: the end ticks' values held beyond them."""
    return np.stack([np.interp(grid, phase, u[:, j]) for j in range(u.shape[1])], axis=1)


def _whole_cells(grid: np.ndarray, end: float) -> np.ndarray:
    """The former weights: dt at every grid point of [0, end]."""
    return np.where(grid <= end + 1e-12, grid[1] - grid[0], 0.0)


def _quadratic_values(phase: np.ndarray, u: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """A third-order end rule: quadratic extrapolation from the three end ticks."""
    out = _held_values(phase, u, grid)
    if len(phase) < 3:
        return out
    for ticks, side in (([0, 1, 2], grid < phase[0]), ([-1, -2, -3], grid > phase[-1])):
        x, g = phase[ticks], grid[side]
        out[side] = 0.0
        for a in range(3):  # Lagrange basis of tick a
            b, c = (m for m in range(3) if m != a)
            basis = (g - x[b]) * (g - x[c]) / ((x[a] - x[b]) * (x[a] - x[c]))
            out[side] += basis[:, None] * u[ticks[a]]
    return out


def _v2_changes(table: analysis.CycleTable) -> np.ndarray:
    """V2 at each cycle start minus V2 at the one before [J]."""
    return np.diff(_v2_at_cycle_starts(table))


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
    assert _agrees(table.v2_initial, "39.93")


@pytest.mark.parametrize("run", ["vertical, 1 kHz", "horizontal, 1 kHz", "vertical, 2 kHz",
                                 "horizontal, 2 kHz"])
def test_rises_of_v_and_v2_as_the_readme_counts(run: str) -> None:
    plane, rate = run.split(", ")
    table = _table(VERTICAL if plane == "vertical" else HORIZONTAL,
                   1000.0 * float(rate.split()[0]))
    assert (table.v_rises, table.v_compared, table.v2_rises, table.v2_compared) == \
        _readme_counts()[run]


def test_v2_decrease_per_cycle_at_1khz() -> None:
    """The README: at 1 kHz V2 falls by at least 0.011 J (vertical) and 0.017 J
    (horizontal) per cycle."""
    assert _agrees(-_v2_changes(_table(VERTICAL)).max(), "0.011")
    assert _agrees(-_v2_changes(_table(HORIZONTAL)).max(), "0.017")


def test_the_first_order_rule_shows_one_rise_horizontal_1khz(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The README: under the first-order rule V2(t_s17⁺) = 1.6304 J after V2(t_s16⁺) =
    1.6295 J (+0.00094 J), the only rise; the vertical run keeps none."""
    monkeypatch.setattr(lyapunov2, "_grid_values", _held_values)
    monkeypatch.setattr(lyapunov2, "_trapezoid_weights", _whole_cells)
    v2 = _v2_at_cycle_starts(_cycle_table(HORIZONTAL, 1000.0, 20.0))
    up = np.flatnonzero(np.diff(v2) >= 0) + 1
    assert up.tolist() == [17]
    assert _agrees(v2[17], "1.6304") and _agrees(v2[16], "1.6295")
    assert _agrees(v2[17] - v2[16], "0.00094")
    assert np.all(_v2_changes(_cycle_table(VERTICAL, 1000.0, 20.0)) < 0.0)


@pytest.mark.parametrize(("gravity", "printed"), [(VERTICAL, "0.0037"), (HORIZONTAL, "0.0081")])
def test_a_quadratic_end_rule_changes_no_sign_at_1khz(
    monkeypatch: pytest.MonkeyPatch, gravity: str, printed: str
) -> None:
    """The README: a quadratic end rule changes V2's decrease per cycle by at most 0.0037 J
    (vertical) and 0.0081 J (horizontal) at 1 kHz, and changes no sign."""
    linear = _v2_changes(_table(gravity))
    monkeypatch.setattr(lyapunov2, "_grid_values", _quadratic_values)
    quadratic = _v2_changes(_cycle_table(gravity, 1000.0, 20.0))
    assert np.all(quadratic < 0.0) and np.all(linear < 0.0)
    assert _agrees(float(np.max(np.abs(quadratic - linear))), printed)


def test_the_first_order_rise_sits_in_the_first_millisecond_of_cycle_18() -> None:
    """The README: cycle 18's first tick came 0.13 ms after its impact (0.80-0.95 ms in the
    three cycles before), and under the first-order rule the grid point s = 0 adds +0.0094 J
    to the applied integral of (34) while the rest of the cycle removes 0.0089 J; the
    feedforward of joint 2 falls 3.0 N·m per ms after the impact of cycle 17 (recomputed
    here from the log: the feedforward u = τ + Kv Δq̇ + Kp Δq at the ticks, linearly
    interpolated onto the grid k·dt and held beyond the end ticks, ½ Δuᵀ β⁻¹ Δu · dt per
    grid point)."""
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
    rows = np.flatnonzero((t > starts[16]) & (t <= starts[17]))[:2]  # cycle 17's first ticks
    assert _agrees(float(np.diff(u[rows, 1])[0] / np.diff(t[rows])[0]) / 1000, "3.0")


RUNS_60_S = [(g, r) for r in (1000.0, 2000.0, 5000.0) for g in (VERTICAL, HORIZONTAL)]


@pytest.mark.parametrize(("gravity", "rate"), RUNS_60_S)
def test_v2_over_60_s_as_the_readme_says(gravity: str, rate: float) -> None:
    """The README: over 60 s V2 falls at every one of the 59 (vertical) and 58 (horizontal)
    cycle starts at 1, 2 and 5 kHz."""
    table = _table(gravity, rate, 60.0)
    v2 = _v2_at_cycle_starts(table)
    assert table.v2_compared == (59 if gravity == VERTICAL else 58) == v2.size - 1
    assert (np.flatnonzero(np.diff(v2) >= 0.0) + 1).tolist() == []
    assert table.v2_rises == 0


def test_late_in_60_s_the_decrease_meets_the_end_rule_uncertainty(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The README: late in the 60 s runs V2's decrease per cycle is down to 0.0007-0.0027 J,
    and the quadratic end rule finds one rise, +0.00006 J at cycle start 45 of the vertical
    2 kHz run."""
    least = [float(-_v2_changes(_table(g, r, 60.0)).max()) for g, r in RUNS_60_S]
    assert _agrees(min(least), "0.0007") and _agrees(max(least), "0.0027")
    monkeypatch.setattr(lyapunov2, "_grid_values", _quadratic_values)
    change = _v2_changes(_cycle_table(VERTICAL, 2000.0, 60.0))
    assert (np.flatnonzero(change >= 0.0) + 1).tolist() == [45]
    assert _agrees(float(change[44]), "0.00006")


@pytest.mark.slow
def test_v2_over_200_and_600_s_as_the_readme_says() -> None:
    """The README: over 200 s V2 falls at every cycle start in both planes; over 600 s it
    rises at 163 of 598 cycle starts (vertical, at most 3.6e-05 J, from cycle start 252 on)
    and once (horizontal, 0.0043 J at cycle start 538, where an impact falls on a tick and
    max |Δq| jumps from 2.0e-5 to 3.9e-4 rad), while max |Δq| falls to 8.1e-6 / 3.2e-5 rad."""
    for gravity in (VERTICAL, HORIZONTAL):
        table = _cycle_table(gravity, 1000.0, 200.0)
        assert (table.v2_rises, table.v2_compared) == (0, 198)
    vertical, horizontal = (_cycle_table(g, 1000.0, 600.0) for g in (VERTICAL, HORIZONTAL))
    up = _v2_changes(vertical)
    assert (vertical.v2_rises, vertical.v2_compared) == (163, 598)
    assert int(np.flatnonzero(up >= 0.0)[0]) + 1 == 252 and _agrees(up.max(), "3.6e-05")
    assert _agrees(vertical.rows[-1].max_abs_dq, "8.1e-06")
    assert _agrees(_v2_at_cycle_starts(vertical)[-1], "10.95")
    up = _v2_changes(horizontal)
    assert (horizontal.v2_rises, horizontal.v2_compared) == (1, 598)
    assert (np.flatnonzero(up >= 0.0) + 1).tolist() == [538] and _agrees(up.max(), "0.0043")
    before, after = horizontal.rows[537], horizontal.rows[538]  # cycles 538 and 539
    assert _agrees(before.max_abs_dq, "2.0e-05") and _agrees(after.max_abs_dq, "3.9e-04")
    assert _agrees(1000 * after.feedforward_peak_phase, "0.0000")
    assert _agrees(before.feedforward_peak, "1.95") and _agrees(after.feedforward_peak, "2.99")
    assert _agrees(horizontal.rows[-1].max_abs_dq, "3.2e-05")


@pytest.mark.parametrize(("gravity", "count"), [(VERTICAL, "3 of 19"), (HORIZONTAL, "6 of 18")])
def test_the_literal_law_v2_rises(gravity: str, count: str) -> None:
    """The README: with the literal law (33) V2 rises at 3 of 19 (vertical) and 6 of 18
    (horizontal) cycle starts at 1 kHz, by up to 0.097 J (the larger of the two runs)."""
    table = _table(gravity, 1000.0, 20.0, "literal")
    assert f"{table.v2_rises} of {table.v2_compared}" == count
    if gravity == VERTICAL:
        top = max(float(_v2_changes(_table(g, 1000.0, 20.0, "literal")).max())
                  for g in (VERTICAL, HORIZONTAL))
        assert _agrees(top, "0.097")


def _v2_at_cycle_starts(table: analysis.CycleTable) -> np.ndarray:
    values = [table.v2_initial] + [r.v2_post for r in table.rows]
    return np.array([v for v in values if v is not None], dtype=float)


@pytest.mark.parametrize(("gravity", "rate"), [
    pytest.param(VERTICAL, 1000.0, id="vertical-1kHz"),
    pytest.param(HORIZONTAL, 1000.0, id="horizontal-1kHz"),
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
