"""Section V reproduction: the paper experiment under both controllers, with and without gravity.

``paper_table()`` runs the four variants of the shipped ``paper_2link`` config
(``impactpb/configs/paper_2link.yaml``, found through :mod:`impactpb.shipped`) — repetitive
controller (32)-(33) or PD (20) alone, in the vertical plane (gravity along −y) or in the
horizontal plane (no gravity) — and measures what the paper reports: the tracking error
after 8 s and 15 s (the paper: large for the first 5 s, converged after 8 s), the impacts,
the cycles outside assumption (19), and the stability quantities of the per-cycle table
(:func:`impactpb.analysis.cycle_table`): in how many cycle starts V(t_si⁺) (21) and V2
(34) rise, c12 and c13 of (31) where (31) applies (the PD), and max |Δq̇| over
[15 s, T] (whole cycles, and after the window past each impact).
``python -m impactpb.reproduction`` prints the table the README shows, from any working
directory (``--list`` prints the config files it runs, without running them).

Digital control: ``--rates 1000,2000,5000,10000`` prints the table at each control rate
and a continuous-time limit: the rate is doubled from the largest one given until the
table's errors (max |Δq| after 8 s and after 15 s, every variant) change by at most
:data:`LIMIT_TOL` rad (:func:`rate_study`).
"""

from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from impactpb import analysis, shipped
from impactpb.config import load_experiment

#: The paper configs shipped with the package: repetitive controller, and PD alone.
PAPER_CONFIG = shipped.config_path("paper_2link")
PAPER_PD_CONFIG = shipped.config_path("paper_2link_pd")
#: α of eq. (21) for V when the controller (PD) has none: the paper's α = 5.
PAPER_ALPHA = 5.0
#: The table stops changing [rad]: the continuous-time limit of :func:`rate_study`.
LIMIT_TOL = 1e-4
#: Highest control rate the continuous-time limit search tries [Hz].
LIMIT_MAX_RATE = 160_000.0

_GRAVITY = {"vertical (g = 9.81)": "[0, -9.81, 0]", "horizontal (g = 0)": "[0, 0, 0]"}


@dataclass(frozen=True)
class VariantResult:
    """Measured figures of one variant.

    Attributes:
        controller: ``repetitive`` or ``pd``.
        plane: Which plane of motion (gravity on or off).
        error_after_8s: max |Δq| over t ∈ [8, T] [rad].
        error_after_15s: max |Δq| over t ∈ [15, T] [rad].
        impacts: Number of impacts.
        outside_19: Cycles violating T_d − T_s < T_i < T_d + T_s (19).
        last5_cycle_deviation: max |T_i − T_d| / T_d over the last 5 cycles.
        v_contraction: Geometric mean of V(t_si⁺) / V(t_s(i−1)⁺) over all cycles (it
            hides the cycles in which V rises: see ``v_rises``; not c12 of (31)).
        c_wmax: Condition constant of (13) of the reference used.
        c_v: Condition constant of (14) of the reference used.
        control_rate: Control rate of the run [Hz].
        v_rises: Cycle starts at which V(t_si⁺) rises (t_s0 = 0 included).
        v_compared: Number of cycle starts compared for V.
        v2_rises: Cycle starts at which V2 (34) rises (repetitive; None for the PD).
        v2_compared: Number compared for V2 (0 for the PD).
        c12: c12 of (31), estimated for the PD only (None: (31) does not apply).
        c13: c13 of (31) with that c12 [J] (None likewise).
        max_dv_after_15s: max |Δq̇| over the cycles ending after 15 s [rad/s].
        max_dv_late_after_15s: The same after the window past each impact [rad/s].
    """

    controller: str
    plane: str
    error_after_8s: float
    error_after_15s: float
    impacts: int
    outside_19: int
    last5_cycle_deviation: float
    v_contraction: float
    c_wmax: float
    c_v: float
    control_rate: float = 1000.0
    v_rises: int = 0
    v_compared: int = 0
    v2_rises: int | None = None
    v2_compared: int = 0
    c12: float | None = None
    c13: float | None = None
    max_dv_after_15s: float = float("nan")
    max_dv_late_after_15s: float = float("nan")


