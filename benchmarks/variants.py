"""Case (b): ``B`` variants of the paper experiment (random gains and initial errors).

``impactpb.control.PassivityPD`` holds one gain for the whole batch, so the variants use
:class:`PerRobotPD`, the same eq. (20) with a diagonal gain per batch row. It satisfies the
``impactpb.control.Controller`` protocol (model-free: numpy only) and costs what the
package's diagonal PD costs: two elementwise products and a sum per tick.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import paper_setup as paper
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

GAIN_SCALE = (0.5, 2.0)  # gains: paper gains × U(GAIN_SCALE), per robot and joint
ERROR_SCALE = (0.5, 1.5)  # Δq(0), Δq̇(0): paper errors × U(ERROR_SCALE)


class PerRobotPD:
    """``τ_b = −K_v,b Δq̇_b − K_p,b Δq_b`` (eq. (20)) with diagonal gains per robot ``b``.

    Attributes:
        n: Number of joints.
        kv: ``(B, n)`` velocity gains [N·m·s/rad].
        kp: ``(B, n)`` position gains [N·m/rad].
    """

    def __init__(self, kv: FloatArray, kp: FloatArray) -> None:
        """Store ``(B, n)`` diagonal gains (non-negative)."""
        kv = np.array(kv, dtype=np.float64, ndmin=2)
        kp = np.array(kp, dtype=np.float64, ndmin=2)
        if kv.shape != kp.shape or np.any(kv < 0) or np.any(kp < 0):
            raise ValueError("kv and kp must be non-negative arrays of the same (B, n) shape")
        self.kv, self.kp = kv, kp
        self.n = int(kv.shape[1])

    def reset(self, batch_size: int) -> None:
        """Check the batch size matches the gains."""
        if batch_size != self.kv.shape[0]:
            raise ValueError(f"gains are for {self.kv.shape[0]} robots, got {batch_size}")

    def torque(
        self, s: FloatArray, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> FloatArray:
        """Eq. (20) row by row; inputs ``(B, n)``, output ``(B, n)`` [N·m]."""
        tau = self.kv * (v - v_d)
        tau += self.kp * (q - q_d)
        np.negative(tau, out=tau)
        return tau

    def end_cycle(self, robots: NDArray[np.integer[Any]], cycle_time: FloatArray) -> None:
        """Stateless: nothing to record."""


@dataclass(frozen=True)
class Variants:
    """The random part of case (b).

    Attributes:
        kv: ``(B, n)`` [N·m·s/rad].
        kp: ``(B, n)`` [N·m/rad].
        dq: ``(B, n)`` initial position errors [rad].
        ddq: ``(B, n)`` initial velocity errors [rad/s].
    """

    kv: FloatArray
    kp: FloatArray
    dq: FloatArray
    ddq: FloatArray


def make_variants(batch: int, seed: int = 0) -> Variants:
    """Random gains and initial errors around the paper's (reproducible with ``seed``).

    All errors keep the paper's sign, so every initial tip is outside the wall
    (``f_wall > 0.17 m`` for the 2-link at the smallest scale).
    """
    rng = np.random.default_rng(seed)
    n = len(paper.KV)

    def scale(base: tuple[float, ...], lo_hi: tuple[float, float]) -> FloatArray:
        return np.array(base) * rng.uniform(*lo_hi, size=(batch, n))

    return Variants(
        kv=scale(paper.KV, GAIN_SCALE),
        kp=scale(paper.KP, GAIN_SCALE),
        dq=scale(paper.DQ0, ERROR_SCALE),
        ddq=scale(paper.DDQ0, ERROR_SCALE),
    )
