"""The rigid-body dynamics (3) of the robot and its energy, single or batched.

:class:`RobotDynamics` evaluates, on the model of :class:`~impactpb.robot.model.RobotModel`,
the quantities of the paper's dynamics (3), ``R(q) q̈ + C(q, q̇) q̇ + D q̇ + g(q) = τ``:

- ``mass_matrix`` R(q) (CRBA), ``bias_forces`` C(q, q̇) q̇ + g(q) (RNEA with q̈ = 0),
  ``gravity_torque`` g(q), ``forward_dynamics`` (ABA with τ − D q̇),
  ``inverse_dynamics`` (RNEA + D q̇);
- kinetic and potential energy consistent with the model's gravity (KE + PE is conserved by
  the passive undamped dynamics).

Every method accepts a single state ``(n,)`` or a batch ``(B, n)`` and answers in kind.
Batched forward/inverse dynamics go through the ``pin.ModelPool`` of
:class:`impactpb.threads.ModelPools` and ``pin.abaInParallel`` / ``pin.rneaInParallel``,
whose arrays are column-major ``(n, B)``: the transposition happens only at that call. A
single state uses the same Pinocchio variants, so single == batched bitwise.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from impactpb.robot.inputs import FloatArray
from impactpb.robot.model import RobotModel
from impactpb.threads import BatchPool


class RobotDynamics(RobotModel):
    """The dynamics (3) and the energy of a :class:`RobotModel` (see the module docstring)."""

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """Joint-space inertia matrix R(q) of eq. (3) (CRBA, symmetrised).

        Args:
            q: Configuration (n,) or (B, n) [rad] or [m].

        Returns:
            (n, n) or (B, n, n) [kg·m²].
        """
        qa, single = self._as_states("q", q)
        model, data = self._model, self._data
        rows, cols = self._lower_triangle  # CRBA fills the upper triangle: mirror it
        if single:
            m = np.array(pin.crba(model, data, qa))
            m[rows, cols] = m[cols, rows]
            return m
        out = np.empty((qa.shape[0], self._n, self._n))
        for b in range(qa.shape[0]):
            out[b] = pin.crba(model, data, qa[b])
        out[:, rows, cols] = out[:, cols, rows]
        return out

    def bias_forces(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """C(q, q̇) q̇ + g(q) of eq. (3): RNEA with q̈ = 0 (gravity included, damping not).

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].

        Returns:
            Generalised forces, same shape [N·m].
        """
        qa, va, single = self._as_pair("q", q, "v", v)
        if single:  # RNEA (not nonLinearEffects) so that single == batched bitwise
            return np.array(pin.rnea(self._model, self._data, qa, va, np.zeros(self._n)))
        return self._rnea_batch(qa, va, np.zeros_like(qa))

    def gravity_torque(self, q: ArrayLike) -> FloatArray:
        """Gravity torque g(q) of eq. (3).

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            Same shape [N·m].
        """
        qa, single = self._as_states("q", q)
        if single:
            return np.array(pin.computeGeneralizedGravity(self._model, self._data, qa))
        zeros = np.zeros_like(qa)
        return self._rnea_batch(qa, zeros, zeros)

    def forward_dynamics(
        self, q: ArrayLike, v: ArrayLike, tau: ArrayLike, threads: int | None = None
    ) -> FloatArray:
        """Joint acceleration q̈ of eq. (3): ABA with the torque τ − D q̇.

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].
            tau: Joint torque, same shape [N·m].
            threads: Threads for a batch (``pin.abaInParallel``); None picks by batch size.

        Returns:
            q̈, same shape [rad/s²].
        """
        qa, va, single = self._as_pair("q", q, "v", v)
        ta = self._as_like("tau", tau, qa.shape)
        tau_eff = ta - va * self._damping
        if single:
            # WORLD convention: the variant abaInParallel runs, so single == batched bitwise
            return np.array(pin.aba(self._model, self._data, qa, va, tau_eff, pin.Convention.WORLD))
        batch = self.batch_pool(qa.shape[0], threads)
        out = np.empty_like(qa)
        # Pinocchio's batched API is column-major (n, B): transpose at this boundary only.
        pin.abaInParallel(batch.threads, batch.pool, qa.T, va.T, tau_eff.T, out.T)
        return out

    def inverse_dynamics(
        self, q: ArrayLike, v: ArrayLike, a: ArrayLike, threads: int | None = None
    ) -> FloatArray:
        """Torque τ of eq. (3) producing q̈ = a: RNEA(q, q̇, a) + D q̇.

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].
            a: Joint acceleration, same shape [rad/s²].
            threads: Threads for a batch; None picks by batch size.

        Returns:
            τ, same shape [N·m].
        """
        qa, va, single = self._as_pair("q", q, "v", v)
        aa = self._as_like("a", a, qa.shape)
        if single:
            return np.array(pin.rnea(self._model, self._data, qa, va, aa)) + self._damping * va
        return self._rnea_batch(qa, va, aa, threads) + va * self._damping

    def batch_pool(self, batch_size: int, threads: int | None = None) -> BatchPool:
        """The cached ``pin.ModelPool`` used for a batch of ``batch_size`` robots.

        See :meth:`impactpb.threads.ModelPools.get`.

        Args:
            batch_size: Number of robots B in the batch.
            threads: Threads; None picks :func:`impactpb.threads.default_threads`. Never
                more than ``batch_size``.

        Returns:
            The pool (cached per thread count, so per batch size with ``threads=None``).

        Raises:
            InputError: ``batch_size`` or ``threads`` is not a positive integer.
        """
        return self._pools.get(batch_size, threads)

    def _rnea_batch(
        self, q: FloatArray, v: FloatArray, a: FloatArray, threads: int | None = None
    ) -> FloatArray:
        """RNEA over a (B, n) batch through the pool (no damping)."""
        batch = self.batch_pool(q.shape[0], threads)
        out = np.empty_like(q)
        pin.rneaInParallel(batch.threads, batch.pool, q.T, v.T, a.T, out.T)
        return out

    # ----------------------------------------------------------------------------------------
    # Energy
    # ----------------------------------------------------------------------------------------

    def kinetic_energy(self, q: ArrayLike, v: ArrayLike) -> FloatArray | float:
        """Kinetic energy ½ q̇ᵀ R(q) q̇.

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].

        Returns:
            A float, or (B,) for a batch [J].
        """
        qa, va, single = self._as_pair("q", q, "v", v)
        model, data = self._model, self._data
        if single:
            return float(pin.computeKineticEnergy(model, data, qa, va))
        return np.array([pin.computeKineticEnergy(model, data, qb, vb) for qb, vb in zip(qa, va)])

    def potential_energy(self, q: ArrayLike) -> FloatArray | float:
        """Gravitational potential energy −Σ mᵢ gᵀ cᵢ(q) for the robot's gravity g.

        Its gradient is the gravity torque g(q) of eq. (3), so KE + PE is conserved by the
        passive, undamped dynamics. The zero is at world height 0 of each link's COM.

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            A float, or (B,) for a batch [J].
        """
        qa, single = self._as_states("q", q)
        model, data = self._model, self._data
        if single:
            return float(pin.computePotentialEnergy(model, data, qa))
        return np.array([pin.computePotentialEnergy(model, data, qb) for qb in qa])
