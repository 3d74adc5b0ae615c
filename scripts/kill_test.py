"""Kill ``impactpb run`` with SIGKILL at random moments; the run directory must stay whole.

Each trial starts ``impactpb run passive_2link --out DIR`` with a new duration while DIR
holds an earlier complete run, kills it at a random moment, and checks that DIR is then
either the complete earlier run or the complete new one (it loads, its metrics count what
its trajectory holds, its config is the one of its trajectory). Prints the counts.

Usage: ``python scripts/kill_test.py [--trials 100] [--seed 0]`` (about 3 s a trial).
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from impactpb.outputs import load_run


def check(out: Path) -> float:
    """The duration of the complete run in ``out`` (raises if it is not whole)."""
    record = load_run(out)
    metrics = json.loads((out / "metrics.json").read_text())
    t_end = float(record.trajectory.t[-1])
    if abs(metrics["simulated_time"] - t_end) > 1e-9:
        raise AssertionError(f"metrics say {metrics['simulated_time']}, trajectory {t_end}")
    if abs(record.experiment.config.sim.duration - t_end) > 1e-9:
        raise AssertionError(f"config says {record.experiment.config.sim.duration}")
    return t_end


def main() -> int:
    """Run the trials and print the counts."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    cmd = [sys.executable, "-m", "impactpb", "run", "passive_2link", "--quiet",
           "--no-figures"]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        subprocess.run([*cmd, "--out", str(out), "--set", "sim.duration=0.5"], check=True)
        before = check(out)
        kept = replaced = broken = 0
        for trial in range(args.trials):
            duration = 1.0 + 0.01 * trial
            proc = subprocess.Popen([*cmd, "--out", str(out), "--set",
                                     f"sim.duration={duration}"],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            time.sleep(float(rng.uniform(0.3, 3.5)))
            proc.send_signal(signal.SIGKILL)
            proc.wait()
            try:
                now = check(out)
            except Exception as err:  # noqa: BLE001 - a mixed directory is what we count
                broken += 1
                print(f"trial {trial}: BROKEN: {type(err).__name__}: {err}")
                continue
            if now == before:
                kept += 1
            elif abs(now - duration) < 1e-9:
                replaced += 1
            else:
                broken += 1
                print(f"trial {trial}: unexpected duration {now}")
            before = now
        print(f"{args.trials} kills: {kept} left the earlier run, {replaced} the new run, "
              f"{broken} a mixed or broken directory")
    return 1 if broken else 0


if __name__ == "__main__":
    raise SystemExit(main())
