"""The reference-motion protocol ``q_r(s)`` of one cycle (eq. (8), ``docs/architecture.md``).

The desired motion of cycle ``i`` is ``q_d(t) = q_r(t − t_s(i−1))`` (eq. (8)), so a
reference is a function of the phase ``s`` since the latest impact. Anything with
``n``, ``period``, ``overrun`` and ``evaluate`` is one: the simulator and the condition
checks of this package need nothing more.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

__all__ = ["FloatArray", "Reference"]


@runtime_checkable
class Reference(Protocol):
    """A reference motion of one cycle, evaluated at phases ``s`` (``docs/architecture.md``).

    Attributes:
        n: Number of joints.
        period: Desired cycle time ``Td`` [s].
        overrun: ``Ts`` [s]: the reference is defined on ``0 ≤ s ≤ Td + Ts``.
    """

    n: int
    period: float
    overrun: float

    def evaluate(self, s: float | ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(q_r, q̇_r, q̈_r)`` at phase(s) ``s`` [s]: ``(n,)`` each, or ``(B, n)``."""
        ...
