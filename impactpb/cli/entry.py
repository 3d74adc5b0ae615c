"""The entry point of the ``impactpb`` command: parse, dispatch, map errors to exit codes."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from impactpb.cli.exit_codes import EXIT_BAD_INPUT, EXIT_OK, exit_code_for, print_error
from impactpb.cli.parser import COMMANDS, build_parser
from impactpb.errors import InputError

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``impactpb`` command line.

    Args:
        argv: Arguments without the program name; default ``sys.argv[1:]``.

    Returns:
        The exit code: 0 ok, 1 simulation failure or internal error, 2 bad input,
        130 / 143 interrupted by SIGINT / SIGTERM.
    """
    args_list = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args_list
    parser = build_parser()
    try:
        args = parser.parse_args(args_list)
    except InputError as err:
        print_error(str(err))
        return EXIT_BAD_INPUT
    except SystemExit as exc:  # --help, --version
        return int(exc.code) if isinstance(exc.code, int) else EXIT_OK
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        print_error(f"a command is required ({', '.join(COMMANDS)})")
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args))
    except (Exception, KeyboardInterrupt) as err:
        return exit_code_for(err, debug)
