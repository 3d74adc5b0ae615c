"""SIGTERM handling of the long-running commands (``run``, ``view``).

While a command runs inside :func:`sigterm_interrupts`, SIGTERM raises
:class:`~impactpb.errors.Terminated` (a ``KeyboardInterrupt``), so that it stops the
simulation or the replay like Ctrl-C: the partial run is saved, the viewer stops its
meshcat server, and the command exits 143.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator
from types import FrameType

from impactpb.errors import Terminated

__all__ = ["sigterm_interrupts"]


def _terminate(signum: int, frame: FrameType | None) -> None:
    """The SIGTERM handler: raise :class:`~impactpb.errors.Terminated`."""
    raise Terminated()


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """Make SIGTERM raise ``Terminated`` inside the block; restore the previous handler."""
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
