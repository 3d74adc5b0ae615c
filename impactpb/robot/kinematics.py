"""The tip kinematics of the robot: x(q), J(q), ẋ = J q̇, distance to singularities, IK.

:class:`TipKinematics` evaluates, on the model of :class:`~impactpb.robot.model.RobotModel`,
the tip position x(q) in the world frame, its Jacobian J(q) = ∂x/∂q (LOCAL_WORLD_ALIGNED,
linear part) and velocity ẋ = J(q) q̇, the smallest singular value and the manipulability of
J, and the inverse kinematics of the tip position (solved by :mod:`impactpb.robot.ik`).
Every method accepts a single state ``(n,)`` or a batch ``(B, n)`` and answers in kind.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from impactpb.robot.ik import TipChain, solve_inverse_kinematics
from impactpb.robot.inputs import FloatArray
from impactpb.robot.model import RobotModel


class TipKinematics(RobotModel):
    """The tip kinematics of a :class:`RobotModel` (see the module docstring)."""

    def tip_position(self, q: ArrayLike) -> FloatArray:
        """Tip position x(q) in the world frame.

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            (3,) or (B, 3) [m].
        """
        qa, single = self._as_states("q", q)
        if single:
            return self._tip_position(qa)
        return np.stack([self._tip_position(qb) for qb in qa])

    def _tip_position(self, q: FloatArray) -> FloatArray:
        pin.forwardKinematics(self._model, self._data, q)
        placement = pin.updateFramePlacement(self._model, self._data, self._tip_frame_id)
        return np.array(placement.translation)

    @property
    def reach(self) -> float:
        """The arm's length scale [m]: the sum of the link lengths from the first joint to the tip.

        The distances between consecutive joint origins along the tip's chain plus the tip's
        offset from its joint (from the model's placements, posture-free): an upper bound of
        the tip's distance from the first joint, the scale of the arm's geometric tolerances
        (:func:`impactpb.reference.design.contact_tolerance`).
        """
        model = self._model
        frame = model.frames[self._tip_frame_id]
        total = float(np.linalg.norm(frame.placement.translation))
        joint = int(frame.parentJoint)
        while joint > 0 and int(model.parents[joint]) > 0:
            total += float(np.linalg.norm(model.jointPlacements[joint].translation))
            joint = int(model.parents[joint])
        return total

    def tip_jacobian(self, q: ArrayLike) -> FloatArray:
        """Tip Jacobian J(q) = ∂x/∂q: linear part, LOCAL_WORLD_ALIGNED.

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            (3, n) or (B, 3, n) [m/rad].
        """
        qa, single = self._as_states("q", q)
        if single:
            return self._tip_jacobian(qa)
        return np.stack([self._tip_jacobian(qb) for qb in qa])

    def _tip_jacobian(self, q: FloatArray) -> FloatArray:
        jac = pin.computeFrameJacobian(
            self._model, self._data, q, self._tip_frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        # reshape: eigenpy returns a one-column matrix (n = 1) as a 1-D vector
        return np.array(jac, dtype=np.float64).reshape(6, self._n)[:3]

    def tip_velocity(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """Tip velocity ẋ = J(q) q̇ in the world frame.

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].

        Returns:
            (3,) or (B, 3) [m/s].
        """
        qa, va, single = self._as_pair("q", q, "v", v)
        if single:
            return self._tip_velocity(qa, va)
        return np.stack([self._tip_velocity(qb, vb) for qb, vb in zip(qa, va)])

    def _tip_velocity(self, q: FloatArray, v: FloatArray) -> FloatArray:
        pin.forwardKinematics(self._model, self._data, q, v)
        motion = pin.getFrameVelocity(
            self._model, self._data, self._tip_frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        return np.array(motion.linear)

    def min_singular_value(self, q: ArrayLike) -> FloatArray | float:
        """Smallest singular value of the tip Jacobian (distance to a singularity).

        For n < 3 the Jacobian has n singular values and this is the smallest of them.

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            A float, or (B,) for a batch [m/rad].
        """
        sv = np.linalg.svd(self.tip_jacobian(q), compute_uv=False)
        return float(sv[-1]) if sv.ndim == 1 else np.asarray(sv[:, -1], dtype=float)

    def manipulability(self, q: ArrayLike) -> FloatArray | float:
        """Yoshikawa's manipulability of the tip position: product of J's singular values.

        Equals sqrt(det(J Jᵀ)) for n ≥ 3 and sqrt(det(Jᵀ J)) for n < 3.

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            A float, or (B,) for a batch [m^k/rad^k], k = min(3, n).
        """
        sv = np.linalg.svd(self.tip_jacobian(q), compute_uv=False)
        return float(np.prod(sv)) if sv.ndim == 1 else np.asarray(np.prod(sv, axis=1), dtype=float)

    def inverse_kinematics(
        self,
        target: ArrayLike,
        q_seed: ArrayLike,
        tol: float = 1e-10,
        max_iter: int = 200,
        damping: float = 1e-6,
        respect_limits: bool = True,
        singular_tol: float = 1e-6,
    ) -> FloatArray:
        """Joint configuration that puts the tip at ``target`` (damped least squares).

        Levenberg–Marquardt on the tip position: ``Δq = Jᵀ (J Jᵀ + λ I)⁻¹ (x* − x(q))``,
        with λ starting at ``damping`` and raised ×10 whenever a step does not reduce the
        error (lowered ×10 after a successful one); see :mod:`impactpb.robot.ik`. With
        ``respect_limits`` every iterate is clipped to the joint limits. For a redundant arm
        the answer is the solution reached from ``q_seed``, not a particular optimum.

        Args:
            target: Desired tip position in the world frame (3,) [m].
            q_seed: Initial guess (n,) [rad] (clipped to the limits if ``respect_limits``).
            tol: Convergence threshold on ‖x(q) − target‖ [m].
            max_iter: Maximum number of accepted or rejected steps.
            damping: Initial regularisation λ added to J Jᵀ [m²].
            respect_limits: Keep iterates inside ``[lower_limits, upper_limits]``.
            singular_tol: A solution whose smallest Jacobian singular value is below this
                [m/rad] is rejected as singular.

        Returns:
            q (n,) [rad] with ‖x(q) − target‖ ≤ tol.

        Raises:
            InputError: Bad arguments (shape, non-finite, non-positive tolerances).
            KinematicsError: No convergence within ``max_iter`` (target out of reach or
                blocked by limits), or convergence onto a singular configuration.
        """
        chain = TipChain(
            position=self._tip_position,
            jacobian=self._tip_jacobian,
            lower=self._lower,
            upper=self._upper,
            joint_names=self._joint_names,
        )
        return solve_inverse_kinematics(
            chain,
            target,
            q_seed,
            tol=tol,
            max_iter=max_iter,
            damping=damping,
            respect_limits=respect_limits,
            singular_tol=singular_tol,
        )
