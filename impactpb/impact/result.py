"""The outcome of an impact and its energy bookkeeping (eq. (7)).

The kinetic energy lost at an impact is ``KE⁻ − KE⁺ = ½ (1 − e²) m (Jn q̇⁻)² ≥ 0`` with the
effective mass of the tip along the normal ``m = (Jn M⁻¹ Jnᵀ)⁻¹`` [kg]: the wall is passive.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import numpy.typing as npt

from impactpb.impact.arguments import validate_restitution

FloatArray = npt.NDArray[np.float64]


def frozen(a: npt.ArrayLike) -> FloatArray:
    """A read-only float64 copy of ``a``."""
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


def impact_energy_loss(
    normal_speed_pre: npt.ArrayLike, effective_mass: npt.ArrayLike, restitution: float
) -> FloatArray:
    """Kinetic energy dissipated by an impact, ``½ (1 − e²) m (Jn q̇⁻)²`` (eq. (7)).

    Args:
        normal_speed_pre: Normal tip speed before the impact ``Jn q̇⁻`` [m/s] (< 0 approaching).
        effective_mass: Effective mass of the tip along the normal ``(Jn M⁻¹ Jnᵀ)⁻¹`` [kg].
        restitution: Newton restitution coefficient e in [0, 1].

    Returns:
        KE⁻ − KE⁺ ≥ 0 [J], broadcast over the inputs.

    Raises:
        ConfigError: ``restitution`` outside [0, 1].
    """
    e = validate_restitution(restitution)
    vn = np.asarray(normal_speed_pre, dtype=np.float64)
    m = np.asarray(effective_mass, dtype=np.float64)
    return 0.5 * (1.0 - e * e) * m * vn * vn


def kinetic_energy(v: FloatArray, mass: FloatArray) -> FloatArray:
    """Kinetic energy ½ q̇ᵀ M q̇ [J] of a batch: ``v`` (B, n) [rad/s], ``mass`` (B, n, n)."""
    return 0.5 * np.einsum("bi,bij,bj->b", v, mass, v)


@dataclass(frozen=True)
class ImpactResult:
    """Outcome of one impact (or of a batch of impacts, one per robot).

    Single impact: ``v_post`` (n,) and floats; batch: ``v_post`` (B, n) and (B,) arrays.
    Arrays are read-only.

    Attributes:
        v_post: Joint velocity after the impact q̇⁺ [rad/s].
        impulse: Normal impulse λ ≥ 0 [N·s], with ``M (q̇⁺ − q̇⁻) = Jnᵀ λ``.
        ke_pre: Kinetic energy before, ½ q̇⁻ᵀ M q̇⁻ [J].
        ke_post: Kinetic energy after, ½ q̇⁺ᵀ M q̇⁺ [J].
        normal_speed_pre: Normal tip speed before, ``Jn q̇⁻`` [m/s] (< 0 approaching).
        normal_speed_post: Normal tip speed after, ``Jn q̇⁺ = −e Jn q̇⁻`` [m/s].
        effective_mass: Effective mass of the tip along the normal ``(Jn M⁻¹ Jnᵀ)⁻¹`` [kg].
    """

    v_post: FloatArray
    impulse: FloatArray | float
    ke_pre: FloatArray | float
    ke_post: FloatArray | float
    normal_speed_pre: FloatArray | float
    normal_speed_post: FloatArray | float
    effective_mass: FloatArray | float

    def robot(self, j: int) -> ImpactResult:
        """Impact ``j`` of a batched result, as a single one (``v_post`` (n,), floats)."""
        return ImpactResult(
            v_post=frozen(self.v_post[j]),
            **{name: float(np.asarray(getattr(self, name))[j]) for name in _SCALARS},
        )

    @property
    def energy_lost(self) -> FloatArray | float:
        """Kinetic energy dissipated KE⁻ − KE⁺ ≥ 0 [J] (eq. (7))."""
        lost = np.asarray(self.ke_pre) - np.asarray(self.ke_post)
        return float(lost) if lost.ndim == 0 else frozen(lost)


#: The per-impact scalar fields (every field but ``v_post``).
_SCALARS = tuple(f.name for f in fields(ImpactResult) if f.name != "v_post")


def make_result(
    single: bool,
    v_post: FloatArray,
    impulse: FloatArray,
    ke_pre: FloatArray,
    ke_post: FloatArray,
    normal_speed_pre: FloatArray,
    normal_speed_post: FloatArray,
    effective_mass: FloatArray,
) -> ImpactResult:
    """Pack the batch arrays of an impact, (B, n) and (B,), into an :class:`ImpactResult`.

    Args:
        single: The impact was asked for one state: unpack robot 0 into (n,) and floats.
        v_post: q̇⁺ (B, n) [rad/s].
        impulse: λ (B,) [N·s].
        ke_pre: KE⁻ (B,) [J].
        ke_post: KE⁺ (B,) [J].
        normal_speed_pre: ``Jn q̇⁻`` (B,) [m/s].
        normal_speed_post: ``Jn q̇⁺`` (B,) [m/s].
        effective_mass: ``(Jn M⁻¹ Jnᵀ)⁻¹`` (B,) [kg].

    Returns:
        The result, with read-only arrays.
    """
    if single:
        return ImpactResult(
            v_post=frozen(v_post[0]),
            impulse=float(impulse[0]),
            ke_pre=float(ke_pre[0]),
            ke_post=float(ke_post[0]),
            normal_speed_pre=float(normal_speed_pre[0]),
            normal_speed_post=float(normal_speed_post[0]),
            effective_mass=float(effective_mass[0]),
        )
    return ImpactResult(
        v_post=frozen(v_post),
        impulse=frozen(impulse),
        ke_pre=frozen(ke_pre),
        ke_post=frozen(ke_post),
        normal_speed_pre=frozen(normal_speed_pre),
        normal_speed_post=frozen(normal_speed_post),
        effective_mass=frozen(effective_mass),
    )
