"""Golden-section search: the refinement step of the condition checks and constants."""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["golden_max"]


def golden_max(fun: Callable[[float], float], a: float, b: float, iters: int = 60) -> tuple[
        float, float]:
    """Maximise a unimodal ``fun`` on ``[a, b]`` by golden-section search.

    Args:
        fun: The function of one variable.
        a: Left end of the bracket.
        b: Right end of the bracket.
        iters: Iterations (the bracket shrinks by 0.618 each).

    Returns:
        ``(x, fun(x))`` at the best point evaluated.
    """
    r = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - r * (b - a), a + r * (b - a)
    fc, fd = fun(c), fun(d)
    for _ in range(iters):
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - r * (b - a)
            fc = fun(c)
        else:
            a, c, fc = c, d, fd
            d = a + r * (b - a)
            fd = fun(d)
    return (c, fc) if fc >= fd else (d, fd)
