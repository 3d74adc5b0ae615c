"""The passive controller ``τ = 0`` (config ``controller: {type: none}``)."""

from __future__ import annotations

import numpy as np

from impactpb.control.arguments import FloatArray, check_joint_count
from impactpb.control.base import BaseController, StateArrays
from impactpb.errors import ConfigError

__all__ = ["ZeroTorque"]


class ZeroTorque(BaseController):
    """The passive controller ``τ = 0``; stateless.

    Attributes:
        n: Number of joints.
    """

    def __init__(self, n: int) -> None:
        """Create the controller.

        Args:
            n: Number of joints.

        Raises:
            ConfigError: If ``n`` is not a positive integer.
        """
        self.n = check_joint_count(n)

    def _checked_state(
        self, s: FloatArray, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> StateArrays:
        """Only ``q`` ``(B, n)`` is checked: the desired motion is unused (may be NaN)."""
        q_a = np.asarray(q)
        if q_a.ndim != 2 or q_a.shape[1] != self.n:
            raise ConfigError("torque.q", f"expected shape (B, {self.n}), got {q_a.shape}")
        return s, q_a, v, q_d, v_d

    def _torque(
        self,
        s: FloatArray,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        out: FloatArray | None = None,
    ) -> FloatArray:
        """Zeros of the shape of ``q`` ``(B, n)`` [N·m] (into ``out`` when given)."""
        if out is not None:
            out[...] = 0.0
            return out
        return np.zeros(q.shape, dtype=np.float64)

    def __repr__(self) -> str:
        return f"ZeroTorque(n={self.n})"
