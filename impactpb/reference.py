"""The reference motion ``q_r(s)`` of one cycle (paper Section II-E and V) and its design.

The desired motion of cycle ``i`` is ``q_d(t) = q_r(t − t_s(i−1))`` (eq. (8)), so the
reference is a function of the phase ``s`` since the latest impact.

:class:`CubicImpactReference` is the reference of Section V: per joint the cubic
polynomial on ``[0, Td]`` with

- ``q_r(0) = q_r(Td) = q_impact`` (eq. (10)), the tip on the surface (eq. (11)),
- ``q̇_r(Td) = v_pre``, the joint velocity that gives the desired tip velocity at impact,
- ``q̇_r(0) = v_post = Φ̂ v_pre`` (eq. (12)), the velocity just after the impact.

On ``(Td, Td + Ts]`` the *same* cubic is continued, so a robot that is late is still
pulled into the surface. For ``s > Td + Ts`` the reference holds
``q_r(Td + Ts)`` with zero velocity and acceleration (a velocity step at ``Td + Ts``;
the paper assumes cycles end before it, eq. (19)). Phases slightly below 0 (down to
:data:`PHASE_TOL`, round-off of an event time) are evaluated on the cubic itself.

:func:`design_cubic_reference` builds it from a tip impact point and velocity using the
robot model *once*, at design time (IK, the Jacobian, Φ̂ from the impact map); the
controllers never see the model. It checks the paper's
conditions and reports the constants ``c_wmax`` (13) and ``c_v`` (14), computed in
:mod:`impactpb.reference_conditions`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impactpb.errors import ConfigError, ImpactPBError, ReferenceError
from impactpb.impact import impact_map, validate_restitution
from impactpb.reference_conditions import (
    DEFAULT_CONDITION_SAMPLES,
    DEFAULT_CWMAX_SAMPLES,
    DEFAULT_CWMAX_TIMES,
    DistanceProfile,
    check_distance_profile,
    distance_condition_constant,
    velocity_condition_constant,
)

FloatArray = NDArray[np.float64]

__all__ = [
    "PHASE_TOL",
    "CubicImpactReference",
    "DesignedReference",
    "Reference",
    "design_cubic_reference",
]

#: Negative phases down to this are evaluated on the cubic (event-time round-off) [s].
PHASE_TOL = 1e-9

#: Up to this many joints one phase is evaluated with Python floats instead of numpy
#: calls on a few numbers (bitwise the same result).
SCALAR_HORNER_MAX_JOINTS = 4

#: Largest |f| of an impact point accepted as "on the surface" [m].
CONTACT_TOL = 1e-6

#: Largest tip-velocity error accepted for the least-norm joint velocity J⁺ v [m/s].
VELOCITY_TOL = 1e-6


@runtime_checkable
class Reference(Protocol):
    """A reference motion of one cycle, evaluated at phases ``s`` (``docs/architecture.md``).

    Attributes:
        n: Number of joints.
        period: Desired cycle time ``Td`` [s].
        overrun: ``Ts`` [s]: the reference is defined on ``0 ≤ s ≤ Td + Ts``.
    """

    n: int
    period: float
    overrun: float

    def evaluate(self, s: float | ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(q_r, q̇_r, q̈_r)`` at phase(s) ``s`` [s]: ``(n,)`` each, or ``(B, n)``."""
        ...


def _frozen(a: ArrayLike) -> FloatArray:
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


