"""The impact map Φ(q) of eq. (6) and the energy bookkeeping of eq. (7).

At an impact the tip is on the surface (eq. (4)), q is continuous (eq. (5)) and the joint
velocity jumps, ``q̇⁺ = Φ(q) q̇⁻`` (eq. (6)), with the frictionless Newton-restitution law on
the normal tip velocity::

    Jn(q) = n(x(q))ᵀ J(q)                         (1, n)  normal Jacobian [m/rad]
    Φ(q)  = I − (1 + e) M⁻¹Jnᵀ (Jn M⁻¹Jnᵀ)⁻¹ Jn     (n, n)

so that ``Jn q̇⁺ = −e Jn q̇⁻`` and the M-orthogonal (tangential) part of q̇ is unchanged:
``wᵀ M q̇⁺ = wᵀ M q̇⁻`` for every ``w`` with ``Jn w = 0``. The normal impulse λ [N·s] acts
through ``M (q̇⁺ − q̇⁻) = Jnᵀ λ``; with the effective mass of the tip along the normal
``m = (Jn M⁻¹ Jnᵀ)⁻¹`` [kg] it is ``λ = −(1 + e) m Jn q̇⁻ ≥ 0`` and the kinetic energy lost
is ``KE⁻ − KE⁺ = ½ (1 − e²) m (Jn q̇⁻)² ≥ 0`` (eq. (7): the wall is passive). This is the
map ``pin.impulseDynamics(model, data, q, v, Jn, e, 0)`` computes, the oracle of the tests.

Numerics: M = L Lᵀ (Cholesky), ``u = L⁻¹ Jnᵀ``, ``Jn M⁻¹ Jnᵀ = uᵀu`` and
``M⁻¹ Jnᵀ = L⁻ᵀ u`` by triangular solves; no inverse is formed, and the post-impact velocity
is computed without forming Φ.

:func:`impact_map` is the paper's linear map, valid for any q̇. :meth:`ImpactLaw.apply` is the
physical, unilateral law of the plant: it equals ``Φ q̇⁻`` when the tip approaches the surface
(``Jn q̇⁻ < 0``) and leaves a separating or grazing velocity unchanged (λ = 0), since a wall
can only push.

Errors: a restitution outside [0, 1] (or NaN) raises :class:`~impactpb.errors.ConfigError`
(field ``impact.restitution``); a tip farther than ``contact_tol`` from the surface, a
singular contact (``Jn ≈ 0``: the tip cannot move along the normal) or a mass matrix that is
not positive definite raise :class:`~impactpb.errors.ImpactError`; bad array shapes raise
:class:`~impactpb.errors.InputError`.

Beyond the paper's map: :func:`impact_map` takes a contact tolerance ``contact_tol`` and
``check_contact``; :class:`ImpactLaw` also takes ``contact_tol`` and offers
``distance_and_rate`` (one pass for event detection), ``impact_map`` and ``normal_drift``
(``J̇n q̇`` for sustained contact); :class:`ImpactResult` also carries ``effective_mass`` and
``energy_lost``. ``ImpactLaw.normal_drift`` keeps a private ``pin.Data``: do not share one
law between threads.

Modules: :mod:`~impactpb.impact.law` (:class:`ImpactLaw`), :mod:`~impactpb.impact.functional`
(:func:`impact_map`, :func:`post_impact_velocity`), :mod:`~impactpb.impact.result`
(:class:`ImpactResult`, :func:`impact_energy_loss`), :mod:`~impactpb.impact.contact` (the
checked contact terms of Φ), :mod:`~impactpb.impact.tip_terms` (the Pinocchio tip terms) and
:mod:`~impactpb.impact.arguments` (argument checks, :func:`validate_restitution`).
"""

from __future__ import annotations

from impactpb.impact.arguments import DEFAULT_CONTACT_TOL, validate_restitution
from impactpb.impact.contact import SINGULAR_TOL
from impactpb.impact.functional import impact_map, post_impact_velocity
from impactpb.impact.law import ImpactLaw
from impactpb.impact.result import ImpactResult, impact_energy_loss

__all__ = [
    "DEFAULT_CONTACT_TOL",
    "SINGULAR_TOL",
    "ImpactLaw",
    "ImpactResult",
    "impact_energy_loss",
    "impact_map",
    "post_impact_velocity",
    "validate_restitution",
]
