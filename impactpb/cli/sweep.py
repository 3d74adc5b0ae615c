"""``impactpb sweep CONFIG --out DIR`` and ``impactpb sweep-report DIR``.

``sweep`` runs (or resumes) a sweep on Dask (:mod:`impactpb.sweep`); SIGINT / SIGTERM stop
it cleanly: the workers are shut down, no point is left half-written, the summary lists
the points complete so far, and re-running the same command does only the missing ones.
``sweep-report`` draws the region-of-convergence maps of a sweep directory.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from impactpb.cli.exit_codes import EXIT_FAILURE, EXIT_OK
from impactpb.cli.signals import sigterm_interrupts

__all__ = ["add_sweep_commands", "sweep_command", "sweep_report_command"]


def _add_sweep(sub: Any, common: argparse.ArgumentParser) -> None:
    """``impactpb sweep CONFIG --out DIR [--grid ...] [--random ...] ...``."""
    p = sub.add_parser(
        "sweep", parents=[common], help="run an experiment over axes of config keys (Dask)",
        description="Run CONFIG at every point of a sweep (the config's sweep: block and/or "
        "--grid/--random/--scale) on Dask; each point into DIR/points/<id>/, the table in "
        "DIR/summary.parquet and summary.csv. Re-running resumes.",
    )
    p.add_argument("config", metavar="CONFIG", help="experiment config or sweep file")
    p.add_argument("--out", metavar="DIR", type=Path, required=True, help="sweep directory")
    p.add_argument("--grid", action="append", default=[], metavar="KEY=VALUES",
                   help="grid axis: v1,v2,... or linspace(a,b,n) / logspace(a,b,n)")
    p.add_argument("--random", action="append", default=[], metavar="KEY=LAW",
                   help="random axis: uniform(a,b) or normal(mean,std)")
    p.add_argument("--scale", action="append", default=[], metavar="KEY+KEY=VALUES",
                   help="axis of factors multiplying the base values of the keys")
    p.add_argument("--samples", type=int, default=None, help="draws of the random axes")
    p.add_argument("--seed", type=int, default=None, help="seed of the random axes")
    p.add_argument("--tolerance", type=float, default=None,
                   help="convergence tolerance on max |dq| over the last second [rad]")
    p.add_argument("--set", dest="overrides", metavar="KEY=VALUE", action="append",
                   default=[], help="fixed override of the base experiment (repeatable)")
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="submit to an existing Dask scheduler instead")
    p.add_argument("--no-trajectories", action="store_true",
                   help="do not write each point's trajectory.npz")
    p.add_argument("--no-batch", action="store_true",
                   help="run every point alone (no batched runs)")
    p.add_argument("--max-batch", type=int, default=256, help="largest batch [robots]")
    p.add_argument("--min-batch", type=int, default=None,
                   help="smallest batch simulated together [robots] (default 32)")
    p.add_argument("--report", action="store_true", help="also draw the maps")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=sweep_command)


def _add_report(sub: Any, common: argparse.ArgumentParser) -> None:
    """``impactpb sweep-report DIR [--x AXIS] [--y AXIS]``."""
    p = sub.add_parser(
        "sweep-report", parents=[common], help="draw the region-of-convergence maps",
        description="Draw DIR/figures/*.png from DIR/summary.parquet: heat maps of the final "
        "error over two axes (log colour) with the convergence boundary, and 1-D curves.",
    )
    p.add_argument("sweep_dir", metavar="DIR", type=Path, help="a sweep directory")
    p.add_argument("--x", default=None, help="axis on the horizontal (default: the first)")
    p.add_argument("--y", default=None, help="axis on the vertical (default: the second)")
    p.set_defaults(func=sweep_report_command)


def add_sweep_commands(sub: Any, common: argparse.ArgumentParser) -> None:
    """Register ``sweep`` and ``sweep-report`` on the subcommand parsers."""
    _add_sweep(sub, common)
    _add_report(sub, common)


def sweep_command(args: argparse.Namespace) -> int:
    """Run ``impactpb sweep``; 0 when every point is ok, 1 when some failed.

    Raises:
        InputError: Bad sweep or config, or DIR holds another sweep (exit 2).
    """
    from impactpb.errors import InputError
    from impactpb.sweep import CliAxes, EngineOptions, load_sweep, run_sweep
    from impactpb.sweep.grouping import MIN_BATCH

    if args.workers < 1:
        raise InputError("--workers: must be >= 1")
    cli = CliAxes(args.grid, args.random, args.scale, args.overrides, args.samples,
                  args.seed, args.tolerance)
    spec = load_sweep(args.config, cli)
    options = EngineOptions(args.workers, args.scheduler, not args.no_trajectories)
    with sigterm_interrupts():
        result = run_sweep(spec, args.out, options, batch=not args.no_batch,
                           max_batch=args.max_batch,
                           min_batch=MIN_BATCH if args.min_batch is None else args.min_batch,
                           quiet=args.quiet)
    if not args.quiet:
        converged = sum(1 for r in result.rows if r["converged"])
        print(f"{result.out}: {result.total} points ({result.skipped} resumed, {result.ran} "
              f"run now), {result.failed} failed, {converged} converged; "
              f"summary.parquet, summary.csv")
    if args.report:
        _report(args.out, None, None, args.quiet)
    return EXIT_OK if result.failed == 0 else EXIT_FAILURE


def _report(out: Path, x: str | None, y: str | None, quiet: bool) -> list[Path]:
    from impactpb.sweep.report import write_report

    written = write_report(out, x, y)
    if not quiet:
        print(f"{out}/figures: {', '.join(p.name for p in written)}")
    return written


def sweep_report_command(args: argparse.Namespace) -> int:
    """Run ``impactpb sweep-report``: write DIR/figures/*.png.

    Raises:
        InputError: DIR has no summary, or an axis is unknown (exit 2).
    """
    _report(args.sweep_dir, args.x, args.y, False)
    return EXIT_OK
