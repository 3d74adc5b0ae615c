"""The same controller on both plants: impactpb's rigid impacts and MuJoCo's soft contact.

For the paper config and two shipped arms (Panda on a sphere, UR5 on a table), each run
with its own controller (repetitive), reference and gains, on the native plant and on
MuJoCo for contact times 0.5, 2 and 5 ms, all at the same step (``--substeps`` per 1 ms
tick): impacts, the effective restitution per impact (median, and its range), max |Δq| over
the last 5 s and per cycle, the mean cycle time, and the cost in µs per step of each plant
in the same process. Writes the table (markdown) and a figure overlaying max |Δq| per cycle.

Usage: ``python benchmarks/mujoco_study.py [--duration 20] [--substeps 8] [--out DIR]
[--configs panda_strike_sphere ...] [--set controller.filter=none ...]`` (``--set``: config
overrides applied to every config run).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path
from typing import Any

import numpy as np

import impactpb as ipb
from impactpb.mujoco_engine import simulate_mujoco

CONFIGS = ("paper_2link", "panda_strike_sphere", "ur5_hammer_table")
CONTACT_TIMES = (5e-4, 2e-3, 5e-3)


def per_cycle_error(traj: Any) -> np.ndarray:
    """max_j |q_j − q_d,j| over each cycle between consecutive impacts [rad]."""
    t = np.asarray(traj.t)
    dq = np.abs(np.asarray(traj.q) - np.asarray(traj.q_d)).max(axis=1)
    edges = [0.0, *np.asarray(traj.impact_t).tolist(), float(t[-1])]
    return np.array([dq[(t >= a) & (t < b)].max() for a, b in zip(edges[:-1], edges[1:])
                     if np.any((t >= a) & (t < b))])


def row(name: str, engine: str, contact: float | None, traj: Any, wall: float) -> dict[str, Any]:
    """One line of the table."""
    t = np.asarray(traj.t)
    dq = np.abs(np.asarray(traj.q) - np.asarray(traj.q_d))[t >= t[-1] - 5.0].max()
    e = np.asarray(traj.impact_speed_post) / np.asarray(traj.impact_speed_pre)
    cycles = np.asarray(traj.cycle_times)[1:]
    return {
        "config": name, "engine": engine, "contact_ms": None if contact is None else contact * 1e3,
        "impacts": int(traj.n_impacts), "e_median": float(np.median(e)) if e.size else None,
        "e_range": (float(e.min()), float(e.max())) if e.size else None,
        "max_dq_last_5s": float(dq),
        "mean_cycle": float(cycles.mean()) if cycles.size else None,
        "us_per_step": wall / traj.meta["steps"] * 1e6, "per_cycle": per_cycle_error(traj),
    }


def study(duration: float, substeps: int, configs: tuple[str, ...] = CONFIGS,
          overrides: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    """Every config (with ``overrides``) on both plants; returns the rows."""
    rows = []
    for name in configs:
        built = ipb.load_experiment(name, list(overrides)).build()
        settings = dataclasses.replace(built.settings, duration=duration, substeps=substeps)
        args = (built.plant, built.controller, built.reference, built.initial, settings)
        start = time.perf_counter()
        traj = ipb.sim.simulate(*args)
        rows.append(row(name, "impactpb", None, traj, time.perf_counter() - start))
        for contact in CONTACT_TIMES:
            start = time.perf_counter()
            traj = simulate_mujoco(*args, contact_time=contact)
            rows.append(row(name, "mujoco", contact, traj, time.perf_counter() - start))
            print(f"{name} mujoco {contact * 1e3:g} ms done", flush=True)
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    """The markdown table."""
    lines = ["| config | plant | contact [ms] | impacts | e (median, range) | "
             "max \\|Δq\\| last 5 s [rad] | mean T_i [s] | µs / step |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        e = "—" if r["e_median"] is None else (
            f"{r['e_median']:.3f} ({r['e_range'][0]:.3f}–{r['e_range'][1]:.3f})")
        contact = "rigid" if r["contact_ms"] is None else f"{r['contact_ms']:g}"
        cycle = "—" if r["mean_cycle"] is None else f"{r['mean_cycle']:.4f}"
        lines.append(f"| {r['config']} | {r['engine']} | {contact} | {r['impacts']} | {e} | "
                     f"{r['max_dq_last_5s']:.4f} | {cycle} | {r['us_per_step']:.1f} |")
    return "\n".join(lines)


def figure(rows: list[dict[str, Any]], path: Path) -> None:
    """max |Δq| per cycle, both plants, one panel per config."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(r["config"] for r in rows))
    fig, axes = plt.subplots(1, len(names), figsize=(5 * len(names), 3.6), squeeze=False)
    for ax, name in zip(axes[0], names):
        for r in (r for r in rows if r["config"] == name):
            label = "impactpb (rigid)" if r["contact_ms"] is None else (
                f"MuJoCo {r['contact_ms']:g} ms")
            ax.semilogy(np.arange(1, r["per_cycle"].size + 1), r["per_cycle"], marker=".",
                        label=label)
        ax.set(title=name, xlabel="cycle i", ylabel="max |Δq| over the cycle [rad]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    """Run the study, print the table, write the figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--substeps", type=int, default=8)
    parser.add_argument("--out", type=Path, default=Path("docs"))
    parser.add_argument("--configs", nargs="+", default=list(CONFIGS))
    parser.add_argument("--set", action="append", default=[], dest="overrides",
                        metavar="KEY=VALUE")
    args = parser.parse_args()
    rows = study(args.duration, args.substeps, tuple(args.configs), tuple(args.overrides))
    print(table(rows))
    args.out.mkdir(parents=True, exist_ok=True)
    figure(rows, args.out / "mujoco_study.png")
    print(f"figure: {args.out / 'mujoco_study.png'}")


if __name__ == "__main__":
    main()
