"""Reusable memory for batch logs: the simulator's caching allocator.

A 1024-robot batch logs ~115 MB per simulated second (14 float64 per robot and tick at
1 kHz for the 2-link arm). Writing a fresh page costs a page fault; on a virtual machine
that hands freed memory back to its host (this project's CI machines do) a fault costs
~10 µs per 4 KiB page, a fifth of the whole run. A sweep runs ``simulate`` again and
again, so the log memory of a finished run is kept and handed to the next one, already
mapped: the idea of PyTorch's caching allocator.

Safety: the trajectory's arrays are numpy views of an :class:`LogArenas` arena (their
``base``), so an arena is reused only once nothing but the cache refers to it
(``sys.getrefcount``; a view of a view still refers to the arena). A trajectory the user
keeps keeps its arena busy; copies (``np.array``, ``Trajectory.save``/``load``) do not.

Memory held: the cached arenas total at most :data:`CACHE_BYTES` (6 GB, at most a quarter
of the RAM; the largest free ones are released first when a new arena would exceed it);
:func:`clear_log_cache` releases every free arena now.
"""

from __future__ import annotations

import math
import os
import sys
import threading

import numpy as np
from numpy.typing import NDArray

__all__ = ["CACHE_BYTES", "LogArenas", "clear_log_cache", "log_arenas"]

def _physical_memory() -> float:
    """Physical memory of the machine [bytes] (inf when unknown)."""
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):  # pragma: no cover - not POSIX
        return math.inf


#: Largest total size [bytes] of the arenas the cache keeps (busy and free): 6 GB, at
#: most a quarter of the physical memory.
CACHE_BYTES = min(6e9, 0.25 * _physical_memory())
#: Alignment of every carved array [bytes] (cache line).
_ALIGN = 64


class LogArenas:
    """A cache of large byte arenas for batch logs (see the module docstring).

    Args:
        cap: Largest total size of the cached arenas [bytes].
    """

    def __init__(self, cap: float = CACHE_BYTES) -> None:
        self.cap = float(cap)
        self._arenas: list[NDArray[np.uint8]] = []
        self._lock = threading.Lock()
        #: how many :meth:`take` calls reused an arena / allocated one
        self.reused = 0
        self.allocated = 0

    def _is_free(self, i: int) -> bool:
        # references: the list entry and getrefcount's argument; any view adds one
        return sys.getrefcount(self._arenas[i]) <= 2

    @property
    def cached_bytes(self) -> int:
        """Total size of the cached arenas [bytes]."""
        return sum(int(a.nbytes) for a in self._arenas)

    def free_bytes(self) -> int:
        """Total size of the cached arenas no trajectory uses [bytes]."""
        with self._lock:
            return sum(int(self._arenas[i].nbytes) for i in range(len(self._arenas))
                       if self._is_free(i))

    def take(self, nbytes: int) -> NDArray[np.uint8]:
        """An arena of at least ``nbytes`` bytes that nothing else uses.

        The smallest free cached arena that fits, else a new one (cached when the cap
        allows, after releasing free arenas that do not fit, largest first).
        """
        need = int(nbytes)
        with self._lock:
            best = -1
            for i in range(len(self._arenas)):
                size = self._arenas[i].nbytes
                if self._is_free(i) and size >= need and (
                    best < 0 or size < self._arenas[best].nbytes
                ):
                    best = i
            if best >= 0:
                self.reused += 1
                return self._arenas[best]
            free = sorted((i for i in range(len(self._arenas)) if self._is_free(i)),
                          key=lambda i: -self._arenas[i].nbytes)
            total = self.cached_bytes
            drop = set()
            for i in free:
                if total + need <= self.cap:
                    break
                drop.add(i)
                total -= int(self._arenas[i].nbytes)
            self._arenas = [a for i, a in enumerate(self._arenas) if i not in drop]
            arena = np.empty(need, dtype=np.uint8)
            self.allocated += 1
            if total + need <= self.cap:
                self._arenas.append(arena)
            return arena

    def clear(self) -> int:
        """Release every free arena; returns the bytes released."""
        with self._lock:
            keep, released = [], 0
            for i in range(len(self._arenas)):
                if self._is_free(i):
                    released += int(self._arenas[i].nbytes)
                else:
                    keep.append(self._arenas[i])
            self._arenas = keep
            return released


Layout = list[tuple[tuple[int, ...], type]]


Span = tuple[int, int, tuple[int, ...], "np.dtype[np.generic]"]


def _spans(shapes: Layout) -> tuple[list[Span], int]:
    """Each array's ``(offset, size [bytes], shape, dtype)``, and the bytes of the layout.

    Offsets are 64-byte aligned.
    """
    spans: list[Span] = []
    offset = 0
    for shape, dtype in shapes:
        dt = np.dtype(dtype)
        size = int(np.prod(shape, dtype=np.int64)) * dt.itemsize
        spans.append((offset, size, shape, dt))
        offset += -(-size // _ALIGN) * _ALIGN
    return spans, offset


def carve_size(shapes: Layout) -> int:
    """Bytes :func:`carve` needs for ``shapes``."""
    return _spans(shapes)[1]


def carve(arena: NDArray[np.uint8], shapes: Layout) -> list[NDArray[np.generic]]:
    """C-contiguous arrays of the given ``(shape, dtype)`` laid out in ``arena`` (views).

    Raises:
        ValueError: The arena is too small (see :func:`carve_size`).
    """
    out: list[NDArray[np.generic]] = []
    for offset, size, shape, dt in _spans(shapes)[0]:
        if offset + size > arena.nbytes:
            raise ValueError("arena too small for the log")
        out.append(arena[offset : offset + size].view(dt).reshape(shape))
    return out


_ARENAS = LogArenas()


def log_arenas() -> LogArenas:
    """The process-wide cache the simulator's batch logs use."""
    return _ARENAS


def clear_log_cache() -> int:
    """Release the cached batch-log memory no trajectory uses; returns the bytes freed."""
    return _ARENAS.clear()
