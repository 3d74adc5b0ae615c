"""The cubic impact reference ``q_r(s)`` of Section V, conditions (10)-(12).

Per joint the cubic polynomial on ``[0, Td]`` with

- ``q_r(0) = q_r(Td) = q_impact`` (eq. (10)), the tip on the surface (eq. (11)),
- ``q̇_r(Td) = v_pre``, the joint velocity that gives the desired tip velocity at impact,
- ``q̇_r(0) = v_post = Φ̂ v_pre`` (eq. (12)), the velocity just after the impact.

On ``(Td, Td + Ts]`` the *same* cubic is continued, so a robot that is late is still
pulled into the surface. For ``s > Td + Ts`` the reference holds
``q_r(Td + Ts)`` with zero velocity and acceleration (a velocity step at ``Td + Ts``;
the paper assumes cycles end before it, eq. (19)). Phases slightly below 0 (down to
:data:`PHASE_TOL`, round-off of an event time) are evaluated on the cubic itself.

It is built from the end conditions only;
:func:`~impactpb.reference.design.design_cubic_reference` finds them from a tip impact
point and velocity.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from impactpb.errors import ConfigError
from impactpb.reference.arguments import frozen, positive_time, vector
from impactpb.reference.protocol import FloatArray

__all__ = ["PHASE_TOL", "CubicImpactReference", "cubic_coefficients"]

#: Negative phases down to this are evaluated on the cubic (event-time round-off) [s].
PHASE_TOL = 1e-9

#: Up to this many joints one phase is evaluated with Python floats instead of numpy
#: calls on a few numbers (bitwise the same result).
SCALAR_HORNER_MAX_JOINTS = 4


def cubic_coefficients(
    q_impact: FloatArray, v_post: FloatArray, v_pre: FloatArray, period: float
) -> FloatArray:
    """Coefficients of the cubic with the end conditions (10) and (12).

    ``c0 = q_impact``, ``c1 = v_post``, ``c2 = −(2 v_post + v_pre)/Td``,
    ``c3 = (v_post + v_pre)/Td²`` give ``q_r(0) = q_r(Td) = q_impact``,
    ``q̇_r(0) = v_post`` and ``q̇_r(Td) = v_pre``.

    Args:
        q_impact: ``q_r(0) = q_r(Td)`` ``(n,)`` [rad].
        v_post: ``q̇_r(0)`` ``(n,)`` [rad/s].
        v_pre: ``q̇_r(Td)`` ``(n,)`` [rad/s].
        period: ``Td`` [s].

    Returns:
        ``(4, n)``; row ``k`` multiplies ``s**k``.
    """
    a, b, td = v_post, v_pre, period
    return np.stack([q_impact, a, -(2.0 * a + b) / td, (a + b) / td**2])


def _horner_rows(c: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Stacked Horner coefficients ``H0…H3`` (3n,) of ``[q_r | q̇_r | q̈_r]``.

    ``out = H0 + s (H1 + s (H2 + s H3))`` with the q̇, q̈ parts of the higher rows zero.
    Every element of a batch is the same sequence of float operations on its own phase,
    so a batch row equals the single evaluation at that phase bit for bit
    (row-independent, no matrix product).
    """
    zeros = np.zeros(c.shape[1])
    dc = (c[1], 2.0 * c[2], 3.0 * c[3])
    ddc = (2.0 * c[2], 6.0 * c[3])
    h0, h1, h2, h3 = (
        np.concatenate(parts)
        for parts in (
            (c[0], dc[0], ddc[0]),
            (c[1], dc[1], ddc[1]),
            (c[2], dc[2], zeros),
            (c[3], zeros, zeros),
        )
    )
    return h0, h1, h2, h3


class CubicImpactReference:
    """Per-joint cubic reference of Section V with the conditions (10) and (12).

    ``q_r(s) = c0 + c1 s + c2 s² + c3 s³`` (:func:`cubic_coefficients`), which gives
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
        q0 = vector(q_impact, "reference.q_impact", unit=" [rad]")
        n = q0.shape[0]
        a = vector(v_post, "reference.v_post", n, " [rad/s]")
        b = vector(v_pre, "reference.v_pre", n, " [rad/s]")
        td = positive_time(period, "reference.period")
        ts = positive_time(overrun, "reference.overrun")
        self.n = int(n)
        self.period = td
        self.overrun = ts
        self.duration = td + ts
        self.q_impact = frozen(q0)
        self.v_post = frozen(a)
        self.v_pre = frozen(b)
        self.coefficients = frozen(cubic_coefficients(q0, a, b, td))
        self._h = _horner_rows(self.coefficients)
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
        return self._evaluate_batch(arr)

    def _evaluate_batch(self, arr: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`evaluate` of a batch of two or more phases ``(B,)`` [s]."""
        n = self.n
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
