"""Joint locking: remove joints from a model at a fixed value (``pin.buildReducedModel``).

Used for the joints of an arm that are not part of the simulated chain (gripper fingers, a
mimic joint). A joint is locked at a given value or at its neutral value (0), which must lie
inside its limits; locking every joint is an error.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pinocchio as pin

from impactpb.errors import URDFError

LockedJoints = Sequence[str] | Mapping[str, float]
"""Joint names to lock at the neutral value, or a mapping name → value [rad] or [m]."""


def lock_joints(
    path: Path, model: pin.Model, locked_joints: LockedJoints | None
) -> tuple[pin.Model, dict[str, float]]:
    """Lock joints with ``pin.buildReducedModel`` at a given or the neutral value.

    Args:
        path: The URDF, for the error messages.
        model: The full model.
        locked_joints: Names (locked at the neutral value) or ``{name: value}`` [rad]/[m];
            None or empty locks nothing.

    Returns:
        The reduced model and the joints locked with their value [rad] or [m] (the model
        itself and ``{}`` when nothing is locked).

    Raises:
        URDFError: A bare string, an unknown joint, a non-numeric value or one outside the
            joint limits, every joint locked, or Pinocchio refusing the reduction.
    """
    if not locked_joints:
        return model, {}
    values = _lock_values(path, model, _requested(path, locked_joints))
    movable = model.njoints - 1
    if len(values) == movable:
        raise URDFError(path, "locked_joints: every joint is locked, nothing is left to move")
    ids, q_ref = reduction(model, values)
    try:
        return pin.buildReducedModel(model, ids, q_ref), values
    except (ValueError, RuntimeError) as err:
        # e.g. a joint and a link sharing one name make Pinocchio's frame lookup ambiguous
        raise URDFError(
            path, f"locked_joints: Pinocchio cannot lock {sorted(values)}: {err}"
        ) from err


def reduction(model: pin.Model, values: Mapping[str, float]) -> tuple[list[int], Any]:
    """The joint ids and the configuration ``pin.buildReducedModel`` locks ``values`` with.

    Args:
        model: The full model.
        values: Checked ``{joint name: value}`` [rad] or [m] (from :func:`lock_joints`).

    Returns:
        The sorted ids of the locked joints and the full configuration (nq,): neutral, with
        each locked joint at its value.
    """
    q_ref = pin.neutral(model)
    for name, value in values.items():
        q_ref[model.joints[model.getJointId(name)].idx_q] = value
    return sorted(model.getJointId(name) for name in values), q_ref


def _requested(path: Path, locked_joints: LockedJoints) -> dict[str, Any]:
    """The argument as ``{name: value or None}`` (None = the neutral value)."""
    if isinstance(locked_joints, str):
        raise URDFError(
            path, f"locked_joints: expected a list of joint names, got the string {locked_joints!r}"
        )
    if isinstance(locked_joints, Mapping):
        return dict(locked_joints)
    return dict.fromkeys(locked_joints)


def _lock_values(path: Path, model: pin.Model, requested: Mapping[str, Any]) -> dict[str, float]:
    """The value each requested joint is locked at, checked against its limits."""
    movable = [model.names[i] for i in range(1, model.njoints)]
    neutral = pin.neutral(model)
    values: dict[str, float] = {}
    for name, raw in requested.items():
        if name not in movable:
            raise URDFError(
                path,
                f"locked_joints: unknown joint {name!r}; movable joints: {', '.join(movable)}",
            )
        joint = model.joints[model.getJointId(name)]
        if raw is None:
            value = float(neutral[joint.idx_q])
        else:
            try:
                value = float(raw)
            except (TypeError, ValueError) as err:
                raise URDFError(
                    path, f"locked_joints.{name}: expected a number, got {raw!r}"
                ) from err
        lower = float(model.lowerPositionLimit[joint.idx_q])
        upper = float(model.upperPositionLimit[joint.idx_q])
        if not math.isfinite(value) or not lower <= value <= upper:
            how = "its neutral value" if raw is None else "value"
            raise URDFError(
                path,
                f"locked_joints.{name}: {how} {value} is outside the joint limits "
                f"[{lower}, {upper}]; give a value inside them",
            )
        values[name] = value
    return values



def merge_locked(defaults: Sequence[str], given: LockedJoints | None,
                 replace: bool = False) -> LockedJoints:
    """The joints to lock: an arm's ``defaults`` plus ``given`` (or ``given`` alone).

    Args:
        defaults: The arm's default locked joints (locked at 0).
        given: Joints asked for: names (locked at 0) or ``{name: value}``; None: none.
        replace: ``given`` replaces the defaults instead of adding to them.

    Returns:
        A list of names, or a mapping when ``given`` is one (defaults at 0 unless given).
    """
    if given is None:
        return list(defaults)
    if replace or isinstance(given, str):  # a bare string: lock_joints reports it
        return given
    if isinstance(given, Mapping):
        return {**{name: 0.0 for name in defaults if name not in given}, **given}
    return list(defaults) + [name for name in given if name not in defaults]
