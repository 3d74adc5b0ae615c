"""Section V reproduction: the paper experiment under both controllers, with and without gravity.

``paper_table()`` runs the four variants of the shipped ``paper_2link`` config
(``impactpb/configs/paper_2link.yaml``, found through :mod:`impactpb.shipped`) — repetitive
controller (32)-(33) or PD (20) alone, in the vertical plane (gravity along −y) or in the
horizontal plane (no gravity) — and measures what the paper reports: the tracking error
after 8 s and 15 s (the paper: large for the first 5 s, converged after 8 s), the impacts,
the cycles outside assumption (19), and the per-cycle contraction of V(t_si⁺) (eq. (31)).
``python -m impactpb.reproduction`` prints the table the README shows, from any working
directory (``--list`` prints the config files it runs, without running them).
"""

from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from impactpb import analysis, shipped
from impactpb.config import load_experiment

#: The paper configs shipped with the package: repetitive controller, and PD alone.
PAPER_CONFIG = shipped.config_path("paper_2link")
PAPER_PD_CONFIG = shipped.config_path("paper_2link_pd")
#: α of eq. (21) for V when the controller (PD) has none: the paper's α = 5.
PAPER_ALPHA = 5.0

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
        v_contraction: Geometric mean of V(t_si⁺) / V(t_s(i−1)⁺) over all cycles.
        c_wmax: Condition constant of (13) of the reference used.
        c_v: Condition constant of (14) of the reference used.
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


def run_variant(config: Path, gravity: str) -> VariantResult:
    """Run one variant of a paper config and measure it.

    Args:
        config: Path to a paper config.
        gravity: Gravity vector as a YAML list string, e.g. ``[0, -9.81, 0]`` [m/s²].

    Returns:
        The measured figures.
    """
    experiment = load_experiment(config, overrides=[f"robot.gravity={gravity}"])
    built = experiment.build()
    traj = built.run()
    gains = experiment.to_dict()["controller"]
    controller = str(gains["type"])
    alpha = float(gains.get("alpha") or PAPER_ALPHA)
    design = built.design
    assert design is not None and built.reference is not None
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
    )


def paper_table(
    configs: tuple[Path, ...] = (PAPER_CONFIG, PAPER_PD_CONFIG),
) -> list[VariantResult]:
    """Run the variants: each config × plane of motion.

    Args:
        configs: Paper configs (by default the repetitive one, then the PD one).

    Returns:
        One result per variant, in the order of ``configs``.
    """
    return [run_variant(config, gravity) for config in configs for gravity in _GRAVITY.values()]


def format_table(results: list[VariantResult]) -> str:
    """Format the results as the README's Markdown table."""
    head = (
        "| controller | plane | max abs dq, t ≥ 8 s [rad] | t ≥ 15 s [rad] | impacts "
        "| cycles outside (19) | last 5 abs(T_i − Td)/Td | V(t_si+) contraction |\n"
        "|---|---|---|---|---|---|---|---|\n"
    )
    rows = "".join(
        f"| {r.controller} | {r.plane} | {r.error_after_8s:.4f} | {r.error_after_15s:.4f} "
        f"| {r.impacts} | {r.outside_19} | {100 * r.last5_cycle_deviation:.2f} % "
        f"| {r.v_contraction:.3f} |\n"
        for r in results
    )
    first = results[0]
    return head + rows + f"\nReference conditions: c_wmax = {first.c_wmax:.4f} (13), " + (
        f"c_v = {first.c_v:.4f} 1/s (14).\n"
    )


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
    args = parser.parse_args(argv)
    if args.list:
        for config in args.configs:
            print(Path(config).resolve())
        return 0
    results = paper_table(tuple(args.configs))
    if args.json:
        import json

        print(json.dumps([asdict(r) for r in results], indent=2))
    else:
        print(format_table(results), end="")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
