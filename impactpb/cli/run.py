"""``impactpb run CONFIG``: simulate an experiment and write its run directory.

The run is written into a staging sibling of DIR and swapped into place whole
(:mod:`impactpb.run_dir`); SIGTERM stops the simulation like Ctrl-C, and a failed or
interrupted run still saves its partial trajectory and its metrics.
"""

from __future__ import annotations

import argparse
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from impactpb.cli.exit_codes import (
    EXIT_FAILURE,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_TERMINATED,
    print_error,
)
from impactpb.cli.live import LiveWatch
from impactpb.cli.progress import ProgressBar, chain
from impactpb.cli.run_visuals import write_figures, write_html
from impactpb.cli.signals import sigterm_interrupts
from impactpb.errors import SimulationError, SimulationInterrupted

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.config import BuiltExperiment, Experiment

__all__ = ["run_command"]


@dataclass
class _Watchers:
    """What follows the simulation: the progress bar and the live viewer (either optional).

    Attributes:
        built: The experiment to run (with ``--viz``, the one of the live viewer).
        progress: The progress bar, or None (``--quiet``, or stderr not a terminal).
        watch: The live viewer of ``--viz``, or None.
    """

    built: BuiltExperiment
    progress: ProgressBar | None
    watch: LiveWatch | None

    @property
    def callback(self) -> Any:
        """The progress callback handed to the simulator (None without watchers)."""
        if self.watch is None:
            return self.progress
        return self.watch if self.progress is None else chain(self.progress, self.watch)


def _watchers(args: argparse.Namespace, exp: Experiment, built: BuiltExperiment) -> _Watchers:
    """The progress bar (on a terminal, unless ``--quiet``) and the ``--viz`` viewer."""
    show_bar = not args.quiet and sys.stderr.isatty()
    progress = ProgressBar(exp.config.sim.duration) if show_bar else None
    watch = LiveWatch(built) if args.viz else None
    return _Watchers(watch.built if watch is not None else built, progress, watch)


def _simulate(watchers: _Watchers) -> tuple[Any, SimulationError | None, float]:
    """Run the simulation; ``(trajectory, failure, wall time [s])``, partial on failure."""
    failure: SimulationError | None = None
    trajectory: Any
    start = time.perf_counter()
    try:
        trajectory = watchers.built.run(watchers.callback)
    except SimulationError as err:
        failure = err
        trajectory = err.trajectory
    finally:
        if watchers.progress is not None:
            watchers.progress.close()
    return trajectory, failure, time.perf_counter() - start


def _run_into(
    args: argparse.Namespace, exp: Experiment, watchers: _Watchers, out_dir: Path
) -> tuple[dict[str, Any], list[str], SimulationError | None]:
    """Simulate and write the run files into ``out_dir``.

    Returns:
        The metrics written, the files written (for the summary), and the failure.
    """
    from impactpb import outputs

    built = watchers.built
    trajectory: Any = None
    try:
        trajectory, failure, wall = _simulate(watchers)
        design = None if built.design is None else built.design.summary()
        metrics = outputs.write_run(out_dir, exp, trajectory, built.robot, wall, failure,
                                    design=design, built=built)
        written = [outputs.CONFIG_FILE, outputs.METRICS_FILE]
        if trajectory is not None:
            written.insert(1, outputs.TRAJECTORY_FILE)
            if not args.no_figures:
                written += write_figures(built, trajectory, out_dir, metrics)
            if args.html:
                written += write_html(built, trajectory, out_dir)
    finally:
        if watchers.watch is not None:
            watchers.watch.finish(trajectory)
    return metrics, written, failure


