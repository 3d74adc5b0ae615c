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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from impactpb.errors import ConfigError, ImpactError, InputError, SurfaceError
from impactpb.surfaces import Surface

if TYPE_CHECKING:  # typing only: any object with the Robot API works at run time
    from impactpb.robot import Robot

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "ImpactLaw",
    "ImpactResult",
    "impact_energy_loss",
    "impact_map",
    "post_impact_velocity",
    "validate_restitution",
]

#: Default distance [m] within which the tip counts as on the surface.
DEFAULT_CONTACT_TOL = 1e-6
#: A contact is singular when ‖Jn‖ ≤ SINGULAR_TOL · ‖J‖_F (the normal is orthogonal to every
#: direction the tip can move in).
SINGULAR_TOL = 1e-9


def validate_restitution(restitution: Any, field: str = "impact.restitution") -> float:
    """Check a Newton restitution coefficient.

    Args:
        restitution: The coefficient e [-], a real number in [0, 1].
        field: Config field named in the error.

    Returns:
        ``e`` as a float.

    Raises:
        ConfigError: ``e`` is not a real number in [0, 1] (NaN included).
    """
    if isinstance(restitution, bool) or not isinstance(
        restitution, (int, float, np.integer, np.floating)
    ):
        raise ConfigError(field, f"expected a number in [0, 1], got {restitution!r}")
    e = float(restitution)
    if not (0.0 <= e <= 1.0):  # also rejects NaN
        raise ConfigError(field, f"expected a value in [0, 1], got {e}")
    return e


def _check_contact_tol(contact_tol: Any) -> float:
    if isinstance(contact_tol, bool) or not isinstance(
        contact_tol, (int, float, np.integer, np.floating)
    ):
        raise InputError(f"contact_tol: expected a positive distance [m], got {contact_tol!r}")
    tol = float(contact_tol)
    if not (math.isfinite(tol) and tol > 0.0):
        raise InputError(f"contact_tol: expected a positive finite distance [m], got {tol}")
    return tol


def _check_robot(robot: object) -> int:
    for attr in ("n", "mass_matrix", "tip_position", "tip_jacobian", "tip_velocity"):
        if not hasattr(robot, attr):
            raise InputError(
                f"robot: expected an impactpb.Robot (missing {attr!r}), got {type(robot).__name__}"
            )
    return int(getattr(robot, "n"))


def _check_surface(surface: Any) -> Surface:
    if not isinstance(surface, Surface):
        raise SurfaceError(
            f"surface: expected a Surface (distance_and_normal, normal, ...), "
            f"got {type(surface).__name__}"
        )
    return surface


def _states(label: str, x: npt.ArrayLike, n: int) -> tuple[FloatArray, bool]:
    """(n,) → ((1, n), True); (B, n) → ((B, n), False); else InputError."""
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise InputError(f"{label}: expected shape ({n},) or (B, {n}), got {x!r}") from err
    if arr.ndim == 1 and arr.shape[0] == n:
        return arr[None, :], True
    if arr.ndim == 2 and arr.shape[1] == n and arr.shape[0] > 0:
        return arr, False
    raise InputError(f"{label}: expected shape ({n},) or (B, {n}), got shape {arr.shape}")


def _like(label: str, x: npt.ArrayLike, shape: tuple[int, ...]) -> FloatArray:
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise InputError(f"{label}: expected shape {shape}, got {x!r}") from err
    if arr.ndim == 1 and len(shape) == 2 and shape[0] == 1:
        arr = arr[None, :]
    if arr.shape != shape:
        raise InputError(f"{label}: expected shape {shape}, got shape {arr.shape}")
    return arr


def _frozen(a: npt.ArrayLike) -> FloatArray:
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


def _where(b: int, batch: int) -> str:
    return "" if batch == 1 else f"robot {b} of the batch of {batch}: "


