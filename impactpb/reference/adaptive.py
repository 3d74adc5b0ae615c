"""The cubic reference of Section V with an adaptive Φ̂ in its restart condition (12).

``reference.phi_hat: adaptive``: the reference starts as the designed cubic (its Φ̂₀ from
the design's assumed restitution ``impact.restitution``) and, at every impact, hands the
measured ``(q̇⁻, q̇⁺)`` to an :class:`~impactpb.reference.adaptive_phi.ImpactMapEstimator`;
the cycle that this impact starts uses the redesigned cubic with the restart velocity

    q̇_r(0) = Φ̂ q̇_r(Td)                                                       (12)

and the same ``q_r(0) = q_r(Td)`` and ``q̇_r(Td)`` (eqs. (10)-(11) do not depend on Φ̂). The
coefficients change only at a cycle start, when the phase restarts (eq. (8)). Each robot of a
batch has its own estimator and cubic. No model is used after the design: the estimator
needs only the constraint row of the design's Φ (see :mod:`~.adaptive_phi`). The design's
checks (free flight on (0, Td), c_v (14), c_wmax (13)) hold for Φ̂₀; the redesigned cubics
are not re-checked (a grossly wrong estimate can aim the restart into the surface).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from impactpb.reference.adaptive_phi import ImpactMapEstimator, constraint_row
from impactpb.reference.cubic import CubicImpactReference
from impactpb.reference.protocol import FloatArray

__all__ = ["AdaptiveCubicReference"]


class AdaptiveCubicReference:
    """A :class:`CubicImpactReference` whose Φ̂ of eq. (12) is estimated online.

    Args:
        base: The designed cubic (its ``v_post = Φ̂₀ v_pre``).
        phi_initial: Φ̂₀ ``(n, n)``, the design's estimate.
        phi_model: The design's Φ(q_r(Td)) ``(n, n)``, for the constraint row only.
        forgetting: RLS forgetting factor λ in (0, 1] [-].
        prior_weight: Weight of Φ̂₀ as a squared normal speed [(rad/s)²].
        posture_scale: Distance of an impact posture from ``q_r(Td)`` [rad] at which its
            pair's weight has fallen to 1/e (:meth:`pair_weight`); None: all pairs weigh 1.

    Attributes:
        n, period, overrun, duration: As the base cubic.
        base: The designed cubic.
        estimators: One :class:`ImpactMapEstimator` per robot of the current run.
        cubics: The current cubic of each robot.
        phi_history: Per robot, Φ̂ ``(n, n)`` used by each cycle, the first one Φ̂₀.
    """

    def __init__(self, base: CubicImpactReference, phi_initial: ArrayLike, phi_model: ArrayLike,
                 forgetting: float = 0.5, prior_weight: float = 1e-3,
                 posture_scale: float | None = 0.05) -> None:
        self.base = base
        self.n, self.period, self.overrun = base.n, base.period, base.overrun
        self.duration = base.duration
        self.phi_initial = np.array(phi_initial, dtype=np.float64)
        self.row = constraint_row(np.asarray(phi_model, dtype=np.float64))
        self.forgetting, self.prior_weight = float(forgetting), float(prior_weight)
        self.posture_scale = posture_scale
        ImpactMapEstimator(self.row, self.phi_initial, self.forgetting, self.prior_weight)
        self.estimators: list[ImpactMapEstimator] = []
        self.cubics: list[CubicImpactReference] = []
        self.phi_history: list[list[FloatArray]] = []
        self.start(1)

    def start(self, batch_size: int) -> None:
        """A new run of ``batch_size`` robots: every robot back to Φ̂₀ and the base cubic."""
        self.estimators = [
            ImpactMapEstimator(self.row, self.phi_initial, self.forgetting, self.prior_weight)
            for _ in range(batch_size)
        ]
        self.cubics = [self.base] * batch_size
        self.phi_history = [[self.phi_initial.copy()] for _ in range(batch_size)]

    def pair_weight(self, cycle: float, q: FloatArray) -> float:
        """Weight of the pair of an impact at posture ``q`` [rad] ending a ``cycle`` [s].

        0 for a cycle outside ``(Td − Ts, Td + Ts)`` (assumption (19): a bounce, not the
        impact the reference plans), else ``exp(−(|q − q_r(Td)| / posture_scale)²)``: the
        estimator's constraint row is the designed posture's, and an impact far from it has
        another one (failure mode (i) of :mod:`~.adaptive_phi`).
        """
        if not abs(cycle - self.period) < self.overrun:
            return 0.0
        if self.posture_scale is None:
            return 1.0
        d = float(np.linalg.norm(np.asarray(q, dtype=np.float64) - self.base.q_impact))
        return math.exp(-((d / self.posture_scale) ** 2))

    def observe_impact(self, robot: int, cycle: float, q: FloatArray, v_pre: FloatArray,
                       v_post: FloatArray) -> None:
        """Robot ``robot`` hit the surface after ``cycle`` [s] at posture ``q`` [rad].

        ``q`` and the velocities ``v_pre``, ``v_post`` [rad/s] are measured. Updates the
        robot's estimate (the pair weighted by :meth:`pair_weight`) and redesigns its cubic
        for the cycle this impact starts.
        """
        est = self.estimators[robot]
        if not est.update(v_pre, v_post, self.pair_weight(cycle, q)):
            return
        phi = est.phi
        b = self.base
        self.cubics[robot] = CubicImpactReference(
            b.q_impact, phi @ b.v_pre, b.v_pre, b.period, b.overrun
        )
        self.phi_history[robot].append(phi)

    @property
    def restitution_estimates(self) -> list[float]:
        """The current ``ê`` of each robot [-]."""
        return [e.restitution for e in self.estimators]

    def evaluate(self, s: float | ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(q_r, q̇_r, q̈_r)`` at phase(s) ``s`` [s], robot k's row on robot k's cubic.

        A float (or a single phase) is robot 0's; an array ``(B,)`` is one phase per robot.
        """
        arr = np.asarray(s, dtype=np.float64)
        first = self.cubics[0]
        if arr.ndim == 0 or arr.shape[0] <= 1 or all(c is first for c in self.cubics):
            return first.evaluate(s)
        q, v, a = (np.empty((arr.shape[0], self.n)) for _ in range(3))
        for cubic in {id(c): c for c in self.cubics}.values():
            rows = np.array([k for k, c in enumerate(self.cubics) if c is cubic])
            qc, vc, ac = cubic.evaluate(arr[rows])
            q[rows], v[rows], a[rows] = qc, vc, ac
        return q, v, a

    def __repr__(self) -> str:
        return (f"AdaptiveCubicReference(n={self.n}, period={self.period:g}, "
                f"forgetting={self.forgetting:g}, e_hat={self.restitution_estimates})")