def _vector(value: ArrayLike, field: str, n: int | None = None, unit: str = "") -> FloatArray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ConfigError(field, f"expected numbers, got {value!r}") from err
    if arr.ndim != 1 or arr.size == 0 or (n is not None and arr.shape[0] != n):
        want = f"{n} values" if n is not None else "a non-empty list of values"
        raise ConfigError(field, f"expected {want}{unit}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(field, f"expected finite values, got {arr.tolist()}")
    return arr


def _positive(value: object, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(field, f"expected a number [s], got {value!r}")
    x = float(value)
    if not math.isfinite(x) or x <= 0.0:
        raise ConfigError(field, f"expected a positive finite time [s], got {x:g}")
    return x


class CubicImpactReference:
    """Per-joint cubic reference of Section V with the conditions (10) and (12).

    ``q_r(s) = c0 + c1 s + c2 s² + c3 s³`` with ``c0 = q_impact``, ``c1 = v_post``,
    ``c2 = −(2 v_post + v_pre)/Td``, ``c3 = (v_post + v_pre)/Td²``, which gives
    ``q_r(0) = q_r(Td) = q_impact``, ``q̇_r(0) = v_post``, ``q̇_r(Td) = v_pre``.

    Attributes:
        n: Number of joints.
        period: ``Td`` [s].
        overrun: ``Ts`` [s].
        duration: ``Td + Ts`` [s], the end of the cubic part.
        q_impact: ``q_r(0) = q_r(Td)`` ``(n,)`` [rad] (read-only).
        v_post: ``q̇_r(0)`` ``(n,)`` [rad/s] (read-only).
        v_pre: ``q̇_r(Td)`` ``(n,)`` [rad/s] (read-only).
        coefficients: ``(4, n)`` read-only; row ``k`` multiplies ``s**k``.
    """

    def __init__(
        self,
        q_impact: ArrayLike,
        v_post: ArrayLike,
        v_pre: ArrayLike,
        period: float,
        overrun: float,
    ) -> None:
        """Build the cubic.

        Args:
            q_impact: Impact configuration ``q_r(0) = q_r(Td)`` ``(n,)`` [rad].
            v_post: ``q̇_r(0)``, the velocity after the impact ``(n,)`` [rad/s] (eq. (12)).
            v_pre: ``q̇_r(Td)``, the velocity just before the impact ``(n,)`` [rad/s].
            period: Desired cycle time ``Td`` [s], > 0.
            overrun: ``Ts`` [s], > 0: the cubic continues on ``(Td, Td + Ts]``.

        Raises:
            ConfigError: If a vector has the wrong size or is not finite, or a time is
                not positive.
        """
        q0 = _vector(q_impact, "reference.q_impact", unit=" [rad]")
        n = q0.shape[0]
        a = _vector(v_post, "reference.v_post", n, " [rad/s]")
        b = _vector(v_pre, "reference.v_pre", n, " [rad/s]")
        td = _positive(period, "reference.period")
        ts = _positive(overrun, "reference.overrun")
        self.n = int(n)
        self.period = td
        self.overrun = ts
        self.duration = td + ts
        self.q_impact = _frozen(q0)
        self.v_post = _frozen(a)
        self.v_pre = _frozen(b)
        c = np.stack([q0, a, -(2.0 * a + b) / td, (a + b) / td**2])
        self.coefficients = _frozen(c)
        # Stacked Horner coefficients of [q | q̇ | q̈] (3n,): out = H0 + s (H1 + s (H2 + s H3))
        # with the q̇, q̈ parts of the higher rows zero. Every element of a batch is the same
        # sequence of float operations on its own phase, so a batch row equals the single
        # evaluation at that phase bit for bit (row-independent, no matrix product).
        zeros = np.zeros(n)
        dc = (c[1], 2.0 * c[2], 3.0 * c[3])
        ddc = (2.0 * c[2], 6.0 * c[3])
        self._h = tuple(
            np.concatenate(parts)
            for parts in (
                (c[0], dc[0], ddc[0]),
                (c[1], dc[1], ddc[1]),
                (c[2], dc[2], zeros),
                (c[3], zeros, zeros),
            )
        )
        self._hc = tuple(h[:, None].copy() for h in self._h)  # (3n, 1) columns, batches
        #: per element (c0, c1, c2, c3) as floats, for the scalar path of small arms
        self._rows: list[tuple[float, ...]] | None = None
        if n <= SCALAR_HORNER_MAX_JOINTS:
            self._rows = list(zip(*(h.tolist() for h in self._h), strict=True))
        self._end = self._stacked(self.duration)
        self._end[n:] = 0.0  # held beyond Td + Ts: q_r(Td + Ts), zero q̇_r and q̈_r
        self._end.setflags(write=False)

    def _stacked(self, x: float, out: FloatArray | None = None) -> FloatArray:
        """``[q_r | q̇_r | q̈_r]`` (3n,) of the cubic (no hold) at the phase ``x``.

        Into ``out`` (3n,) when given, else a new array.
        """
        rows = self._rows
        if rows is not None:
            # few joints: Python float arithmetic beats six numpy calls; the same IEEE
            # operations in the same order, so the same numbers as the numpy path
            values = [((c3 * x + c2) * x + c1) * x + c0 for c0, c1, c2, c3 in rows]
            if out is None:
                return np.array(values)
            out[:] = values
            return out
        h0, h1, h2, h3 = self._h
        res = np.multiply(h3, x, out=out)
        res += h2
        res *= x
        res += h1
        res *= x
        res += h0
        return res

    def evaluate(self, s: float | ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Reference position, velocity and acceleration at phase(s) ``s``.

        Args:
            s: Phase [s] since the latest impact: a float (outputs ``(n,)``) or an
                array ``(B,)`` (outputs ``(B, n)``).

        Returns:
            ``(q_r [rad], q̇_r [rad/s], q̈_r [rad/s²])``, new arrays (views of one new
            ``(…, 3n)`` array). A batch row is bitwise the evaluation at its phase alone.

        Raises:
            ConfigError: If a phase is NaN or below ``−PHASE_TOL``, or ``s`` has more
                than one dimension.
        """
        n = self.n
        if isinstance(s, (float, int)) and not isinstance(s, bool):
            x = float(s)
            if not x >= -PHASE_TOL:
                raise ConfigError("s", f"expected a phase >= 0 [s], got {x!r}")
            out = self._end.copy() if x > self.duration else self._stacked(x)
            return out[:n], out[n : 2 * n], out[2 * n :]
        arr = np.asarray(s, dtype=np.float64)
        if arr.ndim != 1:
            if arr.ndim == 0:
                return self.evaluate(float(arr))
            raise ConfigError("s", f"expected a float or an array (B,) of phases, got "
                                   f"shape {arr.shape}")
        if arr.shape[0] == 1:  # the simulator's single robot: the scalar path, (1, n) views
            q1, v1, a1 = self.evaluate(float(arr[0]))
            return q1[None, :], v1[None, :], a1[None, :]
        if arr.size == 0:
            empty = np.zeros((0, self.n))
            return empty, empty.copy(), empty.copy()
        if not arr.min() >= -PHASE_TOL:  # also catches NaN
            bad = arr[~(arr >= -PHASE_TOL)][0]
            raise ConfigError("s", f"expected phases >= 0 [s], got {bad!r}")
        beyond = arr > self.duration
        # computed as (3n, B), the batch axis innermost (twice as fast as (B, 3n) with its
        # short broadcast rows); the outputs are (B, n) views of its transpose
        h0, h1, h2, h3 = self._hc
        out = h3 * arr
        out += h2
        out *= arr
        out += h1
        out *= arr
        out += h0
        if beyond.any():
            out[:, beyond] = self._end[:, None]
        t = out.T
        return t[:, :n], t[:, n : 2 * n], t[:, 2 * n :]

    def __repr__(self) -> str:
        return (
            f"CubicImpactReference(n={self.n}, period={self.period:g}, "
            f"overrun={self.overrun:g}, q_impact={self.q_impact.tolist()})"
        )


@dataclass(frozen=True)
class DesignedReference:
    """A designed cubic reference and what the design found (all arrays read-only).

    Attributes:
        reference: The :class:`CubicImpactReference`.
        impact_point: Tip position at impact, world frame ``(3,)`` [m].
        impact_velocity: Tip velocity ``J(q_impact) v_pre`` reached at impact ``(3,)`` [m/s].
        q_impact: ``q_r(0) = q_r(Td)`` ``(n,)`` [rad].
        v_pre: ``q̇_r(Td) = J⁺ v_tip`` ``(n,)`` [rad/s].
        v_post: ``q̇_r(0) = Φ̂ v_pre`` ``(n,)`` [rad/s] (eq. (12)).
        phi_hat: ``Φ̂`` used in eq. (12) ``(n, n)``.
        phi: The model's ``Φ(q_r(Td))`` with the true restitution ``(n, n)`` (eq. (6)).
        restitution: The true restitution coefficient ``e``.
        min_singular_value: Smallest singular value of ``J(q_impact)`` [m/rad].
        normal_impact_speed: ``−nᵀ ẋ_r(Td)`` [m/s], > 0.
        normal_exit_speed: ``nᵀ ẋ_r(0)`` [m/s] (``e`` times the impact speed when Φ̂ = Φ).
        min_distance_free: Smallest ``f`` on the check grid of ``(0, Td)`` [m] (> 0; it
            tends to 0 towards both ends, so it is of the order of the grid spacing
            times the end speeds).
        max_distance_inside: Largest ``f`` on the check grid of ``(Td, Td + Ts]`` [m] (< 0).
        max_travel: Largest distance of the tip from the surface during ``(0, Td)`` [m].
        max_travel_phase: Phase of ``max_travel`` [s].
        c_v: ``c_v`` of eq. (14), Euclidean norm.
        c_v_phase: Phase where it is attained [s].
        c_wmax_estimate: Computes ``c_wmax`` of eq. (13) (see
            :func:`impactpb.reference_conditions.distance_condition_constant`); read it
            through :attr:`c_wmax` and :attr:`c_wmax_phase`, computed on first use.
    """

    reference: CubicImpactReference
    impact_point: FloatArray
    impact_velocity: FloatArray
    q_impact: FloatArray
    v_pre: FloatArray
    v_post: FloatArray
    phi_hat: FloatArray
    phi: FloatArray
    restitution: float
    min_singular_value: float
    normal_impact_speed: float
    normal_exit_speed: float
    min_distance_free: float
    max_distance_inside: float
    max_travel: float
    max_travel_phase: float
    c_v: float
    c_v_phase: float
    #: computes the (13) estimate on first use (a search over the reference: build stays
    #: cheap for runs that never ask for it)
    c_wmax_estimate: Callable[[], Any] = field(repr=False, compare=False)

    @functools.cached_property
    def _c_wmax(self) -> Any:
        return self.c_wmax_estimate()

    @property
    def c_wmax(self) -> float:
        """Estimate of ``c_wmax`` of eq. (13), Euclidean norm (computed on first use)."""
        return float(self._c_wmax.value)

    @property
    def c_wmax_phase(self) -> float:
        """Phase ``t`` where ``c_wmax`` is attained [s] (``Td`` for the limit t → Td)."""
        return float(self._c_wmax.phase)

    @property
    def c_wmax_squared(self) -> float:
        """``c_wmax`` for the paper's squared-Euclidean "norm" (the square of :attr:`c_wmax`)."""
        return self.c_wmax**2

    @property
    def c_v_squared(self) -> float:
        """``c_v`` for the paper's squared-Euclidean "norm" (the square of :attr:`c_v`)."""
        return self.c_v**2

    def summary(self) -> dict[str, Any]:
        """Plain-Python summary (floats and lists) for metrics files and reports."""
        return {
            "period": self.reference.period,
            "overrun": self.reference.overrun,
            "impact_point": self.impact_point.tolist(),
            "impact_velocity": self.impact_velocity.tolist(),
            "q_impact": self.q_impact.tolist(),
            "v_pre": self.v_pre.tolist(),
            "v_post": self.v_post.tolist(),
            "phi_hat": self.phi_hat.tolist(),
            "restitution": self.restitution,
            "min_singular_value": self.min_singular_value,
            "normal_impact_speed": self.normal_impact_speed,
            "normal_exit_speed": self.normal_exit_speed,
            "min_distance_free": self.min_distance_free,
            "max_distance_inside": self.max_distance_inside,
            "max_travel": self.max_travel,
            "max_travel_phase": self.max_travel_phase,
            "c_wmax": self.c_wmax,
            "c_wmax_phase": self.c_wmax_phase,
            "c_v": self.c_v,
            "c_v_phase": self.c_v_phase,
        }


def _phi_hat(
    robot: Any,
    surface: Any,
    q_impact: FloatArray,
    phi_hat: str | Mapping[str, Any] | ArrayLike,
    restitution: float,
    phi_true: FloatArray,
) -> FloatArray:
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
        try:
            return np.asarray(impact_map(robot, q_impact, surface, e_hat), dtype=np.float64)
        except ImpactPBError as err:
            raise ReferenceError(f"impact map at the impact posture failed: {err}") from err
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


def design_cubic_reference(
    robot: Any,
    surface: Any,
    impact_point: ArrayLike,
    impact_velocity: ArrayLike,
    period: float,
    overrun: float,
    q_seed: ArrayLike,
    restitution: float,
    phi_hat: str | Mapping[str, Any] | ArrayLike = "exact",
    *,
    min_singular_value: float = 1e-3,
    samples: int = DEFAULT_CONDITION_SAMPLES,
    cwmax_times: int = DEFAULT_CWMAX_TIMES,
    cwmax_samples: int = DEFAULT_CWMAX_SAMPLES,
    seed: int = 0,
) -> DesignedReference:
    """Design the cubic reference of Section V from a tip impact point and velocity.

    Steps: the impact point must be on the surface (``|f| ≤ 1e-6`` m); IK from
    ``q_seed`` gives ``q_impact`` (eq. (11)), away from singularities; the pre-impact
    joint velocity is the least-norm ``v_pre = J⁺ v_tip``, which must reproduce the
    requested tip velocity (to 1e-6 m/s) and enter the surface (``nᵀ v_tip < 0``);
    ``Φ̂`` is the model's impact map at ``q_impact`` (``"exact"``, with the true
    restitution), the impact map with an assumed restitution (``{"restitution": ê}``)
    or a given matrix, and ``v_post = Φ̂ v_pre`` (eq. (12)). The tip must then stay in
    free space on ``(0, Td)`` and inside the surface on ``(Td, Td + Ts]`` (checked on
    ``samples`` phases per interval plus the signs of ``ḟ`` at the ends, see
    :func:`impactpb.reference_conditions.check_distance_profile`). Finally ``c_wmax``
    (13) and ``c_v`` (14) are estimated.

    Args:
        robot: The :class:`impactpb.robot.Robot` (used here only, never by controllers).
        surface: The surface (:class:`impactpb.surfaces.Surface`).
        impact_point: Tip position at impact, world frame ``(3,)`` [m].
        impact_velocity: Desired tip velocity just before impact ``(3,)`` [m/s].
        period: Desired cycle time ``Td`` [s].
        overrun: ``Ts`` [s].
        q_seed: IK seed ``(n,)`` [rad]; selects the posture (elbow up / down).
        restitution: True restitution coefficient ``e`` of the plant, in ``[0, 1]``.
        phi_hat: ``"exact"``, ``{"restitution": ê}`` or an ``(n, n)`` matrix.
        min_singular_value: Smallest accepted singular value of ``J(q_impact)`` [m/rad].
        samples: Phases per interval of the free-space / inside checks (>= 2000).
        cwmax_times: Phases of the ``c_wmax`` estimator.
        cwmax_samples: Random surface configurations per phase of that estimator.
        seed: Seed of the estimator's random samples (the design is deterministic).

    Returns:
        The :class:`DesignedReference`.

    Example:
        The Section V design of ``configs/paper_2link.yaml`` (tip at the wall
        ``x = −0.2`` m below the base, elbow on the free side, a 0.7 m/s normal blow,
        0.13 m stroke, ``c_wmax ≈ 1.97``, ``c_v ≈ 5.09``)::

            wall = Plane(point=(-0.2, 0, 0), normal=(1, 0, 0))
            design = design_cubic_reference(
                robot, wall, impact_point=(-0.2, -0.3, 0), impact_velocity=(-0.7, 0, 0),
                period=1.0, overrun=0.3, q_seed=(-1.4, -1.9), restitution=0.5)

    Raises:
        ConfigError: If an argument has the wrong shape or range.
        ReferenceError: If the design violates a condition (the message says which,
            where, and by how much).
    """
    n = int(robot.n)
    point = _vector(impact_point, "reference.impact_point", 3, " [m]")
    v_tip = _vector(impact_velocity, "reference.impact_velocity", 3, " [m/s]")
    td = _positive(period, "reference.period")
    ts = _positive(overrun, "reference.overrun")
    seed_q = _vector(q_seed, "reference.q_seed", n, " [rad]")
    e = validate_restitution(restitution, "impact.restitution")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2000:
        raise ConfigError("samples", f"expected an integer >= 2000, got {samples!r}")

    f_point = float(surface.distance(point))
    if abs(f_point) > CONTACT_TOL:
        raise ReferenceError(
            f"impact point {point.tolist()} m is not on the surface: signed distance "
            f"f = {f_point:.6g} m (|f| must be <= {CONTACT_TOL:g} m)"
        )
    try:
        q_impact = np.asarray(robot.inverse_kinematics(point, seed_q), dtype=np.float64)
    except ImpactPBError as err:
        raise ReferenceError(
            f"impact point {point.tolist()} m cannot be reached from q_seed "
            f"{seed_q.tolist()}: {err}"
        ) from err
    sigma = float(robot.min_singular_value(q_impact))
    if sigma < min_singular_value:
        raise ReferenceError(
            f"impact posture q = {q_impact.tolist()} rad is near a singularity: smallest "
            f"singular value of J is {sigma:.3e} m/rad < {min_singular_value:g} m/rad"
        )
    jac = np.asarray(robot.tip_jacobian(q_impact), dtype=np.float64)
    v_pre, *_ = np.linalg.lstsq(jac, v_tip, rcond=None)  # least-norm J⁺ v_tip
    achieved = jac @ v_pre
    miss = float(np.linalg.norm(achieved - v_tip))
    if miss > VELOCITY_TOL:
        raise ReferenceError(
            f"impact velocity {v_tip.tolist()} m/s is not achievable at the impact posture: "
            f"the closest tip velocity J q̇ is {np.round(achieved, 9).tolist()} m/s (error "
            f"{miss:.3e} m/s); give a velocity the arm can produce there (e.g. in the plane "
            f"of a planar arm)"
        )
    x_impact = np.asarray(robot.tip_position(q_impact), dtype=np.float64)
    normal = np.asarray(surface.normal(x_impact), dtype=np.float64)
    vn = float(normal @ achieved)
    if not vn < -VELOCITY_TOL:
        raise ReferenceError(
            f"impact velocity {v_tip.tolist()} m/s does not enter the surface: its normal "
            f"component n·v = {vn:+.6g} m/s must be < 0 (below -{VELOCITY_TOL:g} m/s; "
            f"n = {normal.tolist()} points into free space)"
        )
    try:
        phi_true = np.asarray(impact_map(robot, q_impact, surface, e), dtype=np.float64)
    except ImpactPBError as err:
        raise ReferenceError(f"impact map at the impact posture failed: {err}") from err
    phi_h = _phi_hat(robot, surface, q_impact, phi_hat, e, phi_true)
    v_post = phi_h @ v_pre  # eq. (12)
    reference = CubicImpactReference(q_impact, v_post, v_pre, td, ts)

    profile: DistanceProfile = check_distance_profile(robot, surface, reference, samples)
    c_v = velocity_condition_constant(reference)
    c_w = functools.partial(
        distance_condition_constant, robot, surface, reference, times=cwmax_times,
        samples=cwmax_samples, seed=seed,
    )
    exit_speed = float(normal @ (jac @ v_post))
    return DesignedReference(
        reference=reference,
        impact_point=_frozen(x_impact),
        impact_velocity=_frozen(achieved),
        q_impact=reference.q_impact,
        v_pre=reference.v_pre,
        v_post=reference.v_post,
        phi_hat=_frozen(phi_h),
        phi=_frozen(phi_true),
        restitution=e,
        min_singular_value=sigma,
        normal_impact_speed=-vn,
        normal_exit_speed=exit_speed,
        min_distance_free=profile.min_free,
        max_distance_inside=profile.max_inside,
        max_travel=profile.max_travel,
        max_travel_phase=profile.max_travel_phase,
        c_v=c_v.value,
        c_v_phase=c_v.phase,
        c_wmax_estimate=c_w,
    )
