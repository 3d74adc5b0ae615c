"""``impactpb view RUN_DIR``: replay a saved run in a live meshcat viewer (in the browser)."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import numpy as np

from impactpb.cli.exit_codes import EXIT_OK, EXIT_TERMINATED
from impactpb.cli.signals import sigterm_interrupts
from impactpb.errors import InputError, Terminated

__all__ = ["view_command"]


def _check_playback(args: argparse.Namespace) -> None:
    """Refuse a ``--speed`` that is not positive or a negative ``--delay``."""
    if not args.speed > 0 or not np.isfinite(args.speed):
        raise InputError(f"--speed: expected a positive number, got {args.speed}")
    if not args.delay >= 0:
        raise InputError(f"--delay: expected a number >= 0, got {args.delay}")


def view_command(args: argparse.Namespace) -> int:
    """Run ``impactpb view``: load RUN_DIR, print the viewer's URL and replay the run.

    Returns:
        0 once the replay is done (or stopped by Ctrl-C), 143 when stopped by SIGTERM.

    Raises:
        InputError: Bad ``--speed`` / ``--delay``, or RUN_DIR is not a (whole) run directory.
    """
    from impactpb.outputs import load_run
    from impactpb.viz import LiveViewer

    _check_playback(args)
    record = load_run(args.run_dir)
    robot = record.experiment.build_robot()
    surface = record.experiment.build_surface()
    traj = record.trajectory
    q = np.asarray(traj.q)
    q_d = np.asarray(traj.q_d)
    batch = q.shape[0] if q.ndim == 3 else 1
    interactive = sys.stdin.isatty()
    # SIGTERM ends the replay like Ctrl-C, so that the viewer stops its meshcat server
    with sigterm_interrupts():
        return _view(args, robot, surface, traj, q, q_d, batch, interactive, LiveViewer)


def _view(args: argparse.Namespace, robot: Any, surface: Any, traj: Any, q: Any, q_d: Any,
          batch: int, interactive: bool, viewer_type: Any) -> int:
    """Replay ``q`` (with ``q_d`` when logged) once or in a loop; the exit code."""
    terminated = False
    with viewer_type(robot, surface, n_robots=batch) as viewer:
        print(f"meshcat viewer: {viewer.url}", flush=True)
        time.sleep(args.delay)  # time to open the page before the replay starts
        try:
            while True:
                viewer.replay(
                    np.asarray(traj.t), q, speed=args.speed,
                    q_d=q_d if np.all(np.isfinite(q_d)) else None,
                    impacts=np.asarray(traj.impact_q),
                )
                if not args.loop:
                    break
            if interactive:
                input("replay done; press Enter to stop the viewer ")
        except (KeyboardInterrupt, EOFError) as err:
            terminated = isinstance(err, Terminated)
    return EXIT_TERMINATED if terminated else EXIT_OK
