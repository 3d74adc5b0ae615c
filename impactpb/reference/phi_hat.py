"""``Φ̂``, the estimate of the impact map ``Φ(q_r(Td))`` in the restart condition (12).

``q̇_r(0) = Φ̂ q̇_r(Td)`` (eq. (12)): the reference restarts with the velocity the
impact map predicts. ``Φ̂`` is the model's impact map at the impact posture with the
true restitution (``"exact"``), with an assumed restitution (``{"restitution": ê}``),
or a given ``n x n`` matrix.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import ArrayLike

from impactpb.errors import ConfigError, ImpactPBError, ReferenceDesignError
from impactpb.impact import impact_map, validate_restitution
from impactpb.reference.protocol import FloatArray

__all__ = ["PhiHatSpec", "impact_map_at", "phi_hat_estimate"]

#: How ``Φ̂`` is given: ``"exact"``, ``{"restitution": ê}`` or an ``(n, n)`` matrix.
PhiHatSpec: TypeAlias = str | Mapping[str, Any] | ArrayLike


def impact_map_at(robot: Any, surface: Any, q_impact: FloatArray, restitution: float) -> FloatArray:
    """The model's impact map ``Φ(q_impact)`` ``(n, n)`` with restitution ``e`` (eq. (6)).

    Raises:
        ReferenceDesignError: If the impact map cannot be formed at that posture.
    """
    try:
        return np.asarray(impact_map(robot, q_impact, surface, restitution), dtype=np.float64)
    except ImpactPBError as err:
        raise ReferenceDesignError(f"impact map at the impact posture failed: {err}") from err


def _phi_hat_matrix(phi_hat: ArrayLike, n: int) -> FloatArray:
    """A given ``Φ̂``, checked to be a finite ``n x n`` matrix."""
    try:
        mat = np.array(phi_hat, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ConfigError("reference.phi_hat", f"expected a {n}x{n} matrix, got {phi_hat!r}") \
            from err
    if mat.shape != (n, n):
        raise ConfigError(
            "reference.phi_hat", f"expected a {n}x{n} matrix for a {n}-joint robot, got shape "
                                 f"{mat.shape}"
        )
    if not np.all(np.isfinite(mat)):
        raise ConfigError("reference.phi_hat", "expected finite values, got NaN or infinity")
    return mat


def phi_hat_estimate(
    robot: Any, surface: Any, q_impact: FloatArray, phi_hat: PhiHatSpec, phi_true: FloatArray
) -> FloatArray:
    """``Φ̂`` of eq. (12) ``(n, n)`` from its specification.

    Args:
        robot: The robot.
        surface: The surface.
        q_impact: The impact posture ``q_r(Td)`` ``(n,)`` [rad].
        phi_hat: ``"exact"``, ``{"restitution": ê}`` or an ``(n, n)`` matrix.
        phi_true: ``Φ(q_impact)`` with the true restitution, returned for ``"exact"``.

    Returns:
        ``Φ̂``.

    Raises:
        ConfigError: If the specification is none of the three forms.
        ReferenceDesignError: If the impact map with ``ê`` cannot be formed.
    """
    n = q_impact.shape[0]
    if isinstance(phi_hat, str):
        if phi_hat != "exact":
            raise ConfigError(
                "reference.phi_hat",
                f"expected 'exact', {{'restitution': e}} or a {n}x{n} matrix, got {phi_hat!r}",
            )
        return phi_true
    if isinstance(phi_hat, Mapping):
        if set(phi_hat) != {"restitution"}:
            raise ConfigError(
                "reference.phi_hat",
                f"expected a mapping with the single key 'restitution', got keys "
                f"{sorted(map(str, phi_hat))}",
            )
        e_hat = validate_restitution(phi_hat["restitution"], "reference.phi_hat.restitution")
        return impact_map_at(robot, surface, q_impact, e_hat)
    return _phi_hat_matrix(phi_hat, n)