def _fmt(v: FloatArray) -> str:
    return "[" + ", ".join(f"{c:.6g}" for c in np.ravel(v)) + "]"


def _forward_substitution(lower: FloatArray, b: FloatArray) -> FloatArray:
    """Solve L x = b for a batch: L (B, n, n) lower triangular, b (B, n)."""
    x = np.empty_like(b)
    for i in range(b.shape[1]):
        acc = np.einsum("bj,bj->b", lower[:, i, :i], x[:, :i])
        x[:, i] = (b[:, i] - acc) / lower[:, i, i]
    return x


def _back_substitution_transposed(lower: FloatArray, b: FloatArray) -> FloatArray:
    """Solve Lᵀ x = b for a batch: L (B, n, n) lower triangular, b (B, n)."""
    n = b.shape[1]
    x = np.empty_like(b)
    for i in range(n - 1, -1, -1):
        acc = np.einsum("bj,bj->b", lower[:, i + 1 :, i], x[:, i + 1 :])
        x[:, i] = (b[:, i] - acc) / lower[:, i, i]
    return x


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

    @property
    def energy_lost(self) -> FloatArray | float:
        """Kinetic energy dissipated KE⁻ − KE⁺ ≥ 0 [J] (eq. (7))."""
        lost = np.asarray(self.ke_pre) - np.asarray(self.ke_post)
        return float(lost) if lost.ndim == 0 else _frozen(lost)


@dataclass(frozen=True)
class _Contact:
    """Contact geometry and mass-matrix factor for a batch (B, n)."""

    jn: FloatArray  # (B, n) [m/rad]
    mass: FloatArray  # (B, n, n) [kg·m²]
    minv_jn: FloatArray  # (B, n)   M⁻¹ Jnᵀ
    jn_minv_jn: FloatArray  # (B,) Jn M⁻¹ Jnᵀ [1/kg]


