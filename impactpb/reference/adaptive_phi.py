"""An online estimate of the impact map Φ from measured pre/post-impact velocities.

Structure. The impact map (6) is rank one away from the identity,

    Φ = I − (1 + e) M⁻¹Jnᵀ (Jn M⁻¹Jnᵀ)⁻¹ Jn = I + c aᵀ,
    a = Jnᵀ / |Jn|,   c = −(1 + e) M⁻¹Jnᵀ / (Jn M⁻¹Jnᵀ) · |Jn|,

so an impact changes the joint velocity along the single direction c, by an amount
proportional to the normal speed: ``Δq̇ = q̇⁺ − q̇⁻ = c (aᵀ q̇⁻)``. The unit row ``a`` is the
normal of the contact constraint in joint space: kinematics only, which the reference design
already has (the row space of its ``Φ(q_r(Td)) − I``). The direction and size ``c`` holds
what a model-free controller does not know: the mass matrix (through M⁻¹Jnᵀ) and the
restitution, ``aᵀc = −(1 + e)``, hence ``ê = −1 − aᵀĉ = n − 1 − trace Φ̂``.

Estimator. Each impact k gives the measured pair ``(q̇⁻_k, q̇⁺_k)``, the scalar regressor
``z_k = aᵀ q̇⁻_k`` (the normal speed, < 0 at every impact) and n equations
``Δq̇_k = c z_k``. Recursive least squares with forgetting factor λ minimises
``w₀ λᵏ |c − c₀|² + Σ_j λ^(k−j) |Δq̇_j − c z_j|²`` (c₀ from the initial Φ̂, w₀ its weight
[(rad/s)²]): with ``S_k = λ S_(k−1) + z_k²``, ``S_0 = w₀``,

    ĉ_k = ĉ_(k−1) + (z_k / S_k) (Δq̇_k − ĉ_(k−1) z_k).

The regressor is a scalar, so the "covariance" is the scalar ``1/S_k``.

Excitation. ``z_k`` is the normal impact speed, never zero at an impact: every impact is
informative and one impact identifies c (n equations, n unknowns). No persistent
excitation of the velocity direction is needed, unlike a full n × n regression of Φ.

Failure modes. (i) The model uses one fixed row ``a`` (at the designed posture
``q_r(Td)``); an impact far from that posture (the first cycles of a large initial error)
has another constraint normal, and its pair biases ĉ: forgetting (λ < 1) lets later
impacts, near the designed posture, wash it out. (ii) Velocity noise σ enters ĉ with a
standard deviation of about ``σ √((1 − λ)/(1 + λ)) / |z|``: slow impacts or a small λ
amplify it. (iii) A grazing impact (``|z|`` tiny) carries no information; pairs with
``|z| < min_speed`` are skipped. (iv) The estimate is not constrained to a physical e
(``ê`` may leave [0, 1] with noisy or biased data); :attr:`restitution` reports it as is,
:attr:`ImpactMapEstimator.phi` projects it onto [0, 1] along ĉ.
"""

from __future__ import annotations

import math

import numpy as np

from impactpb.errors import ConfigError
from impactpb.reference.protocol import FloatArray

__all__ = ["ImpactMapEstimator", "constraint_row"]


def constraint_row(phi: FloatArray) -> FloatArray:
    """The unit joint-space constraint normal ``a`` of a rank-one impact map ``Φ = I + c aᵀ``.

    Args:
        phi: An impact map ``(n, n)`` (e.g. the design's ``Φ(q_r(Td))``).

    Returns:
        ``a`` ``(n,)``, unit norm: the row space of ``Φ − I`` (its first right singular
        vector).

    Raises:
        ConfigError: ``Φ − I`` is zero (no impact direction).
    """
    p = np.asarray(phi, dtype=np.float64) - np.eye(phi.shape[0])
    _, sigma, vt = np.linalg.svd(p)
    if not sigma[0] > 1e-12:
        raise ConfigError("reference.phi_hat", "the initial Φ̂ equals the identity: no impact "
                                               "direction to adapt")
    a: FloatArray = vt[0]
    return a


