"""The condition constants of eqs. (13)-(14) and the window ``Td − Ts < t < Td + Ts``.

Both conditions of Section II-E bound a ratio over the phases of that window (clipped
to ``t > 0``): :class:`ConditionConstant` is an estimated supremum and where it is
attained.

Norms: the paper writes ``‖x‖ = xᵀx`` (the *squared* Euclidean norm) in (13). The
constants here are computed with the Euclidean norm; for the squared "norm" the
ratios, hence the constants, are their squares (``c**2``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from impactpb.reference.protocol import FloatArray, Reference

__all__ = ["ConditionConstant", "condition_window", "window_phases"]


@dataclass(frozen=True)
class ConditionConstant:
    """An estimated condition constant.

    Attributes:
        value: The constant (Euclidean norm); ``inf`` if unbounded.
        phase: Phase ``t`` where the supremum is attained [s].
        q_f: For ``c_wmax``, the surface configuration attaining it ``(n,)`` [rad], or
            ``None`` (for ``c_v``, or when the supremum is the ``t → Td`` limit).
        evaluations: Number of ratio evaluations used.
    """

    value: float
    phase: float
    q_f: FloatArray | None
    evaluations: int


def condition_window(reference: Reference) -> tuple[float, float, float]:
    """``(Td, max(Td − Ts, 0), Td + Ts)`` [s]: the impact phase and the window ends."""
    td, ts = float(reference.period), float(reference.overrun)
    return td, max(td - ts, 0.0), td + ts


def window_phases(reference: Reference, count: int) -> FloatArray:
    """``count`` equally spaced phases of the closed window, ``Td`` itself left out [s]."""
    td, lo, hi = condition_window(reference)
    t = np.linspace(lo, hi, int(count))
    return t[np.abs(t - td) > 1e-9 * max(td, 1.0)]
