"""Issue 16's studies: the paper's arm when the plant is not the model, and the adaptive Φ̂.

Runs every config of ``configs/studies/`` (cases a–h) for the repetitive controller (32)-(33)
and the PD (20) (a ``*_pd`` config is PD-only, its repetitive twin repetitive-only), and
prints the studies table (max |Δq| per cycle, over the last 5 s, impacts, cycles outside
(19)); writes the numbers to ``OUT/results.json`` (also per case: the impact times, max |τ|
per cycle and over the last 5 s, the fraction of the last 5 s's ticks at a torque limit, the
learned feedforward's peak at the end, ê and the error of Φ̂ per cycle) and the figures
``FIGURES/study_convergence.png`` and ``FIGURES/study_adaptive_phi.png``. ``--duration``
runs every case longer than its config's 20 s.

    .venv/bin/python scripts/study_perturbations.py [--out runs/studies]
        [--figures docs/images] [--only c_adaptive_e02 ...] [--duration 600]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import impactpb as ipb  # noqa: E402
from impactpb.errors import SimulationError  # noqa: E402

STUDIES = ROOT / "configs" / "studies"
PD = "controller={type: pd, kv: [5.0, 2.0], kp: [25.0, 4.0]}"


def _per_cycle(traj: Any, signal: Any = None) -> list[float]:
    """Max over each cycle (between consecutive impacts, the last to the end) of ``signal``.

    ``signal`` ``(T,)``: max |Δq| [rad] over the joints when None (e.g. max |τ| [N·m]).
    """
    t = np.asarray(traj.t)
    if signal is None:
        signal = np.abs(np.asarray(traj.q) - np.asarray(traj.q_d)).max(axis=1)
    edges = [0.0, *[float(x) for x in traj.impact_t], float(t[-1])]
    out = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        m = (t >= lo) & (t <= hi)
        if hi - lo > 0.5 and m.any():  # whole cycles (bounces within a cycle merge into it)
            out.append(float(np.nanmax(signal[m])))
    return out


def _torques(built: Any, traj: Any) -> dict[str, Any]:
    """Torque figures of a run (max |τ|, saturation, the learned feedforward's peak).

    Max |τ| [N·m] per cycle and over the last 5 s per joint, the fraction of the last 5 s's
    control ticks at a plant torque limit, and the peak |u| [N·m] per joint of the repetitive
    controller's learned feedforward (33) at the end of the run.
    """
    t = np.asarray(traj.t)
    tau = np.abs(np.asarray(traj.tau))
    late = t >= t[-1] - 5.0
    out: dict[str, Any] = {
        "peak_tau": tau[late].max(axis=0).tolist(),
        "per_cycle_tau": _per_cycle(traj, tau.max(axis=1)),
    }
    pert = built.plant.perturbations
    if pert is not None and pert.torque_limit is not None:
        ticks = late & (np.asarray(traj.kind) == 0)
        at_limit = np.isclose(tau, pert.torque_limit, rtol=0.0, atol=1e-9).any(axis=1)
        out["saturated_last5"] = float(at_limit[ticks].mean())
    memory = getattr(built.controller, "memory", None)
    if memory is not None:
        out["feedforward_peak"] = np.abs(np.asarray(memory)).max(axis=(0, 1)).tolist()
    return out


def _estimates(built: Any, phi_exact: Any) -> dict[str, list[float]] | None:
    """ê and the relative Frobenius error of Φ̂ per cycle of an adaptive run."""
    history = getattr(built.reference, "phi_history", None)
    if history is None:
        return None
    phis = history[0]
    n = phis[0].shape[0]
    return {
        "e_hat": [float(n - 1 - np.trace(p)) for p in phis],
        "phi_error": [float(np.linalg.norm(p - phi_exact) / np.linalg.norm(phi_exact))
                      for p in phis],
    }


def run_case(path: Path, controller: str, phi_exact: Any,
             duration: float | None = None) -> dict[str, Any]:
    """One study run (``duration`` [s]: instead of the config's); a failure is reported."""
    sets = [PD] if controller == "pd" and "_pd" not in path.stem else []
    if duration is not None:
        sets.append(f"sim.duration={duration}")
    built: Any = ipb.load_experiment(path, sets).build()
    traj: Any
    row: dict[str, Any] = {"case": path.stem, "controller": controller, "status": "ok"}
    try:
        traj = built.run()
    except SimulationError as err:
        row["status"] = f"failed at t = {err.time:.3f} s: {err.cause}"
        traj = err.trajectory
        if traj is None:
            return row
    t = np.asarray(traj.t)
    dq = np.abs(np.asarray(traj.q) - np.asarray(traj.q_d)).max(axis=1)
    td, ts = built.reference.period, built.reference.overrun
    cycles = np.asarray(traj.cycle_times)
    row.update(
        last5=float(np.nanmax(dq[t >= t[-1] - 5.0])),
        impacts=len(traj.impact_t),
        outside19=int(np.sum(~((cycles > td - ts) & (cycles < td + ts)))),
        impact_t=[float(x) for x in traj.impact_t],
        per_cycle=_per_cycle(traj),
        **_torques(built, traj),
    )
    est = _estimates(built, phi_exact)
    if est is not None:
        row.update(est)
    return row


def _cases(only: list[str] | None) -> list[tuple[Path, str]]:
    runs = []
    for path in sorted(STUDIES.glob("*.yaml")):
        if only and path.stem not in only:
            continue
        pd_only = path.stem.endswith("_pd")
        rep_only = path.stem.startswith("f_") and not pd_only
        for ctrl in ("repetitive", "pd"):
            if (ctrl == "repetitive" and pd_only) or (ctrl == "pd" and rep_only):
                continue
            runs.append((path, ctrl))
    return runs


def table(rows: list[dict[str, Any]]) -> str:
    """The studies table (markdown), errors relative to case (a) of the same controller."""
    exact = {r["controller"]: r.get("last5") for r in rows if r["case"] == "a_exact"}
    lines = ["| case | controller | max abs dq, last 5 s [rad] | vs (a) | impacts | "
             "cycles outside (19) | status |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        last5 = r.get("last5")
        ref = exact.get(r["controller"])
        ratio = f"{last5 / ref:.2f}x" if last5 is not None and ref else "-"
        value = "-" if last5 is None else f"{last5:.4f}"
        lines.append(f"| `{r['case']}` | {r['controller']} | {value} | {ratio} | "
                     f"{r.get('impacts', '-')} | {r.get('outside19', '-')} | {r['status']} |")
    return "\n".join(lines)


def _figure_convergence(rows: list[dict[str, Any]], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 5), sharey=True)
    for ax, ctrl in zip(axes, ("repetitive", "pd"), strict=True):
        ax.set_prop_cycle(color=plt.get_cmap("tab20")(np.linspace(0.0, 1.0, 20)))
        for r in rows:
            if r["controller"] == ctrl and r.get("per_cycle"):
                ax.semilogy(range(1, len(r["per_cycle"]) + 1), r["per_cycle"],
                            marker=".", label=r["case"])
        ax.set_title(f"{ctrl}: max |Δq| per cycle")
        ax.set_xlabel("cycle")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    axes[0].set_ylabel("max |Δq| [rad]")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _figure_adaptive(rows: list[dict[str, Any]], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by = {(r["case"], r["controller"]): r for r in rows}
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for case, style in (("c_adaptive_e02", "-"), ("c_adaptive_e08", "--")):
        r = by.get((case, "repetitive"))
        if r is None or "e_hat" not in r:
            continue
        axes[0].plot(r["e_hat"], style, marker=".", label=f"{case}: ê")
        axes[1].semilogy(np.maximum(r["phi_error"], 1e-6), style, marker=".", label=case)
    axes[0].axhline(0.5, color="k", lw=0.8, label="plant e = 0.5")
    axes[0].set(title="ê used by each cycle (repetitive)", xlabel="cycle (0: the guess)",
                ylabel="ê [-]")
    axes[1].set(title="‖Φ̂ − Φ‖_F / ‖Φ‖_F used by each cycle", xlabel="cycle (0: the guess)",
                ylabel="[-]")
    for case in ("a_exact", "b_assumed_e02", "b_assumed_e08", "c_adaptive_e02",
                 "c_adaptive_e08"):
        r = by.get((case, "repetitive"))
        if r is not None and r.get("per_cycle"):
            axes[2].semilogy(range(1, len(r["per_cycle"]) + 1), r["per_cycle"], marker=".",
                             label=case)
    axes[2].set(title="max |Δq| per cycle (repetitive)", xlabel="cycle", ylabel="[rad]")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run the studies, print the table, write the numbers and the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "studies")
    parser.add_argument("--figures", type=Path, default=None)
    parser.add_argument("--only", nargs="*", default=None)
    parser.add_argument("--duration", type=float, default=None, help="s, instead of 20 s")
    args = parser.parse_args(argv)
    design: Any = ipb.load_experiment(STUDIES / "a_exact.yaml").build().design
    phi_exact = design.phi
    rows = []
    for path, ctrl in _cases(args.only):
        rows.append(run_case(path, ctrl, phi_exact, args.duration))
        r = rows[-1]
        extra = "".join(f", {key} {np.round(r[key], 4).tolist()}" for key in
                        ("peak_tau", "feedforward_peak", "saturated_last5") if key in r)
        print(f"{r['case']:>18} {ctrl:>10}: last 5 s {r.get('last5', float('nan')):.4f} rad"
              f"{extra}, {r['status']}", flush=True)
    print(table(rows))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.json").write_text(json.dumps(rows, indent=1))
    if args.figures is not None:
        args.figures.mkdir(parents=True, exist_ok=True)
        _figure_convergence(rows, args.figures / "study_convergence.png")
        _figure_adaptive(rows, args.figures / "study_adaptive_phi.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