def _stability(table: analysis.CycleTable) -> dict[str, Any]:
    """The stability columns of :class:`VariantResult` from a cycle table."""
    late = [r for r in table.rows if r.t_end >= 15.0]
    c = table.contraction
    return {
        "v_rises": table.v_rises, "v_compared": table.v_compared,
        "v2_rises": table.v2_rises if table.v2_compared else None,
        "v2_compared": table.v2_compared,
        "c12": None if c is None else c.c12, "c13": None if c is None else c.c13,
        "max_dv_after_15s": max((r.max_abs_dv for r in late), default=float("nan")),
        "max_dv_late_after_15s": max((r.max_abs_dv_late for r in late), default=float("nan")),
    }


def run_variant(config: Path, gravity: str, rate: float | None = None) -> VariantResult:
    """Run one variant of a paper config and measure it.

    Args:
        config: Path to a paper config.
        gravity: Gravity vector as a YAML list string, e.g. ``[0, -9.81, 0]`` [m/s²].
        rate: Control rate [Hz] (``sim.control_rate``), or None: the config's.

    Returns:
        The measured figures.
    """
    overrides = [f"robot.gravity={gravity}"]
    if rate is not None:
        overrides.append(f"sim.control_rate={rate:g}")
    experiment = load_experiment(config, overrides=overrides)
    built = experiment.build()
    traj = built.run()
    gains = experiment.to_dict()["controller"]
    controller = str(gains["type"])
    alpha = float(gains.get("alpha") or PAPER_ALPHA)
    design = built.design
    assert design is not None and built.reference is not None
    table = analysis.cycle_table(built.robot, traj, built.reference, gains["kp"], gains["kv"],
                                 alpha, gains.get("beta"), controller)
    cycles = analysis.cycle_statistics(
        traj.cycle_times, built.reference.period, built.reference.overrun
    )
    lyap = analysis.lyapunov_at_impacts(
        built.robot, traj, built.reference, gains["kp"], gains["kv"], alpha
    )
    plane = next(k for k, v in _GRAVITY.items() if v == gravity)
    return VariantResult(
        controller=controller,
        plane=plane,
        error_after_8s=analysis.max_abs_error(traj, 8.0),
        error_after_15s=analysis.max_abs_error(traj, 15.0),
        impacts=int(np.sum(np.isfinite(traj.impact_t))),
        outside_19=cycles.outside_assumption_19,
        last5_cycle_deviation=cycles.last_relative_deviation,
        v_contraction=lyap.geometric_mean_contraction(),
        c_wmax=float(design.c_wmax),
        c_v=float(design.c_v),
        control_rate=float(experiment.config.sim.control_rate),
        **_stability(table),
    )


def paper_table(
    configs: tuple[Path, ...] = (PAPER_CONFIG, PAPER_PD_CONFIG), rate: float | None = None,
) -> list[VariantResult]:
    """Run the variants: each config × plane of motion.

    Args:
        configs: Paper configs (by default the repetitive one, then the PD one).
        rate: Control rate [Hz] of every run, or None: the configs' (1 kHz).

    Returns:
        One result per variant, in the order of ``configs``.
    """
    return [run_variant(config, gravity, rate)
            for config in configs for gravity in _GRAVITY.values()]


def _errors(table: list[VariantResult]) -> np.ndarray[Any, Any]:
    """The error columns of a table (max |Δq| after 8 s and after 15 s) [rad]."""
    return np.array([[r.error_after_8s, r.error_after_15s] for r in table])


def rate_study(
    rates: list[float], configs: tuple[Path, ...] = (PAPER_CONFIG, PAPER_PD_CONFIG),
    tol: float = LIMIT_TOL, max_rate: float = LIMIT_MAX_RATE,
) -> tuple[dict[float, list[VariantResult]], float | None]:
    """The Section V table at each control rate, and the continuous-time limit.

    The limit: from the largest rate given, the rate is doubled until the errors of the
    table (:func:`_errors`, every variant) change by at most ``tol`` [rad] from the previous
    rate; that rate's table is the continuous-time limit (it is added to the result).

    Args:
        rates: Control rates [Hz].
        configs: Paper configs.
        tol: Largest change of the errors that counts as converged [rad].
        max_rate: Highest rate tried [Hz].

    Returns:
        The table per rate (the given rates, then those of the search), and the limit rate
        [Hz], or None when ``max_rate`` was reached first.
    """
    tables = {float(r): paper_table(configs, float(r)) for r in sorted(rates)}
    rate = max(tables)
    while 2.0 * rate <= max_rate:
        nxt = paper_table(configs, 2.0 * rate)
        tables[2.0 * rate] = nxt
        if float(np.max(np.abs(_errors(nxt) - _errors(tables[rate])))) <= tol:
            return tables, 2.0 * rate
        rate *= 2.0
    return tables, None


