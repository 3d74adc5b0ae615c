"""Velocity and effort limits of the arm's joints, read with yourdfpy and checked by Pinocchio.

The URDF's ``<limit velocity effort>`` of each free joint is read with ``yourdfpy`` (an
independent URDF parser) and cross-checked against the limits Pinocchio's URDF parser put
in ``model.velocityLimit`` / ``model.effortLimit``: a disagreement is a
:class:`~impactpb.errors.URDFError` naming the joint. A joint without a ``<limit>`` (or with
a zero limit, which URDF tools write for "none") is unlimited: ``inf``. A robot built from
a Pinocchio model without a URDF takes the model's limits (Pinocchio's "no limit",
``±max double``, read as ``inf``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impactpb.errors import URDFError

__all__ = ["JointLimits", "joint_limits"]

FloatArray = NDArray[np.float64]

#: Relative tolerance of the yourdfpy / Pinocchio cross-check.
CROSS_CHECK_RTOL = 1e-9


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits of the free joints, in q order.

    Attributes:
        velocity: ``|q̇_j|`` limit ``(n,)`` [rad/s] or [m/s] (``inf``: none).
        effort: ``|τ_j|`` limit ``(n,)`` [N·m] or [N] (``inf``: none).
        source: ``"yourdfpy"`` (read from the URDF) or ``"pinocchio"`` (the model's).
    """

    velocity: FloatArray
    effort: FloatArray
    source: str


def _unlimited(values: Any) -> FloatArray:
    """Limits with 0, NaN and Pinocchio's ``max double`` read as ``inf``."""
    a = np.array(values, dtype=np.float64)
    a[~np.isfinite(a) | (a <= 0.0) | (a >= 1e300)] = np.inf
    a.setflags(write=False)
    return a


def _model_limits(model: Any, joint_names: tuple[str, ...]) -> tuple[FloatArray, FloatArray]:
    """The model's ``velocityLimit`` / ``effortLimit`` of each named (1-DoF) joint."""
    idx = [model.joints[model.getJointId(name)].idx_v for name in joint_names]
    return (_unlimited(np.asarray(model.velocityLimit)[idx]),
            _unlimited(np.asarray(model.effortLimit)[idx]))


def _urdf_limits(path: Path, joint_names: tuple[str, ...]) -> tuple[FloatArray, FloatArray]:
    """``<limit velocity effort>`` of each named joint, read with yourdfpy."""
    import yourdfpy

    try:
        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                                  build_collision_scene_graph=False,
                                  load_collision_meshes=False)
    except Exception as err:  # yourdfpy raises many types on a bad file
        raise URDFError(path, f"yourdfpy cannot read it: {err}") from err
    vel, eff = [], []
    for name in joint_names:
        joint = urdf.joint_map.get(name)
        limit = None if joint is None else joint.limit
        vel.append(np.nan if limit is None or limit.velocity is None else limit.velocity)
        eff.append(np.nan if limit is None or limit.effort is None else limit.effort)
    return _unlimited(vel), _unlimited(eff)


def joint_limits(model: Any, joint_names: tuple[str, ...],
                 urdf_path: Path | None) -> JointLimits:
    """The velocity and effort limits of the free joints.

    Args:
        model: The Pinocchio model (after locking).
        joint_names: The free joints, in q order.
        urdf_path: The URDF the model was read from, or None.

    Returns:
        The limits.

    Raises:
        URDFError: yourdfpy cannot read the URDF, or its limits disagree with Pinocchio's.
    """
    pin_v, pin_e = _model_limits(model, joint_names)
    if urdf_path is None:
        return JointLimits(pin_v, pin_e, "pinocchio")
    vel, eff = _urdf_limits(urdf_path, joint_names)
    for kind, ours, theirs in (("velocity", vel, pin_v), ("effort", eff, pin_e)):
        both = np.isfinite(ours) & np.isfinite(theirs)
        bad = np.flatnonzero(both & ~np.isclose(ours, theirs, rtol=CROSS_CHECK_RTOL, atol=0.0))
        if bad.size:
            j = int(bad[0])
            raise URDFError(urdf_path, f"joint {joint_names[j]}: {kind} limit {ours[j]:g} "
                            f"(yourdfpy) but {theirs[j]:g} in Pinocchio's model")
    return JointLimits(vel, eff, "yourdfpy")
