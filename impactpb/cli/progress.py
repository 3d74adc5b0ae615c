"""The progress bar of ``impactpb run``: simulated time, and the impacts so far."""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

__all__ = ["ProgressBar", "chain"]


class ProgressBar:
    """tqdm progress bar over simulated time, with the impacts so far (on stderr)."""

    def __init__(self, duration: float) -> None:
        from tqdm import tqdm

        self._bar = tqdm(
            total=duration, unit="s", file=sys.stderr, dynamic_ncols=True, leave=False,
            bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} s sim [{elapsed}<{remaining}"
                       "{postfix}]",
        )
        self._impacts = -1

    def __call__(self, t: float, impacts: Any = None, *args: Any, **kwargs: Any) -> None:
        """Advance to simulated time ``t`` [s]; ``impacts`` so far (int or per robot)."""
        if impacts is not None:
            k = int(np.sum(impacts))
            if k != self._impacts:
                self._impacts = k
                self._bar.set_postfix_str(f"{k} impacts", refresh=False)
        target = min(float(t), float(self._bar.total))
        self._bar.update(target - float(self._bar.n))  # redraws at most every 0.1 s

    def close(self) -> None:
        """Draw the final state and remove the bar."""
        self._bar.refresh()
        self._bar.close()


def chain(*callbacks: Any) -> Any:
    """One progress callback that calls each of ``callbacks`` (None entries skipped)."""
    active = [c for c in callbacks if c is not None]

    def call(*a: Any, **k: Any) -> None:
        for c in active:
            c(*a, **k)

    return call
