"""The contact terms of the impact map Φ(q) of eq. (6): Jn, M and ``M⁻¹ Jnᵀ``, ``Jn M⁻¹ Jnᵀ``.

Before the terms are formed the contact is checked: the tip must be on the surface (eq. (4))
and the contact not singular (``Jn ≈ 0``: the tip cannot move along the normal), and M
positive definite (a Cholesky factorisation); ``M⁻¹ Jnᵀ`` is then one linear solve (no
inverse is formed) and ``Jn M⁻¹ Jnᵀ`` its product with Jn. Failures raise
:class:`~impactpb.errors.ImpactError`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from impactpb.errors import ImpactError

FloatArray = npt.NDArray[np.float64]

#: A contact is singular when ‖Jn‖ ≤ SINGULAR_TOL · ‖J‖_F (the normal is orthogonal to every
#: direction the tip can move in).
SINGULAR_TOL = 1e-9


@dataclass(frozen=True)
class ContactTerms:
    """Contact geometry and mass-matrix factor for a batch (B, n).

    Attributes:
        jn: Normal Jacobian Jn (B, n) [m/rad].
        mass: Mass matrix M (B, n, n) [kg·m²].
        minv_jn: ``M⁻¹ Jnᵀ`` (B, n).
        jn_minv_jn: ``Jn M⁻¹ Jnᵀ`` (B,) [1/kg], the inverse effective mass of the tip.
    """

    jn: FloatArray
    mass: FloatArray
    minv_jn: FloatArray
    jn_minv_jn: FloatArray


def _where(b: int, batch: int) -> str:
    return "" if batch == 1 else f"robot {b} of the batch of {batch}: "


def _fmt(v: FloatArray) -> str:
    return "[" + ", ".join(f"{c:.6g}" for c in np.ravel(v)) + "]"


def check_on_surface(f: FloatArray, qb: FloatArray, tol: float, what: str) -> None:
    """Require the tip on the surface, ``|f(x(q))| ≤ tol`` (eq. (4)), for every robot.

    Args:
        f: Signed distances of the tip (B,) [m].
        qb: Configurations (B, n) [rad], for the message.
        tol: Contact tolerance [m].
        what: Name of the caller, for the message.

    Raises:
        ImpactError: A tip is farther than ``tol`` from the surface (the first one named).
    """
    batch = qb.shape[0]
    bad = np.flatnonzero(~(np.abs(f) <= tol))
    if bad.size:
        b = int(bad[0])
        more = f" ({bad.size} robots)" if batch > 1 and bad.size > 1 else ""
        raise ImpactError(
            f"{what}: {_where(b, batch)}the tip is {f[b]:.3e} m from the surface "
            f"(contact_tol = {tol:g} m) at q = {_fmt(qb[b])}{more}; an impact "
            "needs the tip on the surface (eq. (4)); pass check_contact=False for an "
            "off-surface, design-time map"
        )


def check_not_singular(
    jn: FloatArray, jac: FloatArray, nrm: FloatArray, qb: FloatArray, what: str
) -> None:
    """Reject a singular contact, ``‖Jn‖ ≤ SINGULAR_TOL · ‖J‖_F``.

    Args:
        jn: Normal Jacobians (B, n) [m/rad].
        jac: Tip Jacobians (B, 3, n) [m/rad].
        nrm: Surface normals at the tip (B, 3).
        qb: Configurations (B, n) [rad], for the message.
        what: Name of the caller, for the message.

    Raises:
        ImpactError: The normal is orthogonal to every direction the tip can move in.
    """
    batch = qb.shape[0]
    jn_norm = np.linalg.norm(jn, axis=1)
    j_norm = np.linalg.norm(jac, axis=(1, 2))
    singular = np.flatnonzero(~(jn_norm > SINGULAR_TOL * j_norm))
    if singular.size:
        b = int(singular[0])
        raise ImpactError(
            f"{what}: {_where(b, batch)}singular contact at q = {_fmt(qb[b])}: the surface "
            f"normal n = {_fmt(nrm[b])} is orthogonal to every direction the tip can move "
            f"in (|Jn| = {jn_norm[b]:.3e} m/rad), so no impulse can act along it"
        )


def factor_contact(jn: FloatArray, mass: FloatArray, qb: FloatArray, what: str) -> ContactTerms:
    """The terms ``M⁻¹ Jnᵀ`` and ``Jn M⁻¹ Jnᵀ``, after a Cholesky test that M is definite.

    Args:
        jn: Normal Jacobians (B, n) [m/rad].
        mass: Mass matrices (B, n, n) [kg·m²].
        qb: Configurations (B, n) [rad], for the message.
        what: Name of the caller, for the message.

    Returns:
        The :class:`ContactTerms`.

    Raises:
        ImpactError: A mass matrix is not positive definite.
    """
    try:
        np.linalg.cholesky(mass)
    except np.linalg.LinAlgError as err:
        raise ImpactError(
            f"{what}: the mass matrix is not positive definite at q = {_fmt(qb[0])}"
            + ("" if qb.shape[0] == 1 else " (or another configuration of the batch)")
        ) from err
    minv_jn = np.asarray(np.linalg.solve(mass, jn[:, :, None])[:, :, 0], dtype=np.float64)
    return ContactTerms(
        jn=jn,
        mass=mass,
        minv_jn=minv_jn,
        jn_minv_jn=np.einsum("bi,bi->b", jn, minv_jn),
    )
