"""The live progress line of a sweep: points done / failed / running, and the ETA.

On a terminal the line is rewritten in place (at most 4 times a second); elsewhere (a log
file, a pipe) one line is printed at most every 10 s, and the last at the end.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["SweepProgress"]


class SweepProgress:
    """Counts the points of a sweep as they complete and shows one status line.

    Args:
        total: Points of the sweep.
        already: Points complete before this run started (resumed).
        stream: Where to write (default stderr); None shows nothing.
    """

    def __init__(self, total: int, already: int = 0, stream: TextIO | None = None,
                 enabled: bool = True) -> None:
        self.total = total
        self.already = already
        self.done = 0
        self.failed = 0
        self.running = 0
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._start = time.monotonic()
        self._last = 0.0

    def add(self, statuses: list[str]) -> None:
        """Count finished points by their status (``ok`` or a failure)."""
        self.done += len(statuses)
        self.failed += sum(1 for s in statuses if s != "ok")

    def line(self) -> str:
        """The status line: ``sweep: 40/64 done (3 failed), 2 running, 12 s left``."""
        finished = self.already + self.done
        elapsed = time.monotonic() - self._start
        left = self.total - finished
        eta = "?" if self.done == 0 else f"{elapsed / self.done * left:.0f} s"
        return (f"sweep: {finished}/{self.total} done ({self.failed} failed), "
                f"{self.running} running, ETA {eta}, {elapsed:.0f} s elapsed")

    def show(self, force: bool = False) -> None:
        """Write the line if it is time to (or ``force``)."""
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now - self._last < (0.25 if self._tty else 10.0):
            return
        self._last = now
        if self._tty:
            self.stream.write("\r\033[K" + self.line())
        else:
            self.stream.write(self.line() + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Write the final line."""
        self.running = 0
        self.show(force=True)
        if self.enabled and self._tty:
            self.stream.write("\n")
            self.stream.flush()
