"""Run every arm of the zoo (impactpb/configs/zoo/) and print its README table (issue 12).

Each config runs as written (15 s, gains and control rate left to the rule of
docs/gains.md), one after the other. Per arm: the control rate the build picked
(``sim.control_rate: auto``), the margins of the derived gains (bound / value, minimum
over the joints), max |q - q_d| over [10, 15] s, the number of impacts, the largest peak
|q̇| and |τ| over the joints as fractions of the URDF's limits, and whether the issue's
target (≤ 0.02 rad, ≥ 10 impacts) is met.

    .venv/bin/python scripts/zoo_table.py [arm ...] [--set key=value ...]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from impactpb.config import load_experiment
from impactpb.config.controller_gains import controller_gains
from impactpb.outputs.robot_metrics import limit_fractions

ZOO = Path(__file__).resolve().parents[1] / "impactpb" / "configs" / "zoo"
HEADER = ("| arm | n | rate `auto` picked [Hz] | max \\|q − q_d\\| over [10, 15] s [rad] | "
          "impacts | PD margin | coupled PD margin | (35) margin | V (21) margin | "
          "update (33) growth / cycle | learning / cycle | peak \\|q̇\\| / limit | "
          "peak \\|τ\\| / limit | meets ≤ 0.02 rad, ≥ 10 impacts |\n" + "|---" * 14 + "|")


def _fraction(values: list[float | None]) -> str:
    """The largest of the fractions, or – where the URDF gives no limit."""
    known = [v for v in values if v is not None]
    return "–" if not known else f"{max(known):.2f}"


def row(path: Path, overrides: list[str]) -> tuple[str, bool]:
    """One table row for the zoo config at ``path``, and whether it meets the target."""
    exp = load_experiment(path, overrides=overrides)
    built = exp.build()
    cfg = exp.config
    g = controller_gains(cfg, built.robot, built.reference)
    m = g.margins
    assert m is not None
    traj = built.run()
    late = traj.t >= 10.0
    err = float(np.abs(traj.q - traj.q_d)[late].max()) if late.any() else math.nan
    impacts = int(np.isfinite(traj.impact_t).sum())
    lim = limit_fractions(traj, built.robot)
    ok = err <= 0.02 and impacts >= 10
    pd = min(float(m.pd_v.min()), float(m.pd_p.min()))
    c35 = min(float(m.c35_v.min()), float(m.c35_p.min()))
    cells = [path.stem, str(built.robot.n), f"{cfg.sim.control_rate:g}", f"{err:.4f}",
             str(impacts), f"{pd:.1f}", f"{m.coupled:.1f}", f"{c35:.2f}",
             f"{float(m.v21.min()):.2f}", f"{float(m.nyquist.max()):.3f}",
             f"{float(m.learning.min()):.2f}",
             _fraction(lim["velocity"]["fraction"]), _fraction(lim["effort"]["fraction"]),
             "yes" if ok else "no"]
    return "| " + " | ".join(cells) + " |", ok


def main() -> None:
    """Print the table (and the time each arm took on stderr-free stdout)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("arms", nargs="*", help="zoo arms (default: all)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        help="key=value override applied to every arm")
    args = parser.parse_args()
    paths = sorted(ZOO.glob("*.yaml"))
    if args.arms:
        paths = [p for p in paths if p.stem in args.arms]
    print(HEADER)
    met = 0
    start = time.perf_counter()
    for path in paths:
        line, ok = row(path, args.overrides)
        met += ok
        print(line, flush=True)
    print(f"\n{met} of {len(paths)} arms meet the target "
          f"({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