class ImpactMapEstimator:
    """Recursive least squares with forgetting of ``Φ = I + c aᵀ`` (module docstring).

    Args:
        row: The constraint row ``a`` ``(n,)`` (normalised here).
        phi_initial: The initial guess ``Φ̂₀`` ``(n, n)``; ``c₀ = (Φ̂₀ − I) a``.
        forgetting: λ in (0, 1] [-].
        prior_weight: w₀ > 0, the weight of the guess as a squared normal speed [(rad/s)²].
        min_speed: Smallest ``|aᵀ q̇⁻|`` of a pair that is used [rad/s].

    Attributes:
        impacts: Pairs used so far.
        history: ``ê`` after each used pair [-].
    """

    def __init__(self, row: FloatArray, phi_initial: FloatArray, forgetting: float,
                 prior_weight: float, min_speed: float = 1e-6) -> None:
        a = np.asarray(row, dtype=np.float64).reshape(-1)
        norm = float(np.linalg.norm(a))
        if not (norm > 0.0 and math.isfinite(norm)):
            raise ConfigError("reference.phi_hat", "the constraint row must be nonzero")
        if not 0.0 < forgetting <= 1.0:
            raise ConfigError("reference.phi_hat.forgetting",
                              f"expected a value in (0, 1], got {forgetting}")
        if not (prior_weight > 0.0 and math.isfinite(prior_weight)):
            raise ConfigError("reference.phi_hat.prior_weight",
                              f"expected a number > 0 [(rad/s)²], got {prior_weight}")
        self.a = a / norm
        self.n = a.shape[0]
        phi0 = np.asarray(phi_initial, dtype=np.float64)
        self.c0: FloatArray = (phi0 - np.eye(self.n)) @ self.a
        self.forgetting, self.prior_weight, self.min_speed = forgetting, prior_weight, min_speed
        self.c = self.c0.copy()
        self._last_c = self.c0.copy()
        self.s = prior_weight
        self.impacts = 0
        self.history: list[float] = []

    def reset(self) -> None:
        """Back to the initial guess (a new run)."""
        self.c = self.c0.copy()
        self._last_c = self.c0.copy()
        self.s = self.prior_weight
        self.impacts = 0
        self.history = []

    def update(self, v_pre: FloatArray, v_post: FloatArray, weight: float = 1.0) -> bool:
        """One (weighted) RLS step with a measured impact pair.

        Args:
            v_pre: Joint velocity just before the impact ``(n,)`` [rad/s].
            v_post: Joint velocity just after it ``(n,)`` [rad/s].
            weight: Weight w in (0, 1] of the pair (``S_k = λ S_(k−1) + w z_k²``).

        Returns:
            Whether the pair was used (finite, ``|aᵀ q̇⁻| ≥ min_speed``, ``w > 0``).
        """
        vm, vp = np.asarray(v_pre, dtype=np.float64), np.asarray(v_post, dtype=np.float64)
        z = float(self.a @ vm)
        finite = bool(np.all(np.isfinite(vp)) and np.all(np.isfinite(vm)))
        if not (abs(z) >= self.min_speed and finite and weight > 0.0):
            return False
        self.s = self.forgetting * self.s + weight * z * z
        self.c = self.c + (weight * z / self.s) * ((vp - vm) - self.c * z)
        self.impacts += 1
        self.history.append(self.restitution)
        return True

    @property
    def phi_raw(self) -> FloatArray:
        """The least-squares estimate ``I + ĉ aᵀ`` ``(n, n)``, unprojected."""
        return np.eye(self.n) + np.outer(self.c, self.a)

    @property
    def phi(self) -> FloatArray:
        """The estimate ``Φ̂ = I + ĉ' aᵀ`` ``(n, n)`` projected onto a physical restitution.

        ``ĉ' = ĉ (1 + clip(ê, 0, 1)) / (1 + ê)`` keeps the direction of ĉ and puts ``ê``
        into [0, 1] (a restart velocity into the surface, ê < 0, or one gaining normal
        speed, ê > 1, is never planned); for ``ê ≤ −1`` (ĉ pointing the wrong way) the
        previous projected estimate is kept.
        """
        e = self.restitution
        if e <= -1.0 or not math.isfinite(e):
            return np.eye(self.n) + np.outer(self._last_c, self.a)
        c = self.c * ((1.0 + min(max(e, 0.0), 1.0)) / (1.0 + e))
        self._last_c = c
        return np.eye(self.n) + np.outer(c, self.a)

    @property
    def restitution(self) -> float:
        """The restitution implied by the estimate, ``ê = −1 − aᵀĉ`` [-]."""
        return float(-1.0 - self.a @ self.c)
