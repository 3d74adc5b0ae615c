"""The checks that a Pinocchio model is an arm impactpb can simulate.

A fixed-base arm of revolute/prismatic joints (``nq == nv == n``), a tip frame that moves
with it, a finite gravity vector, per-joint damping and armature vectors ``>= 0``, and a
positive-definite mass matrix R(q) of eq. (3) (every joint moves some inertia). Each check
raises a :class:`~impactpb.errors.URDFError` naming the source and what is wrong.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from impactpb.errors import URDFError
from impactpb.robot.frames import find_frame, movable_frame_names
from impactpb.robot.inputs import FloatArray, describe, to_float

Source = str | Path | None
"""What the model came from (URDF path or robot name), for the error messages."""


def check_joints(model: pin.Model, source: Source) -> int:
    """Every joint has one configuration and one velocity coordinate.

    Args:
        model: The model.
        source: For the error message.

    Returns:
        The number of joints n.

    Raises:
        URDFError: A joint with nq or nv != 1, nq != nv, or no joint at all.
    """
    for joint_id in range(1, model.njoints):
        joint = model.joints[joint_id]
        if joint.nq != 1 or joint.nv != 1:
            raise URDFError(
                source,
                f"joint {model.names[joint_id]!r} ({joint.shortname()}) has nq = {joint.nq}, "
                f"nv = {joint.nv}: impactpb needs a fixed-base arm of revolute/prismatic "
                "joints (nq == nv)",
            )
    if model.nq != model.nv or model.nv == 0:
        raise URDFError(
            source, f"expected a fixed-base arm, got nq = {model.nq}, nv = {model.nv}"
        )
    return int(model.nv)


def check_tip_frame(model: pin.Model, tip_frame: str, source: Source) -> int:
    """The tip frame exists and moves with at least one joint.

    Args:
        model: The model.
        tip_frame: Frame name.
        source: For the error message.

    Returns:
        The Pinocchio index of the frame.

    Raises:
        URDFError: Unknown frame, or a frame fixed to the base (the message lists the frames
            that move with the arm).
    """
    frame_id = find_frame(model, tip_frame) if isinstance(tip_frame, str) else None
    if frame_id is None:
        raise URDFError(
            source,
            f"unknown tip frame {tip_frame!r}; frames that move with the arm: "
            f"{', '.join(movable_frame_names(model))}",
        )
    if model.frames[frame_id].parentJoint == 0:
        raise URDFError(
            source,
            f"tip frame {tip_frame!r} is fixed to the base and never moves; frames that "
            f"move with the arm: {', '.join(movable_frame_names(model))}",
        )
    return int(frame_id)


def check_gravity(gravity: ArrayLike, source: Source) -> FloatArray:
    """Gravity in the world frame: 3 finite values.

    Args:
        gravity: The argument [m/s²].
        source: For the error message.

    Returns:
        The vector (3,) [m/s²].

    Raises:
        URDFError: Another shape, or a non-finite value.
    """
    g = to_float(gravity)
    if g is None or g.shape != (3,) or not np.all(np.isfinite(g)):
        raise URDFError(
            source, f"gravity: expected 3 finite values [m/s^2], got {describe(gravity)}"
        )
    return g


def joint_vector(
    source: Source,
    label: str,
    value: ArrayLike | None,
    default: ArrayLike,
    unit: str,
    n: int,
) -> FloatArray:
    """A per-joint vector argument (damping, armature): (n,), finite, >= 0.

    Args:
        source: For the error message.
        label: Argument name.
        value: The argument, or None for ``default``.
        default: The model's own values.
        unit: Unit of a revolute joint's entry, for the error message.
        n: Number of joints.

    Returns:
        The vector (n,).

    Raises:
        URDFError: Another shape, a non-finite or a negative value.
    """
    if value is None:
        return np.array(default, dtype=float)
    arr = to_float(value)
    if arr is None or arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise URDFError(
            source,
            f"{label}: expected {n} finite values >= 0 [{unit}] for a "
            f"{n}-joint robot, got {describe(value)}",
        )
    if np.any(arr < 0):
        raise URDFError(source, f"{label}: values must be >= 0, got {arr.tolist()}")
    return arr


def check_mass_matrix(model: pin.Model, data: pin.Data, source: Source) -> None:
    """R(q) must be positive definite: every joint has to move some inertia.

    R(q) (CRBA, armature included) is checked at q = 0 (clipped to the limits) and at two
    seeded random configurations inside the limits (±π for an unlimited joint).

    Args:
        model: The model (gravity, damping and armature already set).
        data: Its data (scratch space).
        source: For the error message.

    Raises:
        URDFError: A singular R(q), naming the joints that move no mass when it can.
    """
    n = int(model.nv)
    lower, upper = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    rng = np.random.default_rng(0)
    # unlimited joints (±inf, or Pinocchio's ±DBL_MAX default of a model built in code)
    lo = np.where(np.abs(lower) < 1e6, lower, -math.pi)
    hi = np.where(np.abs(upper) < 1e6, upper, math.pi)
    rows, cols = np.tril_indices(n, -1)
    samples = [np.clip(np.zeros(n), lo, hi)] + [rng.uniform(lo, hi) for _ in range(2)]
    for q in samples:
        m = np.array(pin.crba(model, data, q))
        m[rows, cols] = m[cols, rows]  # CRBA fills the upper triangle: mirror it
        eig = np.linalg.eigvalsh(m)
        if not np.all(np.isfinite(eig)) or eig[0] <= 1e-12 * max(float(eig[-1]), 1e-300):
            raise URDFError(
                source,
                f"the mass matrix is singular at q = {np.round(q, 4).tolist()} "
                f"(smallest eigenvalue {eig[0]:.3e}): {_massless_joints(model, m)}; give the "
                "links they carry an <inertial> with mass > 0",
            )


def _massless_joints(model: pin.Model, m: FloatArray) -> str:
    """Which joints of a singular R(q) move no mass (a near-zero diagonal entry), in words."""
    diag = np.diag(m)
    names = [model.names[i] for i in range(1, model.njoints)]
    suspects = [
        name for name, d in zip(names, diag) if d <= 1e-12 * max(float(diag.max()), 1e-300)
    ]
    if len(suspects) == 1:
        return f"joint {suspects[0]!r} moves no mass"
    if suspects:
        return f"joints {', '.join(map(repr, suspects))} move no mass"
    return "a combination of joints moves no mass"