class ImpactLaw:
    """Frictionless Newton impact of a robot tip on a surface (eqs. (6)-(7)).

    An immutable value object; all methods take a single state (n,) or a batch (B, n).

    Args:
        robot: The robot (an :class:`impactpb.robot.Robot`).
        surface: The surface (:class:`impactpb.surfaces.Surface`).
        restitution: Newton restitution coefficient e in [0, 1] (0 plastic, 1 elastic).
        contact_tol: Distance [m] within which the tip counts as on the surface.

    Raises:
        ConfigError: ``restitution`` outside [0, 1] or NaN.
        InputError: ``robot`` is not a Robot or ``contact_tol`` is not positive.
        SurfaceError: ``surface`` is not a Surface.
    """

    __slots__ = ("_robot", "_surface", "_e", "_tol", "_n", "_scratch")
    _robot: Robot
    _surface: Surface
    _e: float
    _tol: float
    _n: int
    _scratch: list[Any]  # lazily created private pin.Data for normal_drift

    def __init__(
        self,
        robot: Robot,
        surface: Surface,
        restitution: float,
        contact_tol: float = DEFAULT_CONTACT_TOL,
    ) -> None:
        object.__setattr__(self, "_n", _check_robot(robot))
        object.__setattr__(self, "_robot", robot)
        object.__setattr__(self, "_surface", _check_surface(surface))
        object.__setattr__(self, "_e", validate_restitution(restitution))
        object.__setattr__(self, "_tol", _check_contact_tol(contact_tol))
        object.__setattr__(self, "_scratch", [])

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"ImpactLaw is immutable (cannot set {name!r})")

    def __repr__(self) -> str:
        return (
            f"ImpactLaw(robot={getattr(self._robot, 'name', '?')!r}, surface={self._surface!r}, "
            f"restitution={self._e}, contact_tol={self._tol})"
        )

    @property
    def robot(self) -> Robot:
        """The robot."""
        return self._robot

    @property
    def surface(self) -> Surface:
        """The surface."""
        return self._surface

    @property
    def restitution(self) -> float:
        """Newton restitution coefficient e [-]."""
        return self._e

    @property
    def contact_tol(self) -> float:
        """Distance [m] within which the tip counts as on the surface."""
        return self._tol

    # ---------------------------------------------------------------------------------------
    # geometry

    def _geometry(self, qb: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Distance (B,), normal (B, 3), tip Jacobian (B, 3, n), Jn (B, n) of a batch."""
        x = np.asarray(self._robot.tip_position(qb), dtype=np.float64).reshape(-1, 3)
        jac = np.asarray(self._robot.tip_jacobian(qb), dtype=np.float64).reshape(-1, 3, self._n)
        f, nrm = self._surface.distance_and_normal(x)
        f = np.asarray(f, dtype=np.float64).reshape(-1)
        nrm = np.asarray(nrm, dtype=np.float64).reshape(-1, 3)
        jn = np.einsum("bi,bij->bj", nrm, jac)  # Jn = nᵀ J
        return f, nrm, jac, jn

    def normal_jacobian(self, q: npt.ArrayLike) -> FloatArray:
        """Normal Jacobian ``Jn = n(x(q))ᵀ J(q)``.

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            (n,) or (B, n) [m/rad]; ``Jn q̇`` is the normal tip speed [m/s].
        """
        qb, single = _states("q", q, self._n)
        jn = self._geometry(qb)[3]
        return jn[0] if single else jn

    def signed_distance(self, q: npt.ArrayLike) -> FloatArray | float:
        """Signed distance ``f(x(q))`` of the tip (> 0 free space).

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            A float, or (B,) [m].
        """
        qb, single = _states("q", q, self._n)
        x = np.asarray(self._robot.tip_position(qb), dtype=np.float64).reshape(-1, 3)
        f = np.asarray(self._surface.distance(x), dtype=np.float64).reshape(-1)
        return float(f[0]) if single else f

    def distance_and_rate(
        self, q: npt.ArrayLike, v: npt.ArrayLike
    ) -> tuple[FloatArray | float, FloatArray | float]:
        """Signed distance f and its rate ``ḟ = n(x)ᵀ ẋ = Jn q̇`` in one pass (event detection).

        ``ḟ`` is exact for every built-in surface (unit gradient a.e.); for a
        :class:`~impactpb.surfaces.FromFunction` whose gradient is not unit it is the normal
        tip speed rather than ``df/dt``.

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].

        Returns:
            ``(f, ḟ)``: floats, or (B,) arrays [m], [m/s].
        """
        qb, single = _states("q", q, self._n)
        vb = _like("v", v, qb.shape)
        x = np.asarray(self._robot.tip_position(qb), dtype=np.float64).reshape(-1, 3)
        xdot = np.asarray(self._robot.tip_velocity(qb, vb), dtype=np.float64).reshape(-1, 3)
        f, nrm = self._surface.distance_and_normal(x)
        f = np.asarray(f, dtype=np.float64).reshape(-1)
        fdot = np.einsum("bi,bi->b", np.asarray(nrm, dtype=np.float64).reshape(-1, 3), xdot)
        if single:
            return float(f[0]), float(fdot[0])
        return f, fdot

    def distance_rate(self, q: npt.ArrayLike, v: npt.ArrayLike) -> FloatArray | float:
        """Rate of the signed distance ``ḟ = Jn q̇`` (see :meth:`distance_and_rate`).

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].

        Returns:
            A float, or (B,) [m/s] (< 0 approaching).
        """
        return self.distance_and_rate(q, v)[1]

    def normal_drift(self, q: npt.ArrayLike, v: npt.ArrayLike) -> FloatArray | float:
        """Velocity-product term of the normal acceleration, ``γ = J̇n q̇ = nᵀ J̇ q̇ + ṅᵀ ẋ``.

        The normal tip acceleration is ``d/dt (Jn q̇) = Jn q̈ + γ``; sustained contact keeps it
        at zero, i.e. ``pin.forwardDynamics(model, data, q, v, tau, Jn, γ, 0)``.
        ``J̇ q̇`` is the classical acceleration of the tip at q̈ = 0 and ``ṅ`` the surface's
        :meth:`~impactpb.surfaces.Surface.normal_rate` (curvature term, 0 for a plane).

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].

        Returns:
            γ: a float, or (B,) [m/s²].
        """
        qb, single = _states("q", q, self._n)
        vb = _like("v", v, qb.shape)
        model = self._robot.model
        frame = int(self._robot.tip_frame_id)
        if not self._scratch:
            self._scratch.append(model.createData())
        data = self._scratch[0]
        zero = np.zeros(self._n)
        x = np.empty((qb.shape[0], 3))
        xdot = np.empty_like(x)
        jdot_v = np.empty_like(x)
        for b in range(qb.shape[0]):
            pin.forwardKinematics(model, data, qb[b], vb[b], zero)
            pin.updateFramePlacement(model, data, frame)
            x[b] = data.oMf[frame].translation
            xdot[b] = pin.getFrameVelocity(model, data, frame, pin.LOCAL_WORLD_ALIGNED).linear
            jdot_v[b] = pin.getFrameClassicalAcceleration(
                model, data, frame, pin.LOCAL_WORLD_ALIGNED
            ).linear
        _, nrm = self._surface.distance_and_normal(x)
        ndot = self._surface.normal_rate(x, xdot)
        gamma = np.einsum("bi,bi->b", np.asarray(nrm).reshape(-1, 3), jdot_v) + np.einsum(
            "bi,bi->b", np.asarray(ndot).reshape(-1, 3), xdot
        )
        return float(gamma[0]) if single else gamma

    # ---------------------------------------------------------------------------------------
    # impact

    def _one_state_terms(self, q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Tip position (1, 3), Jacobian (1, 3, n) and mass matrix (1, n, n) of one state.

        The Pinocchio calls of ``Robot.tip_position`` / ``tip_jacobian`` / ``mass_matrix``
        (so the same numbers) on a private ``pin.Data``, without their argument handling:
        the lean path of a single impact (the simulator applies the law at every impact).
        """
        robot = self._robot
        model = robot.model
        n = self._n
        if len(self._scratch) < 2:
            self._scratch.extend(model.createData() for _ in range(2 - len(self._scratch)))
        data = self._scratch[1]
        frame = int(robot.tip_frame_id)
        pin.forwardKinematics(model, data, q)
        x = np.array(pin.updateFramePlacement(model, data, frame).translation).reshape(1, 3)
        jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        jac3 = np.array(jac[:3]).reshape(1, 3, n)
        mass = np.array(pin.crba(model, data, q)).reshape(1, n, n)
        rows, cols = robot._lower_triangle
        mass[:, rows, cols] = mass[:, cols, rows]  # CRBA fills the upper triangle: mirror it
        return x, jac3, mass

    def _contact(
        self, qb: FloatArray, check_contact: bool, what: str, lean: bool = False
    ) -> _Contact:
        mass_one: FloatArray | None = None
        if lean:  # one state: same arithmetic, without the Robot methods' overhead
            x1, jac1, mass_one = self._one_state_terms(qb[0])
            f1, nrm1 = self._surface.distance_and_normal(x1)
            f = np.asarray(f1, dtype=np.float64).reshape(-1)
            nrm = np.asarray(nrm1, dtype=np.float64).reshape(-1, 3)
            jac = jac1
            jn = np.einsum("bi,bij->bj", nrm, jac)  # Jn = nᵀ J
        else:
            f, nrm, jac, jn = self._geometry(qb)
        batch = qb.shape[0]
        if check_contact:
            bad = np.flatnonzero(~(np.abs(f) <= self._tol))
            if bad.size:
                b = int(bad[0])
                more = f" ({bad.size} robots)" if batch > 1 and bad.size > 1 else ""
                raise ImpactError(
                    f"{what}: {_where(b, batch)}the tip is {f[b]:.3e} m from the surface "
                    f"(contact_tol = {self._tol:g} m) at q = {_fmt(qb[b])}{more}; an impact "
                    "needs the tip on the surface (eq. (4)); pass check_contact=False for an "
                    "off-surface, design-time map"
                )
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
        if mass_one is not None:
            mass = mass_one
        else:
            mass = np.asarray(self._robot.mass_matrix(qb), dtype=np.float64).reshape(
                batch, self._n, self._n
            )
        try:
            lower = np.asarray(np.linalg.cholesky(mass), dtype=np.float64)
        except np.linalg.LinAlgError as err:
            raise ImpactError(
                f"{what}: the mass matrix is not positive definite at q = {_fmt(qb[0])}"
                + ("" if batch == 1 else " (or another configuration of the batch)")
            ) from err
        u = _forward_substitution(lower, jn)  # L u = Jnᵀ
        minv_jn = _back_substitution_transposed(lower, u)  # Lᵀ y = u → y = M⁻¹ Jnᵀ
        return _Contact(
            jn=jn,
            mass=mass,
            minv_jn=minv_jn,
            jn_minv_jn=np.einsum("bi,bi->b", u, u),
        )

    def impact_map(self, q: npt.ArrayLike, check_contact: bool = True) -> FloatArray:
        """The impact map Φ(q) of eq. (6) (see :func:`impact_map`).

        Args:
            q: Configuration (n,) or (B, n) [rad].
            check_contact: Require ``|f(x(q))| ≤ contact_tol``; False uses the normal of the
                level set through x(q) (design time, e.g. Φ̂ of eq. (12)).

        Returns:
            Φ (n, n) or (B, n, n) [-].

        Raises:
            ImpactError: Tip off the surface, singular contact, or M not positive definite.
        """
        qb, single = _states("q", q, self._n)
        c = self._contact(qb, check_contact, "impact_map")
        gain = (1.0 + self._e) / c.jn_minv_jn
        phi = np.broadcast_to(np.eye(self._n), c.mass.shape) - gain[:, None, None] * (
            c.minv_jn[:, :, None] * c.jn[:, None, :]
        )
        return phi[0] if single else phi

    def apply(
        self, q: npt.ArrayLike, v_pre: npt.ArrayLike, check_contact: bool = True
    ) -> ImpactResult:
        """Velocity jump of an impact at q, unilateral (the wall only pushes).

        When the tip approaches (``Jn q̇⁻ < 0``) ``q̇⁺ = Φ(q) q̇⁻`` (eq. (6)); otherwise the
        velocity is unchanged and λ = 0.

        Args:
            q: Configuration at the impact (n,) or (B, n) [rad].
            v_pre: Joint velocity before the impact, same shape [rad/s].
            check_contact: Require the tip on the surface (``|f| ≤ contact_tol``).

        Returns:
            The :class:`ImpactResult` (single or batched like ``q``).

        Raises:
            ImpactError: Tip off the surface, singular contact, or M not positive definite.
            InputError: Shapes do not match the robot.
        """
        qb, single = _states("q", q, self._n)
        vb = _like("v_pre", v_pre, qb.shape)
        c = self._contact(qb, check_contact, "ImpactLaw.apply", lean=single)
        vn_pre = np.einsum("bi,bi->b", c.jn, vb)
        m_eff = 1.0 / c.jn_minv_jn
        impulse = np.where(vn_pre < 0.0, -(1.0 + self._e) * m_eff * vn_pre, 0.0)  # λ ≥ 0
        v_post = vb + impulse[:, None] * c.minv_jn  # M Δq̇ = Jnᵀ λ  →  Δq̇ = M⁻¹Jnᵀ λ
        vn_post = np.einsum("bi,bi->b", c.jn, v_post)
        ke_pre = 0.5 * np.einsum("bi,bij,bj->b", vb, c.mass, vb)
        ke_post = 0.5 * np.einsum("bi,bij,bj->b", v_post, c.mass, v_post)
        if single:
            return ImpactResult(
                v_post=_frozen(v_post[0]),
                impulse=float(impulse[0]),
                ke_pre=float(ke_pre[0]),
                ke_post=float(ke_post[0]),
                normal_speed_pre=float(vn_pre[0]),
                normal_speed_post=float(vn_post[0]),
                effective_mass=float(m_eff[0]),
            )
        return ImpactResult(
            v_post=_frozen(v_post),
            impulse=_frozen(impulse),
            ke_pre=_frozen(ke_pre),
            ke_post=_frozen(ke_post),
            normal_speed_pre=_frozen(vn_pre),
            normal_speed_post=_frozen(vn_post),
            effective_mass=_frozen(m_eff),
        )


