"""Pinocchio evaluations of the tip terms of the impact law on a private ``pin.Data``.

:func:`one_state_terms` is the lean path of a single impact (the simulator applies the law
at every impact); :func:`drift_terms` gives the tip kinematics that the normal drift
``γ = J̇n q̇`` of sustained contact needs. A ``pin.Data`` must not be shared between threads.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

if TYPE_CHECKING:  # typing only: any object with the Robot API works at run time
    from impactpb.robot import Robot

FloatArray = npt.NDArray[np.float64]


def one_state_terms(
    robot: Robot, data: Any, q: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Tip position (1, 3), Jacobian (1, 3, n) and mass matrix (1, n, n) of one state.

    The Pinocchio calls of ``Robot.tip_position`` / ``tip_jacobian`` / ``mass_matrix``
    (so the same numbers) on ``data``, without their argument handling.

    Args:
        robot: The robot.
        data: A ``pin.Data`` of ``robot.model`` (overwritten).
        q: Configuration (n,) [rad].

    Returns:
        ``(x, J, M)`` in [m], [m/rad], [kg·m²].
    """
    model = robot.model
    n = int(robot.n)
    frame = int(robot.tip_frame_id)
    pin.forwardKinematics(model, data, q)
    x = np.array(pin.updateFramePlacement(model, data, frame).translation).reshape(1, 3)
    jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
    jac3 = np.array(jac[:3]).reshape(1, 3, n)
    mass = np.array(pin.crba(model, data, q)).reshape(1, n, n)
    rows, cols = robot._lower_triangle
    mass[:, rows, cols] = mass[:, cols, rows]  # CRBA fills the upper triangle: mirror it
    return x, jac3, mass


def drift_terms(
    robot: Robot, data: Any, qb: FloatArray, vb: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Tip position x, velocity ẋ and classical acceleration ``J̇ q̇`` (at q̈ = 0) of a batch.

    Args:
        robot: The robot.
        data: A ``pin.Data`` of ``robot.model`` (overwritten).
        qb: Configurations (B, n) [rad].
        vb: Joint velocities (B, n) [rad/s].

    Returns:
        ``(x, ẋ, J̇ q̇)``, each (B, 3), in [m], [m/s], [m/s²] (world-aligned).
    """
    model = robot.model
    frame = int(robot.tip_frame_id)
    zero = np.zeros(qb.shape[1])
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
    return x, xdot, jdot_v
