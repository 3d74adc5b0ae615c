"""Long-run stability of the repetitive controller (32)-(33) (issue 13).

Runs every shipped config that uses the repetitive controller for an hour of simulated time
at its own control rate, once with the literal sampled law (33) (``controller.update:
literal``, ``filter: none``) and once as shipped (the default ``update: causal``, plus the
config's own filter), and prints a Markdown table::

    config | rate | law | end [s] | max|Δq| [15, 20] s | last 100 s | ratio | status

``status`` is ``ok`` when the run reached its end and max |Δq| over the last 100 s is at most
twice its value over [15, 20] s; otherwise ``diverged at T s`` or ``grew``. It also writes
``long_run_stability.png`` next to this file (or ``--figure``):

(a) the per-cycle gain of the learning update at each frequency, ``ρ(I − β L(z) P(z))``
    with ``P`` the sampled (zero-order hold) PD loop linearised at the impact posture
    ``M(q_r(0))`` and ``L(z) = α + Δ`` on ``(Δq, Δq̇)``, literal (``z⁰``: the error of the
    same tick) and causal (``z¹``: the error of the next tick); above 1 a mode grows;
(b) the amplitude spectrum of the learned feedforward ``u_i`` over the phase grid
    (``[0, Td]``, the lightest joint) of ``paper_2link`` under the literal law at several
    cycles: the 60-400 Hz band grows ~2 % per cycle, as (a) predicts;
(c) max |Δq| per 20 s window over the run, every run;
(d) the high-frequency part of the learned feedforward per cycle: the largest amplitude
    ``|U(f)|`` over the phase grid ``[0, Td]`` at ``f ≥ 100 Hz`` (panel (b)'s band).

and the numbers (without the spectra of (b)) to ``long_run_stability.json``.

Usage::

    python benchmarks/long_run_stability.py                    # 1 h each (about 40 min)
    python benchmarks/long_run_stability.py --duration 600 --configs paper_2link
    python benchmarks/long_run_stability.py --laws shipped     # the shipped setting only

The trajectory is logged every millisecond (``sim.log_every`` = control rate / 1 kHz), so
the maxima are over 1 kHz samples of every run. The machine's 2 cores are shared: the runs
go one after the other.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import impactpb as ipb
from impactpb.errors import SimulationError
from impactpb.shipped import shipped_configs

FloatArray = NDArray[np.float64]

HERE = Path(__file__).resolve().parent
LITERAL = ["controller.update=literal", "controller.filter=none", "controller.leakage=0"]
LAWS = {"literal": LITERAL, "shipped": []}
#: Cycles at which the feedforward of the figure's panel (b) is kept.
SPECTRUM_CYCLES = (20, 100, 200, 300, 400)
#: Window of panel (c) [s].
WINDOW = 20.0
#: Lower edge of the band of panel (d) [Hz] (the literal law's growing band is 60 Hz-Nyquist).
HIGH = 100.0


def repetitive_configs() -> list[str]:
    """The shipped configs whose controller is the repetitive one, sorted."""
    return [name for name in shipped_configs()
            if ipb.load_experiment(name).config.controller.type == "repetitive"]


def window_max(t: FloatArray, err: FloatArray, lo: float, hi: float) -> float:
    """max |Δq| over the log rows with lo ≤ t ≤ hi (NaN without one)."""
    m = (t >= lo) & (t <= hi)
    return float(np.max(err[m])) if np.any(m) else float("nan")


def high_band(u: FloatArray, dt: float) -> float:
    """Largest amplitude ``|U(f)|`` [N·m] of ``u`` (K, n) over the phase grid at f ≥ HIGH Hz."""
    spec = np.abs(np.fft.rfft(u - u.mean(axis=0), axis=0)) / u.shape[0]
    f = np.fft.rfftfreq(u.shape[0], dt)
    return float(np.max(spec[f >= HIGH]))


def run(name: str, law: str, duration: float) -> dict[str, Any]:
    """One long run; returns the table row, the windows of panel (c) and of panel (d)."""
    exp = ipb.load_experiment(name)
    rate = exp.config.sim.control_rate
    every = max(1, round(rate / 1000.0))
    exp = exp.with_overrides([f"sim.duration={duration}", f"sim.log_every={every}",
                              *LAWS[law]])
    built = exp.build()
    ctrl = built.controller
    assert isinstance(ctrl, ipb.RepetitiveController)
    bins = round(exp.config.reference.period / ctrl.dt)
    alt: list[float] = []
    spectra: dict[int, list[float]] = {}
    commit = ctrl.end_cycle

    def end_cycle(robots: Any, cycle_time: Any) -> None:
        commit(robots, cycle_time)
        u = ctrl.memory[0, :bins]
        alt.append(high_band(u, ctrl.dt))
        if len(alt) in SPECTRUM_CYCLES:
            spectra[len(alt)] = u.tolist()

    ctrl.end_cycle = end_cycle  # type: ignore[method-assign]
    wall = time.perf_counter()
    failure = None
    try:
        traj = built.run()
    except SimulationError as err:
        traj, failure = err.trajectory, float(err.time)
    wall = time.perf_counter() - wall
    t = np.asarray(traj.t)
    err = np.max(np.abs(np.asarray(traj.q) - np.asarray(traj.q_d)), axis=1)
    ok = np.isfinite(err)
    t, err = t[ok], err[ok]
    end = float(t[-1])
    early = window_max(t, err, 15.0, 20.0)
    last = window_max(t, err, end - 100.0, end)
    ratio = last / early
    if failure is not None:
        status = f"diverged at {failure:.0f} s"
    elif ratio <= 2.0:
        status = "ok"
    else:
        status = "grew"
    edges = np.arange(0.0, end + WINDOW, WINDOW)
    windows = [window_max(t, err, a, a + WINDOW) for a in edges[:-1]]
    return {
        "config": name, "law": law, "rate": rate, "end": end, "early": early, "last": last,
        "ratio": ratio, "status": status, "wall": wall, "impacts": int(len(traj.impact_t)),
        "windows": windows, "high_band": alt, "spectra": spectra,
        "dt": ctrl.dt, "controller": repr(ctrl),
    }


# ------------------------------------------------------------------ the linear model, (a)


def _expm(a: FloatArray) -> FloatArray:
    """Matrix exponential (scaling and squaring, Taylor order 16; small matrices)."""
    norm = float(np.max(np.sum(np.abs(a), axis=1)))
    s = max(0, math.ceil(math.log2(norm)) + 1) if norm > 0.5 else 0
    x = a / 2.0**s
    out = np.eye(a.shape[0])
    term = np.eye(a.shape[0])
    for k in range(1, 17):
        term = term @ x / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def loop_gain(name: str, freqs: FloatArray, lead: int) -> FloatArray:
    """Per-cycle gain ``ρ(I − β z^lead C (zI − A)⁻¹ B)`` of the learning update at ``freqs``.

    ``A, B``: the PD loop of the config sampled with a zero-order hold, linearised at the
    impact posture (``M(q_r(0))``, joint damping D, no Coriolis or gravity terms);
    ``C = [α I, I]`` maps ``(Δq, Δq̇)`` to the learning signal.
    """
    exp = ipb.load_experiment(name)
    built = exp.build()
    c = exp.config.controller
    dt = 1.0 / exp.config.sim.control_rate
    n = built.n
    q0 = np.asarray(built.reference.evaluate(np.array([0.0]))[0])[0]
    minv = np.linalg.inv(built.robot.mass_matrix(q0))
    zero, eye = np.zeros((n, n)), np.eye(n)
    a = np.block([[zero, eye], [zero, -minv @ np.diag(built.robot.damping)]])
    aug = np.zeros((3 * n, 3 * n))
    aug[: 2 * n, : 2 * n] = a
    aug[n: 2 * n, 2 * n:] = minv
    e = _expm(aug * dt)
    ad, bd = e[: 2 * n, : 2 * n], e[: 2 * n, 2 * n:]
    acl = ad - bd @ np.hstack([np.diag(c.kp), np.diag(c.kv)])
    cm = np.hstack([c.alpha * eye, eye])
    out = np.empty(len(freqs))
    for i, f in enumerate(freqs):
        z = np.exp(2j * np.pi * f * dt)
        m = eye - c.beta * z**lead * cm @ np.linalg.solve(z * np.eye(2 * n) - acl, bd)
        out[i] = np.max(np.abs(np.linalg.eigvals(m)))
    return out


# ---------------------------------------------------------------------------- output


def table(rows: list[dict[str, Any]]) -> str:
    """The Markdown table of the runs."""
    lines = ["| config | rate [Hz] | law | end [s] | max abs dq [15, 20] s [rad] | "
             "last 100 s [rad] | ratio | status |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['config']} | {r['rate']:g} | {r['law']} | {r['end']:.0f} | "
                     f"{r['early']:.2e} | {r['last']:.2e} | {r['ratio']:.3g} | {r['status']} |")
    return "\n".join(lines)


def figure(rows: list[dict[str, Any]], names: list[str], path: Path) -> None:
    """The four panels of the module docstring."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 2, figsize=(13, 9))
    colors = {name: f"C{i}" for i, name in enumerate(names)}
    a = ax[0, 0]
    for name in names:
        nyq = ipb.load_experiment(name).config.sim.control_rate / 2.0
        f = np.geomspace(0.3, nyq, 600)
        for lead, style in ((0, "-"), (1, "--")):
            a.plot(f, loop_gain(name, f, lead) - 1.0, style, color=colors[name],
                   label=f"{name}, {'literal' if lead == 0 else 'causal'}")
    a.axhline(0.0, color="k", lw=0.8)
    a.set_xscale("log")
    a.set_yscale("symlog", linthresh=1e-3)
    a.set_xlabel("frequency over the phase grid [Hz]")
    a.set_ylabel("per-cycle gain − 1 (linear model)")
    a.set_title("(a) learning update: > 0 grows")
    a.legend(fontsize=7)
    a = ax[0, 1]
    lit = next((r for r in rows if r["config"] == "paper_2link" and r["law"] == "literal"), None)
    if lit is not None:
        for k, u in sorted(lit["spectra"].items(), key=lambda kv: int(kv[0])):
            u_a = np.asarray(u)
            spec = np.abs(np.fft.rfft(u_a - u_a.mean(0), axis=0)) / u_a.shape[0]
            freq = np.fft.rfftfreq(u_a.shape[0], lit["dt"])
            a.loglog(freq[1:], spec[1:, 1], lw=0.8, label=f"cycle {k}")
        a.legend(fontsize=8)
    a.set_xlabel("frequency over the phase grid [Hz]")
    a.set_ylabel("|U(f)|, joint 2 [N·m]")
    a.set_title("(b) paper_2link, literal law: learned feedforward")
    a = ax[1, 0]
    for r in rows:
        w = np.asarray(r["windows"])
        a.semilogy(WINDOW * (np.arange(len(w)) + 1), w, "-" if r["law"] == "shipped" else ":",
                   color=colors[r["config"]], label=f"{r['config']}, {r['law']}")
    a.set_xlabel("t [s]")
    a.set_ylabel(f"max |Δq| per {WINDOW:g} s [rad]")
    a.set_title("(c) tracking error")
    a.legend(fontsize=7)
    a = ax[1, 1]
    for r in rows:
        a.semilogy(r["high_band"], "-" if r["law"] == "shipped" else ":",
                   color=colors[r["config"]], label=f"{r['config']}, {r['law']}")
    a.set_xlabel("cycle")
    a.set_ylabel(f"max |U(f)|, f ≥ {HIGH:g} Hz [N·m]")
    a.set_title("(d) high-frequency part of the learned feedforward")
    a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run, print the table, write the figure and the JSON."""
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--duration", type=float, default=3600.0, help="simulated time [s]")
    p.add_argument("--configs", nargs="*", help="config names (default: every shipped "
                                               "repetitive config)")
    p.add_argument("--laws", nargs="*", default=list(LAWS), choices=list(LAWS))
    p.add_argument("--figure", type=Path, default=HERE / "long_run_stability.png")
    p.add_argument("--json", type=Path, default=HERE / "long_run_stability.json")
    args = p.parse_args(argv)
    names = args.configs or repetitive_configs()
    rows = []
    for name in names:
        for law in args.laws:
            r = run(name, law, args.duration)
            print(f"{name}, {law}: {r['status']}, {r['early']:.2e} -> {r['last']:.2e} rad "
                  f"({r['wall']:.0f} s wall)", file=sys.stderr, flush=True)
            rows.append(r)
    print(table(rows))
    figure(rows, names, args.figure)
    kept = [{k: v for k, v in r.items() if k != "spectra"} for r in rows]  # figure only
    for r in kept:
        r["windows"] = [float(f"{x:.4g}") for x in r["windows"]]
        r["high_band"] = [float(f"{x:.4g}") for x in r["high_band"][::10]]  # every 10th
    args.json.write_text(json.dumps({"duration": args.duration, "runs": kept}) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
