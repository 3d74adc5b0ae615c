"""Exit codes of the ``impactpb`` command, and the one-line ``error:`` report.

0 success; 2 bad input (any :class:`~impactpb.errors.InputError`), reported as one line
``error: <message>`` on stderr without a traceback unless ``--debug``; 1 a simulation
failure or an internal error; 130 / 143 interrupted by SIGINT / SIGTERM.
"""

from __future__ import annotations

import os
import sys
import traceback
from typing import TextIO

from impactpb.errors import ImpactPBError, InputError, Terminated

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_FAILURE",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_TERMINATED",
    "exit_code_for",
    "print_error",
]

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
"""Stopped by SIGINT (Ctrl-C): 128 + 2."""
EXIT_TERMINATED = 143
"""Stopped by SIGTERM: 128 + 15."""


def print_error(message: str, stream: TextIO | None = None) -> None:
    """Print one ``error:`` line (newlines folded) on ``stream``, default stderr."""
    text = " ".join(str(message).split())
    print(f"error: {text}", file=stream or sys.stderr)


def exit_code_for(err: BaseException, debug: bool) -> int:
    """Report an error a command raised and return the exit code it stands for.

    Call from the ``except`` block that caught ``err``.

    Args:
        err: The exception (an ``Exception`` or a ``KeyboardInterrupt``).
        debug: Also print the traceback (``--debug``).

    Returns:
        2 bad input, 1 other impactpb errors and internal errors, 130 / 143 interrupted,
        0 for a reader that went away (``impactpb configs | head``).
    """
    if isinstance(err, ImpactPBError):
        if debug:
            traceback.print_exc()
        print_error(str(err))
        return EXIT_BAD_INPUT if isinstance(err, InputError) else EXIT_FAILURE
    if isinstance(err, KeyboardInterrupt):
        print_error("interrupted")
        return EXIT_TERMINATED if isinstance(err, Terminated) else EXIT_INTERRUPTED
    if isinstance(err, BrokenPipeError):  # the reader went away: not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - Python flushes stdout at exit
        return EXIT_OK
    # a bug: say so in one line, full traceback with --debug
    if debug:
        traceback.print_exc()
    print_error(f"internal error: {type(err).__name__}: {err} (rerun with --debug for the "
                "traceback, and please report it)")
    return EXIT_FAILURE