def _count(rises: int | None, compared: int) -> str:
    return "–" if rises is None else f"{rises} of {compared}"


def format_table(results: list[VariantResult]) -> str:
    """Format the results as the README's Markdown table."""
    head = (
        "| controller | plane | max abs dq, t ≥ 8 s [rad] | t ≥ 15 s [rad] | impacts "
        "| cycles outside (19) | last 5 abs(T_i − Td)/Td | V(t_si+) rises | V2 rises "
        "| c12, c13 of (31) | max abs dq', t ≥ 15 s [rad/s] | after the window |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    rows = "".join(
        f"| {r.controller} | {r.plane} | {r.error_after_8s:.4f} | {r.error_after_15s:.4f} "
        f"| {r.impacts} | {r.outside_19} | {100 * r.last5_cycle_deviation:.2f} % "
        f"| {_count(r.v_rises, r.v_compared)} | {_count(r.v2_rises, r.v2_compared)} "
        f"| {'–' if r.c12 is None else f'{r.c12:.3g}, {r.c13:.3g} J'} "
        f"| {r.max_dv_after_15s:.3f} | {r.max_dv_late_after_15s:.3f} |\n"
        for r in results
    )
    first = results[0]
    return head + rows + f"\nReference conditions: c_wmax = {first.c_wmax:.4f} (13), " + (
        f"c_v = {first.c_v:.4f} 1/s (14). c12 is estimated only where (31) applies (the "
        "PD); the cycle starts compared include t = 0.\n"
    )


def format_rate_study(tables: dict[float, list[VariantResult]], limit: float | None) -> str:
    """The digital-control study as Markdown: max |Δq| per rate and variant [rad]."""
    variants = [f"{r.controller}, {r.plane.split()[0]}" for r in next(iter(tables.values()))]
    head = ("| control rate | " + " | ".join(f"{v}: t ≥ 8 s / t ≥ 15 s [rad]"
                                             for v in variants) + " |\n"
            + "|---" * (len(variants) + 1) + "|\n")
    rows = "".join(
        f"| {rate:g} Hz{' (continuous limit)' if rate == limit else ''} | "
        + " | ".join(f"{r.error_after_8s:.4f} / {r.error_after_15s:.4f}" for r in table)
        + " |\n" for rate, table in sorted(tables.items()))
    note = (f"\nContinuous-time limit: {limit:g} Hz, where the errors change by at most "
            f"{LIMIT_TOL:g} rad from half that rate.\n" if limit is not None else
            f"\nNo continuous-time limit up to {LIMIT_MAX_RATE:g} Hz.\n")
    return head + rows + note


def main(argv: list[str] | None = None) -> int:
    """Print the Section V table (``python -m impactpb.reproduction``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "configs", nargs="*", type=Path, default=[PAPER_CONFIG, PAPER_PD_CONFIG],
        help="paper configs to run (default: the shipped paper_2link and paper_2link_pd)",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of Markdown")
    parser.add_argument("--list", action="store_true",
                        help="print the config files that would run, and stop")
    parser.add_argument("--rates", type=lambda text: [float(x) for x in text.split(",")],
                        help="control rates [Hz], e.g. 1000,2000,5000,10000: the table per "
                        "rate and the continuous-time limit")
    args = parser.parse_args(argv)
    if args.list:
        for config in args.configs:
            print(Path(config).resolve())
        return 0
    if args.rates:
        return _print_rates(args.rates, tuple(args.configs), args.json)
    results = paper_table(tuple(args.configs))
    if args.json:
        import json

        print(json.dumps([asdict(r) for r in results], indent=2))
    else:
        print(format_table(results), end="")
    return 0


def _print_rates(rates: list[float], configs: tuple[Path, ...], as_json: bool) -> int:
    """Print the digital-control study (``--rates``)."""
    tables, limit = rate_study(rates, configs)
    if as_json:
        import json

        print(json.dumps({"limit": limit, "tables": {f"{k:g}": [asdict(r) for r in v]
                                                     for k, v in tables.items()}}, indent=2))
        return 0
    for rate, table in sorted(tables.items()):
        print(f"### {rate:g} Hz{' (continuous-time limit)' if rate == limit else ''}\n")
        print(format_table(table))
    print(format_rate_study(tables, limit), end="")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
