"""ImpactLaw: the frictionless Newton impact of a robot tip on a surface (eqs. (6)-(7)).

At an impact the tip is on the surface (eq. (4)), q is continuous (eq. (5)) and the joint
velocity jumps, ``q̇⁺ = Φ(q) q̇⁻`` (eq. (6)), with ``Jn(q) = n(x(q))ᵀ J(q)`` and
``Φ(q) = I − (1 + e) M⁻¹Jnᵀ (Jn M⁻¹Jnᵀ)⁻¹ Jn``. :meth:`ImpactLaw.impact_map` is the paper's
linear map, valid for any q̇; :meth:`ImpactLaw.apply` is the physical, unilateral law of the
plant: ``Φ q̇⁻`` when the tip approaches the surface (``Jn q̇⁻ < 0``), and a separating or
grazing velocity left unchanged (λ = 0), since a wall can only push. The law also gives the
signed distance and its rate (event detection) and the normal drift ``J̇n q̇`` (sustained
contact).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from impactpb.impact.arguments import (
    DEFAULT_CONTACT_TOL,
    as_like,
    as_states,
    check_contact_tol,
    check_robot,
    check_surface,
    restitutions,
    validate_restitution,
)
from impactpb.impact.contact import (
    ContactTerms,
    check_not_singular,
    check_on_surface,
    factor_contact,
)
from impactpb.impact.result import ImpactResult, kinetic_energy, make_result
from impactpb.impact.tip_terms import drift_terms, one_state_terms
from impactpb.surfaces import Surface

if TYPE_CHECKING:  # typing only: any object with the Robot API works at run time
    from impactpb.robot import Robot

FloatArray = npt.NDArray[np.float64]

__all__ = ["ImpactLaw"]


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
    _scratch: list[Any]  # lazily created private pin.Data: [normal_drift, single impact]

    def __init__(
        self,
        robot: Robot,
        surface: Surface,
        restitution: float,
        contact_tol: float = DEFAULT_CONTACT_TOL,
    ) -> None:
        object.__setattr__(self, "_n", check_robot(robot))
        object.__setattr__(self, "_robot", robot)
        object.__setattr__(self, "_surface", check_surface(surface))
        object.__setattr__(self, "_e", validate_restitution(restitution))
        object.__setattr__(self, "_tol", check_contact_tol(contact_tol))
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

    def _scratch_data(self, index: int) -> Any:
        """The private ``pin.Data`` number ``index`` (0: normal drift, 1: single impact)."""
        while len(self._scratch) <= index:
            self._scratch.append(self._robot.model.createData())
        return self._scratch[index]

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
        qb, single = as_states("q", q, self._n)
        jn = self._geometry(qb)[3]
        return jn[0] if single else jn

    def signed_distance(self, q: npt.ArrayLike) -> FloatArray | float:
        """Signed distance ``f(x(q))`` of the tip (> 0 free space).

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            A float, or (B,) [m].
        """
        qb, single = as_states("q", q, self._n)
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
        qb, single = as_states("q", q, self._n)
        vb = as_like("v", v, qb.shape)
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
        qb, single = as_states("q", q, self._n)
        vb = as_like("v", v, qb.shape)
        x, xdot, jdot_v = drift_terms(self._robot, self._scratch_data(0), qb, vb)
        _, nrm = self._surface.distance_and_normal(x)
        ndot = self._surface.normal_rate(x, xdot)
        gamma = np.einsum("bi,bi->b", np.asarray(nrm).reshape(-1, 3), jdot_v) + np.einsum(
            "bi,bi->b", np.asarray(ndot).reshape(-1, 3), xdot
        )
        return float(gamma[0]) if single else gamma

    # ---------------------------------------------------------------------------------------
    # impact

    def _lean_geometry(
        self, q: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """:meth:`_geometry` and the mass matrix of one state (n,), on a private ``pin.Data``.

        The same arithmetic without the Robot methods' overhead: the lean path of a single
        impact (the simulator applies the law at every impact).
        """
        x, jac, mass = one_state_terms(self._robot, self._scratch_data(1), q)
        f1, nrm1 = self._surface.distance_and_normal(x)
        f = np.asarray(f1, dtype=np.float64).reshape(-1)
        nrm = np.asarray(nrm1, dtype=np.float64).reshape(-1, 3)
        jn = np.einsum("bi,bij->bj", nrm, jac)  # Jn = nᵀ J
        return f, nrm, jac, jn, mass

    def _contact(
        self, qb: FloatArray, check_contact: bool, what: str, lean: bool = False
    ) -> ContactTerms:
        """Check the contact of a batch (B, n) and form the terms of Φ (eq. (6)).

        Args:
            qb: Configurations (B, n) [rad].
            check_contact: Require the tip on the surface (``|f| ≤ contact_tol``).
            what: Name of the caller, for the error messages.
            lean: One state (B = 1) through :meth:`_lean_geometry`.

        Raises:
            ImpactError: Tip off the surface, singular contact, or M not positive definite.
        """
        mass: FloatArray | None = None
        if lean:
            f, nrm, jac, jn, mass = self._lean_geometry(qb[0])
        else:
            f, nrm, jac, jn = self._geometry(qb)
        if check_contact:
            check_on_surface(f, qb, self._tol, what)
        check_not_singular(jn, jac, nrm, qb, what)
        if mass is None:
            mass = np.asarray(self._robot.mass_matrix(qb), dtype=np.float64).reshape(
                qb.shape[0], self._n, self._n
            )
        return factor_contact(jn, mass, qb, what)

    def impact_map(self, q: npt.ArrayLike, check_contact: bool = True) -> FloatArray:
        """The impact map Φ(q) of eq. (6) (see :func:`impactpb.impact.impact_map`).

        Args:
            q: Configuration (n,) or (B, n) [rad].
            check_contact: Require ``|f(x(q))| ≤ contact_tol``; False uses the normal of the
                level set through x(q) (design time, e.g. Φ̂ of eq. (12)).

        Returns:
            Φ (n, n) or (B, n, n) [-].

        Raises:
            ImpactError: Tip off the surface, singular contact, or M not positive definite.
        """
        qb, single = as_states("q", q, self._n)
        c = self._contact(qb, check_contact, "impact_map")
        gain = (1.0 + self._e) / c.jn_minv_jn
        phi = np.broadcast_to(np.eye(self._n), c.mass.shape) - gain[:, None, None] * (
            c.minv_jn[:, :, None] * c.jn[:, None, :]
        )
        return phi[0] if single else phi

    def apply(
        self, q: npt.ArrayLike, v_pre: npt.ArrayLike, check_contact: bool = True,
        restitution: npt.ArrayLike | None = None,
    ) -> ImpactResult:
        """Velocity jump of an impact at q, unilateral (the wall only pushes).

        When the tip approaches (``Jn q̇⁻ < 0``) ``q̇⁺ = Φ(q) q̇⁻`` (eq. (6)); otherwise the
        velocity is unchanged and λ = 0.

        Args:
            q: Configuration at the impact (n,) or (B, n) [rad].
            v_pre: Joint velocity before the impact, same shape [rad/s].
            check_contact: Require the tip on the surface (``|f| ≤ contact_tol``).
            restitution: The e of these impacts instead of the law's: a number, or one per
                state (B,) [-], each in [0, 1].

        Returns:
            The :class:`ImpactResult` (single or batched like ``q``).

        Raises:
            ConfigError: A ``restitution`` outside [0, 1].
            ImpactError: Tip off the surface, singular contact, or M not positive definite.
            InputError: Shapes do not match the robot.
        """
        qb, single = as_states("q", q, self._n)
        vb = as_like("v_pre", v_pre, qb.shape)
        e = self._e if restitution is None else restitutions(restitution, qb.shape[0])
        c = self._contact(qb, check_contact, "ImpactLaw.apply", lean=single)
        vn_pre = np.einsum("bi,bi->b", c.jn, vb)
        m_eff = 1.0 / c.jn_minv_jn
        impulse = np.where(vn_pre < 0.0, -(1.0 + e) * m_eff * vn_pre, 0.0)  # λ ≥ 0
        v_post = vb + impulse[:, None] * c.minv_jn  # M Δq̇ = Jnᵀ λ  →  Δq̇ = M⁻¹Jnᵀ λ
        return make_result(
            single,
            v_post=v_post,
            impulse=impulse,
            ke_pre=kinetic_energy(vb, c.mass),
            ke_post=kinetic_energy(v_post, c.mass),
            normal_speed_pre=vn_pre,
            normal_speed_post=np.einsum("bi,bi->b", c.jn, v_post),
            effective_mass=m_eff,
        )
