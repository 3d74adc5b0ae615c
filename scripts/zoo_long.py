"""Run every arm of the zoo (impactpb/configs/zoo/) for a long time and print how its error ends.

Each config runs as written but for ``--duration`` seconds (default 300, twenty times the
config's 15 s), one after the other. Per arm: max |q − q_d| [rad] over the last 10 s before
60 s, 150 s and the end, the joint that holds the final one, the number of impacts and
whether the error still falls (the final window's max below half of the 60 s one).

    .venv/bin/python scripts/zoo_long.py [arm ...] [--duration 300] [--set key=value ...]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from impactpb.config import load_experiment

ZOO = Path(__file__).resolve().parents[1] / "impactpb" / "configs" / "zoo"
WINDOW = 10.0  # [s] each error is the max over the WINDOW seconds before its time


def window_error(t: np.ndarray, err: np.ndarray, end: float) -> tuple[float, int]:
    """The largest |q − q_d| [rad] over (end − WINDOW, end] and its joint (0-based)."""
    sel = (t > end - WINDOW) & (t <= end + 1e-9)
    per_joint = np.max(err[sel], axis=0)
    return float(np.max(per_joint)), int(np.argmax(per_joint))


def row(path: Path, duration: float, overrides: list[str]) -> str:
    """One table row for the zoo config at ``path``."""
    exp = load_experiment(path).with_overrides([f"sim.duration={duration}", *overrides])
    built = exp.build()
    start = time.perf_counter()
    traj = built.run()
    wall = time.perf_counter() - start
    t = np.asarray(traj.t)
    err = np.abs(np.asarray(traj.q) - np.asarray(traj.q_d))
    ends = [end for end in (60.0, 150.0) if end < duration] + [duration]
    errors = [window_error(t, err, end) for end in ends]
    names = list(built.robot.joint_names)
    final, joint = errors[-1]
    falls = "yes" if final < 0.5 * errors[0][0] else "no"
    cells = " | ".join(f"{e:.2g}" for e, _ in errors)
    return (f"| {path.stem} | {cells} | {names[joint]} | {int(np.sum(traj.impact_count))} | "
            f"{falls} | {wall:.1f} |")


def main() -> None:
    """Print the table of the arms given (default: every zoo config)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("arms", nargs="*", help="zoo arms (default: all)")
    parser.add_argument("--duration", type=float, default=300.0, help="simulated time [s]")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        help="config override key=value (repeatable)")
    args = parser.parse_args()
    paths = [ZOO / f"{a}.yaml" for a in args.arms] if args.arms else sorted(ZOO.glob("*.yaml"))
    ends = [f"{e:g} s" for e in (60.0, 150.0) if e < args.duration] + [f"{args.duration:g} s"]
    print("| arm | " + " | ".join(f"max \\|q − q_d\\| before {e} [rad]" for e in ends)
          + " | joint of the last | impacts | still falling | wall [s] |")
    print("|---" * (len(ends) + 5) + "|")
    for path in paths:
        print(row(path, args.duration, args.overrides), flush=True)


if __name__ == "__main__":
    main()
