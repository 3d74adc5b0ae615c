"""The passivity-based feedback controller of eq. (20).

``τ = −K_v Δq̇ − K_p Δq`` with ``Δq = q − q_d`` and ``Δq̇ = q̇ − q̇_d`` (eq. (20)).
It needs no model parameter: only the measured state and the desired motion
``q_d(t) = q_r(t − t_s(i−1))`` of eq. (8). Vectorised over the batch axis: diagonal
gains are elementwise products, full gain matrices a single matrix product.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from impactpb.control.arguments import FloatArray, infer_joint_count, validate_torque_limit
from impactpb.control.base import BaseController
from impactpb.control.gains import Gain, validate_gain

__all__ = ["PassivityPD"]


class PassivityPD(BaseController):
    """PD feedback ``τ = −K_v Δq̇ − K_p Δq`` (eq. (20)); stateless.

    Attributes:
        n: Number of joints.
        kv: Velocity gain ``K_v`` [N·m·s/rad].
        kp: Position gain ``K_p`` [N·m/rad].
    """

    def __init__(
        self,
        kv: ArrayLike,
        kp: ArrayLike,
        n: int | None = None,
        *,
        prefix: str = "controller.",
        torque_limit: ArrayLike | None = None,
    ) -> None:
        """Create the controller.

        Args:
            kv: ``K_v`` [N·m·s/rad]: a scalar, ``(n,)`` diagonal or ``(n, n)`` matrix.
            kp: ``K_p`` [N·m/rad]: a scalar, ``(n,)`` diagonal or ``(n, n)`` matrix.
            n: Number of joints; inferred from the gains when ``None``.
            prefix: Field prefix of error messages (``controller.`` gives
                ``controller.kv: ...``).
            torque_limit: Saturation ``τ_max`` [N·m] of the commanded torque, one value
                or ``n`` (None: none, the paper).

        Raises:
            ConfigError: If a gain has the wrong size, is not finite, or is not
                positive semidefinite (see :func:`impactpb.control.gains.validate_gain`).
        """
        self.n = infer_joint_count({"kv": kv, "kp": kp}, n, prefix)
        self.kv: Gain = validate_gain(kv, "kv", self.n, prefix)
        self.kp: Gain = validate_gain(kp, "kp", self.n, prefix)
        self.torque_limit = validate_torque_limit(torque_limit, self.n, prefix)
        # −K (diagonal gains): −(K_v Δq̇ + K_p Δq) = (−K_v) Δq̇ + (−K_p) Δq exactly in IEEE
        # arithmetic (negation is exact, a + b = b + a), two operations fewer per call; as
        # (1, n) rows, which numpy applies to a (1, n) state without its (slower)
        # broadcasting loop
        self._neg: tuple[FloatArray, FloatArray] | None = None
        if self.kv.diagonal is not None and self.kp.diagonal is not None:
            self._neg = (-self.kv.diagonal[None, :], -self.kp.diagonal[None, :])

    def _torque(
        self,
        s: FloatArray,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        out: FloatArray | None = None,
    ) -> FloatArray:
        """Eq. (20) on checked float64 arrays; the phases ``s`` are unused."""
        neg = self._neg
        if neg is None:
            tau_full = self.feedback(q - q_d, v - v_d)
            if out is None:
                return tau_full
            out[...] = tau_full
            return out
        tau = np.subtract(v, v_d, out=out)
        tau *= neg[0]
        dq = np.subtract(q, q_d)
        dq *= neg[1]
        tau += dq
        return tau

    def feedback_into(
        self, dq: FloatArray, dv: FloatArray, out: FloatArray | None = None
    ) -> FloatArray:
        """:meth:`feedback` of float64 errors ``(B, n)``, into ``out`` when given.

        Args:
            dq: Position errors ``Δq`` [rad].
            dv: Velocity errors ``Δq̇`` [rad/s].
            out: Optional array that receives the torque [N·m].

        Returns:
            ``−K_v Δq̇ − K_p Δq`` [N·m] (``out`` when given).
        """
        neg = self._neg
        if neg is None:
            tau_full = self.feedback(dq, dv)
            if out is None:
                return tau_full
            out[...] = tau_full
            return out
        tau = np.multiply(dv, neg[0], out=out)
        tau += np.multiply(dq, neg[1])
        return tau

    def feedback(self, dq: FloatArray, dv: FloatArray) -> FloatArray:
        """``−K_v Δq̇ − K_p Δq`` for errors of shape ``(..., n)`` (eq. (20)).

        Args:
            dq: Position errors ``Δq = q − q_d`` [rad].
            dv: Velocity errors ``Δq̇ = q̇ − q̇_d`` [rad/s].

        Returns:
            The feedback torque [N·m], same shape as the errors.
        """
        tau = self.kv.apply(np.asarray(dv, dtype=np.float64))
        tau += self.kp.apply(np.asarray(dq, dtype=np.float64))
        np.negative(tau, out=tau)
        return tau

    def __repr__(self) -> str:
        return f"PassivityPD(kv={self.kv.matrix.tolist()}, kp={self.kp.matrix.tolist()})"