def _summary(
    exp: Experiment, metrics: dict[str, Any], out_dir: Path, written: list[str],
    q_unit: str = "rad",
) -> None:
    """Print the run's time, impacts, errors (in ``q_unit``), min signed distance [m], files."""

    def num(x: Any, unit: str, spec: str = ".3g") -> str:
        return "n/a" if x is None else f"{x:{spec}} {unit}"

    print(f"{exp.name}: {metrics.get('simulated_time', 0.0):.3g} s simulated in "
          f"{num(metrics.get('wall_time'), 's')} wall time ({metrics.get('steps')} steps)")
    if metrics.get("batch_size", 1) == 1:
        final = metrics.get("final_error")
        print(f"  impacts: {metrics.get('impacts')}, final |dq| max "
              f"{num(final and final.get('max_abs_dq'), q_unit)}, max |dq| over the last 5 s "
              f"{num(metrics.get('max_abs_dq_last_5s'), q_unit)}, min f "
              f"{num(metrics.get('min_signed_distance'), 'm')}")
    else:
        w = metrics.get("worst", {})
        print(f"  batch of {metrics['batch_size']}: impacts per robot {w.get('impacts_min')} to "
              f"{w.get('impacts_max')}, worst max |dq| over the last 5 s "
              f"{num(w.get('max_abs_dq_last_5s'), q_unit)}, min f "
              f"{num(w.get('min_signed_distance'), 'm')}")
    loop = metrics.get("tick_loop")
    if loop not in (None, "compiled"):  # the slow path: say why
        print(f"  ticks: in Python ({loop})")
    print(f"  outputs: {out_dir}/ ({', '.join(written)})")


def _warn_inaccurate(metrics: dict[str, Any]) -> None:
    """A warning line on stderr when the run's integration-error estimate is too large."""
    from impactpb.sim.accuracy import inaccuracy

    accuracy = metrics.get("accuracy")
    if accuracy and accuracy.get("ok") is False:
        print(f"warning: {inaccuracy(accuracy)} (sim.accuracy: strict makes this a failure)",
              file=sys.stderr)
    exceeded = (metrics.get("limits") or {}).get("exceeded")
    if exceeded:  # one line: the URDF's velocity / effort limits the run broke
        print(f"warning: URDF limits exceeded: {'; '.join(exceeded)} (metrics.json limits; "
              "controller.torque_limit: urdf saturates the torque)", file=sys.stderr)


def _failure_exit_code(failure: SimulationError, debug: bool, out_dir: Path) -> int:
    """Report a failed run (partial outputs saved); 130 / 143 interrupted, else 1."""
    print_error(f"{failure}; partial trajectory and metrics saved in {out_dir}")
    if isinstance(failure, SimulationInterrupted):
        return EXIT_TERMINATED if failure.signal_name == "SIGTERM" else EXIT_INTERRUPTED
    if debug:
        traceback.print_exception(failure)
    return EXIT_FAILURE


def run_command(args: argparse.Namespace) -> int:
    """Run ``impactpb run``: simulate, write the run directory whole, print a summary.

    Returns:
        0 ok; 1 simulation failure; 130 / 143 interrupted by SIGINT / SIGTERM.

    Raises:
        InputError: Bad config, or the directory is busy or cannot be written (exit 2).
    """
    from impactpb.config import load_experiment
    from impactpb.run_dir import RunDirectory

    exp = load_experiment(args.config, overrides=args.overrides)
    out_dir = Path(args.out) if args.out is not None else Path("runs") / exp.name
    watchers = _watchers(args, exp, exp.build())
    with sigterm_interrupts(), RunDirectory(out_dir, overwrite=args.overwrite) as run_dir:
        metrics, written, failure = _run_into(args, exp, watchers, run_dir.staging)
        run_dir.commit()
    if failure is not None:
        return _failure_exit_code(failure, args.debug, out_dir)
    _warn_inaccurate(metrics)
    if not args.quiet:
        _summary(exp, metrics, out_dir, written, watchers.built.robot.joint_unit("rad", "m"))
    return _no_impact_exit_code(exp, metrics, out_dir)


def _no_impact_exit_code(exp: Any, metrics: dict[str, Any], out_dir: Path) -> int:
    """EXIT_FAILURE and one line when a long enough controlled run never struck the surface.

    Long enough: more than two reference cycles ``Td + Ts``; a robot without an impact
    then ran something other than the experiment.
    """
    ref, duration = exp.config.reference, float(exp.config.sim.duration)
    if ref is None or exp.config.controller.type == "none":
        return EXIT_OK
    cycle = float(ref.period + ref.overrun)
    impacts = metrics.get("impacts")
    if impacts is None:
        impacts = (metrics.get("worst") or {}).get("impacts_min")
    if impacts != 0 or duration <= 2.0 * cycle:
        return EXIT_OK
    print_error(f"no impact in {duration:g} s (more than two reference cycles, Td + Ts = "
                f"{cycle:g} s): the tip never reached the surface, so the run is not the "
                f"experiment; outputs saved in {out_dir} (see impactpb check)")
    return EXIT_FAILURE
