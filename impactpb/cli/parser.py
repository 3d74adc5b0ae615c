"""The argument parser of the ``impactpb`` command: one small function per subcommand.

Usage errors are :class:`~impactpb.errors.InputError` (one ``error:`` line, exit code 2).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from impactpb.cli.check import check_command
from impactpb.cli.listings import configs_command, robots_command
from impactpb.cli.run import run_command
from impactpb.cli.sweep import add_sweep_commands
from impactpb.cli.view import view_command
from impactpb.errors import InputError

__all__ = ["COMMANDS", "build_parser"]

COMMANDS = ("run", "check", "configs", "robots", "view", "sweep", "sweep-report")
"""The subcommands, in the order of ``impactpb --help``."""

_CONFIG_HELP = ("experiment config: a YAML file, or the name of a shipped config "
                "(see `impactpb configs`)")


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one ``error:`` line and exit code 2."""

    def error(self, message: str) -> Any:
        """Report a usage error as an InputError (argparse's contract: does not return)."""
        raise InputError(f"{self.prog}: {message} (see {self.prog} --help)")


if TYPE_CHECKING:  # pragma: no cover - typing only
    from typing import TypeAlias

    _Subparsers: TypeAlias = argparse._SubParsersAction[_Parser]


def _add_overrides(parser: argparse.ArgumentParser, help_text: str) -> None:
    """The repeatable ``--set KEY=VALUE`` config override."""
    parser.add_argument("--set", dest="overrides", metavar="KEY=VALUE", action="append",
                        default=[], help=help_text)


def _add_run(sub: _Subparsers, common: _Parser) -> None:
    """``impactpb run CONFIG [--out DIR] [--set ...] [--html] [--no-figures] ...``."""
    run = sub.add_parser(
        "run", parents=[common], help="run an experiment and write its outputs",
        description="Simulate CONFIG and write DIR/config.yaml, trajectory.npz, "
        "metrics.json, figures/*.png (and scene.html with --html).",
    )
    run.add_argument("config", metavar="CONFIG", help=_CONFIG_HELP)
    run.add_argument("--out", metavar="DIR", type=Path, default=None,
                     help="output directory (default: runs/<config name>)")
    _add_overrides(run, "override a config value, e.g. --set sim.duration=5 "
                   "or --set controller.kv=[5,2] (repeatable)")
    run.add_argument("--html", action="store_true",
                     help="also write DIR/scene.html (self-contained 3D animation)")
    run.add_argument("--no-figures", action="store_true", help="do not write DIR/figures")
    run.add_argument("--overwrite", action="store_true",
                     help="write DIR even while another run holds its lock (the last to "
                          "finish wins; each result stays whole)")
    run.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    run.add_argument("--viz", action="store_true",
                     help="watch the run live in a meshcat viewer")
    run.set_defaults(func=run_command)


def _add_check(sub: _Subparsers, common: _Parser) -> None:
    """``impactpb check CONFIG [--set ...]``."""
    check = sub.add_parser(
        "check", parents=[common], help="validate a config and design its reference",
        description="Validate CONFIG, load the robot and design the reference without "
        "simulating; print the reference conditions and the initial state's feasibility.",
    )
    check.add_argument("config", metavar="CONFIG", help=_CONFIG_HELP)
    _add_overrides(check, "override a config value (repeatable)")
    check.set_defaults(func=check_command)


def _add_configs(sub: _Subparsers, common: _Parser) -> None:
    """``impactpb configs``."""
    configs = sub.add_parser(
        "configs", parents=[common], help="list the configs shipped with impactpb",
        description="List the experiment configs shipped with the package; `impactpb run "
        "NAME` runs one by name.",
    )
    configs.set_defaults(func=configs_command)


def _add_robots(sub: _Subparsers, common: _Parser) -> None:
    """``impactpb robots``."""
    robots = sub.add_parser(
        "robots", parents=[common], help="list the loadable example-robot-data arms",
        description="List the example-robot-data arms impactpb can load, with their "
        "number of joints and tip frames.",
    )
    robots.set_defaults(func=robots_command)


def _add_view(sub: _Subparsers, common: _Parser) -> None:
    """``impactpb view RUN_DIR [--speed X] [--delay S] [--loop]``."""
    view = sub.add_parser(
        "view", parents=[common], help="replay a saved run in a live meshcat viewer",
        description="Replay RUN_DIR (written by `impactpb run`) in a meshcat viewer in "
        "the browser; prints the URL.",
    )
    view.add_argument("run_dir", metavar="RUN_DIR", type=Path, help="a run directory")
    view.add_argument("--speed", type=float, default=1.0,
                      help="playback speed relative to real time (default 1)")
    view.add_argument("--delay", type=float, default=3.0,
                      help="seconds to wait after printing the URL before the replay starts "
                      "(default 3)")
    view.add_argument("--loop", action="store_true", help="replay until interrupted")
    view.set_defaults(func=view_command)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``impactpb`` command (``--debug`` on every level)."""
    from impactpb import __version__

    common = _Parser(add_help=False)
    common.add_argument(
        "--debug", action="store_true", help="show the traceback of an error"
    )
    parser = _Parser(
        prog="impactpb",
        description="Periodic robot motions with impacts: hybrid simulation and "
        "passivity-based control (Uemura & Kawamura).",
        parents=[common],
    )
    parser.add_argument("--version", action="version", version=f"impactpb {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for add in (_add_run, _add_check, _add_configs, _add_robots, _add_view,
                add_sweep_commands):
        add(sub, common)
    return parser
