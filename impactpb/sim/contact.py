"""Sustained contact: constrained dynamics on ``f(x(q)) = 0``, projection, contact force.

While a robot rests on (or slides along) the surface, its tip obeys the bilateral
constraint ``φ(q) = f(x(q)) = 0``. Differentiating twice,

    ``φ̇ = Jn q̇``,   ``φ̈ = Jn q̈ + γ``,   ``γ = nᵀ J̇ q̇ + ṅᵀ ẋ``,

with ``Jn = n(x)ᵀ J(q)`` (1, n), ``J̇ q̇`` the classical tip acceleration at ``q̈ = 0`` and
``ṅ = Surface.normal_rate(x, ẋ)`` the curvature term (0 on a plane). The constrained
dynamics (docs/architecture.md, "Physics conventions") is Pinocchio's

    ``pin.forwardDynamics(model, data, q, v, τ − D q̇, Jn, γ, 0)``

which solves ``[M Jnᵀ; Jn 0] [q̈; −λ] = [τ − D q̇ − b; −γ]``: ``Jn q̈ = −γ`` (so ``φ̈ = 0``)
and ``M q̈ + b + D q̇ = τ + Jnᵀ λ``. The multiplier ``λ = data.lambda_c[0]`` [N] is the
normal contact force on the tip along ``+n`` (into free space): **λ > 0 pushes the robot
away from the surface (compression), λ < 0 would pull it in (tension)**, so the contact
releases when λ turns negative (the sign is checked in the tests against a robot resting
on a floor under gravity).

The RK4 integration of the index-1 system drifts off ``φ = 0`` by the truncation error;
:meth:`ContactDynamics.project` removes it after every step: a Gauss-Newton projection of
``q`` onto ``f = 0`` along ``Jnᵀ`` and the M-orthogonal projection of ``q̇`` onto
``Jn q̇ = 0`` (the e = 0 impact map, ``pin.impulseDynamics(..., Jn, 0, 0)``, which leaves
the tangential motion and its kinetic energy unchanged).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from impactpb.robot import Robot
from impactpb.surfaces import Plane, Surface

__all__ = ["ContactDynamics"]

FloatArray = NDArray[np.float64]

_LWA = pin.LOCAL_WORLD_ALIGNED

#: Target of the position projection: |f| below this [m] (or no further progress).
PROJECTION_TOL = 1e-15
#: Gauss-Newton iterations of the position projection.
PROJECTION_ITERATIONS = 6
#: Largest h·λ_max of one RK4 substep in contact, λ_max the fastest decay rate of the
#: damping (largest eigenvalue of M⁻¹D); RK4 is stable up to 2.78 on the negative axis.
DAMPING_STEP = 1.0


class ContactDynamics:
    """Constrained dynamics of one robot whose tip is held on the surface.

    Args:
        robot: The robot (its model, with a private ``pin.Data``).
        surface: The surface.

    """

    def __init__(self, robot: Robot, surface: Surface) -> None:
        self.model = robot.model
        self.data = robot.model.createData()
        self.frame = int(robot.tip_frame_id)
        self.surface = surface
        self.n = int(robot.n)
        self.damping = np.array(robot.damping, dtype=np.float64)
        self._damped = bool(np.any(self.damping != 0.0))
        self._zero = np.zeros(self.n)
        self._jn = np.empty((1, self.n))
        self._gamma = np.empty(1)
        self._plane = isinstance(surface, Plane)
        self._key: tuple[bytes, bytes, bytes] | None = None
        self._last: tuple[FloatArray, float] = (np.zeros(self.n), math.nan)

    def constraint(self, q: FloatArray, v: FloatArray) -> tuple[float, FloatArray, float, float]:
        """Constraint terms at a state.

        Args:
            q: Joint positions (n,) [rad].
            v: Joint velocities (n,) [rad/s].

        Returns:
            ``(f [m], Jn (n,) [m/rad], ḟ = Jn q̇ [m/s], γ [m/s²])``.
        """
        model, data, frame = self.model, self.data, self.frame
        pin.computeJointJacobians(model, data, q)
        pin.forwardKinematics(model, data, q, v, self._zero)
        x = pin.updateFramePlacement(model, data, frame).translation
        jac = pin.getFrameJacobian(model, data, frame, _LWA)[:3]
        xd = pin.getFrameVelocity(model, data, frame, _LWA).linear
        acc = pin.getFrameClassicalAcceleration(model, data, frame, _LWA).linear
        f, nrm = self.surface.distance_and_normal(x)
        nrm = np.asarray(nrm, dtype=np.float64)
        jn = nrm @ jac
        gamma = float(nrm @ acc)
        if not self._plane:
            gamma += float(np.asarray(self.surface.normal_rate(x, xd), dtype=np.float64) @ xd)
        return float(f), jn, float(nrm @ xd), gamma

    def step(
        self,
        q: FloatArray,
        v: FloatArray,
        tau: FloatArray,
        h: float,
        q_out: FloatArray,
        v_out: FloatArray,
    ) -> float:
        """One classical RK4 step of length ``h`` [s] of the constrained dynamics.

        With joint damping the step is cut into substeps of ``h·λ_max <= DAMPING_STEP``
        (explicit RK4 on a stiff damping diverges; the free flight's exponential scheme is
        in the kernel, contact is rare enough to pay the substeps).

        Args:
            q: Start positions (n,) [rad] (not modified).
            v: Start velocities (n,) [rad/s] (not modified).
            tau: Torque held over the step (n,) [N·m].
            h: Step length [s].
            q_out: Receives the end positions (n,) [rad] (before :meth:`project`).
            v_out: Receives the end velocities (n,) [rad/s].

        Returns:
            The contact force λ [N] at the start of the step.
        """
        parts = self._substeps(q, h)
        if parts == 1:
            return self._rk4(q, v, tau, h, q_out, v_out)
        lam0 = self._rk4(q, v, tau, h / parts, q_out, v_out)
        for _ in range(parts - 1):
            self._rk4(q_out.copy(), v_out.copy(), tau, h / parts, q_out, v_out)
        return lam0

    def _substeps(self, q: FloatArray, h: float) -> int:
        """RK4 substeps that keep ``h·λ_max`` of the damping within ``DAMPING_STEP``."""
        if not self._damped:
            return 1
        mass = pin.crba(self.model, self.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        # λ_max(M⁻¹D) = ‖C⁻¹ √D‖₂² with M = C Cᵀ
        scaled = np.linalg.solve(np.linalg.cholesky(mass), np.diag(np.sqrt(self.damping)))
        rate = float(np.linalg.norm(scaled, 2) ** 2)
        return max(1, math.ceil(h * rate / DAMPING_STEP))

    def _rk4(
        self,
        q: FloatArray,
        v: FloatArray,
        tau: FloatArray,
        h: float,
        q_out: FloatArray,
        v_out: FloatArray,
    ) -> float:
        """One classical RK4 step (see :meth:`step`); returns λ [N] at its start."""
        half = 0.5 * h
        a1, lam0 = self.solve(q, v, tau)
        q2, v2 = q + half * v, v + half * a1
        a2 = self.solve(q2, v2, tau)[0]
        q3, v3 = q + half * v2, v + half * a2
        a3 = self.solve(q3, v3, tau)[0]
        q4, v4 = q + h * v3, v + h * a3
        a4 = self.solve(q4, v4, tau)[0]
        sixth = h / 6.0
        q_out[:] = q + ((v2 + v3) * 2.0 + v + v4) * sixth
        v_out[:] = v + ((a2 + a3) * 2.0 + a1 + a4) * sixth
        return lam0

    def solve(self, q: FloatArray, v: FloatArray, tau: FloatArray) -> tuple[FloatArray, float]:
        """Constrained acceleration (n,) [rad/s²] and normal contact force λ [N].

        Args:
            q: Joint positions (n,) [rad].
            v: Joint velocities (n,) [rad/s].
            tau: Joint torques (n,) [N·m].
        """
        key = (q.tobytes(), v.tobytes(), tau.tobytes())
        if key == self._key:  # the same state and torque as the last call (a tick, then
            return self._last  # the first stage of the next step)
        _, jn, _, gamma = self.constraint(q, v)
        self._jn[0] = jn
        self._gamma[0] = gamma
        tau_eff = tau - self.damping * v if self._damped else tau
        a: FloatArray = pin.forwardDynamics(
            self.model, self.data, q, v, tau_eff, self._jn, self._gamma, 0.0
        )
        a.setflags(write=False)
        out = (a, float(self.data.lambda_c[0]))
        self._key, self._last = key, out
        return out

    def force(self, q: FloatArray, v: FloatArray, tau: FloatArray) -> float:
        """Normal contact force λ [N] (> 0 compressive) at a state under torque ``tau`` [N·m]."""
        return self.solve(q, v, tau)[1]

    def project(self, q: FloatArray, v: FloatArray) -> float:
        """Project a state onto the constraint manifold, in place.

        Args:
            q: Joint positions (n,) [rad], moved onto ``f = 0``.
            v: Joint velocities (n,) [rad/s], made to satisfy ``Jn q̇ = 0`` (M-orthogonally).

        Returns:
            ``|f|`` before the projection [m] (the drift it removed).
        """
        model, data, frame = self.model, self.data, self.frame
        drift = math.nan
        jn = self._jn
        for it in range(PROJECTION_ITERATIONS):
            pin.computeJointJacobians(model, data, q)
            x = pin.updateFramePlacement(model, data, frame).translation
            dist, nrm = self.surface.distance_and_normal(x)
            f = float(dist)
            if it == 0:
                drift = abs(f)
            jn[0] = np.asarray(nrm, dtype=np.float64) @ pin.getFrameJacobian(
                model, data, frame, _LWA
            )[:3]
            if abs(f) <= PROJECTION_TOL:
                break
            q -= jn[0] * (f / float(jn[0] @ jn[0]))
        v[:] = pin.impulseDynamics(model, data, q, v, jn, 0.0, 0.0)
        return drift