def impact_map(
    robot: Robot,
    q: npt.ArrayLike,
    surface: Surface,
    restitution: float,
    contact_tol: float = DEFAULT_CONTACT_TOL,
    check_contact: bool = True,
) -> FloatArray:
    """The impact map Φ(q) = I − (1+e) M⁻¹Jnᵀ(Jn M⁻¹Jnᵀ)⁻¹Jn of eq. (6), ``Jn = n(x(q))ᵀ J(q)``.

    ``q̇⁺ = Φ q̇⁻`` gives ``Jn q̇⁺ = −e Jn q̇⁻`` and keeps the M-orthogonal complement of
    ``M⁻¹Jnᵀ``; ``Φ`` is a projector for e = 0 and an M-isometry (reflection) for e = 1.

    Args:
        robot: The robot (:class:`impactpb.robot.Robot`).
        q: Configuration (n,) or (B, n) [rad] with the tip on the surface.
        surface: The surface (:class:`impactpb.surfaces.Surface`).
        restitution: Newton restitution coefficient e in [0, 1].
        contact_tol: Distance [m] within which the tip counts as on the surface.
        check_contact: Require ``|f(x(q))| ≤ contact_tol``; False evaluates the map with the
            normal of the level set through x(q) (design time, e.g. Φ̂ of eq. (12)).

    Returns:
        Φ (n, n) or (B, n, n) [-].

    Raises:
        ConfigError: ``restitution`` outside [0, 1] or NaN.
        ImpactError: Tip farther than ``contact_tol`` from the surface (the message gives
            the distance), singular contact (``Jn ≈ 0``), or M not positive definite.
        InputError: Shapes do not match the robot.
    """
    law = ImpactLaw(robot, surface, restitution, contact_tol)
    return law.impact_map(q, check_contact=check_contact)


def post_impact_velocity(
    robot: Robot,
    q: npt.ArrayLike,
    v: npt.ArrayLike,
    surface: Surface,
    restitution: float,
    contact_tol: float = DEFAULT_CONTACT_TOL,
    check_contact: bool = True,
) -> FloatArray:
    """Joint velocity after an impact, ``q̇⁺`` (unilateral: see :meth:`ImpactLaw.apply`).

    Args:
        robot: The robot (:class:`impactpb.robot.Robot`).
        q: Configuration at the impact (n,) or (B, n) [rad].
        v: Joint velocity before the impact, same shape [rad/s].
        surface: The surface.
        restitution: Newton restitution coefficient e in [0, 1].
        contact_tol: Distance [m] within which the tip counts as on the surface.
        check_contact: Require the tip on the surface.

    Returns:
        q̇⁺, same shape as ``v`` [rad/s] (read-only).

    Raises:
        ConfigError: ``restitution`` outside [0, 1] or NaN.
        ImpactError: Tip off the surface, singular contact, or M not positive definite.
        InputError: Shapes do not match the robot.
    """
    law = ImpactLaw(robot, surface, restitution, contact_tol)
    return law.apply(q, v, check_contact=check_contact).v_post
