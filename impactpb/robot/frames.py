"""Frames of a Pinocchio model: lookup by name, the frames that move, added operational frames.

The tip frame of a :class:`~impactpb.robot.Robot` is any frame that moves with the arm (a
link, a fixed joint or an added operational frame); :func:`movable_frame_names` lists the
candidates for error messages and listings, :func:`add_frames` adds the operational frames a
URDF lacks (e.g. a point at the end of the last link).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from impactpb.errors import URDFError

ExtraFrames = Mapping[str, tuple[str, Sequence[float]]]
"""Operational frames to add: ``{name: (parent_frame, (x, y, z) in the parent frame [m])}``."""

_FRAME_TYPE_PREFERENCE = (
    pin.FrameType.BODY,
    pin.FrameType.OP_FRAME,
    pin.FrameType.FIXED_JOINT,
    pin.FrameType.JOINT,
)


def movable_frame_names(model: pin.Model) -> tuple[str, ...]:
    """Names of the frames that move with at least one joint (candidates for a tip frame).

    Args:
        model: A Pinocchio model.

    Returns:
        Frame names in model order, without duplicates.
    """
    names: list[str] = []
    for frame in model.frames:
        if frame.parentJoint > 0 and frame.name not in names:
            names.append(frame.name)
    return tuple(names)


def find_frame(model: pin.Model, name: str) -> int | None:
    """Index of the frame called ``name``, or None.

    A URDF may give a joint and a link the same name (Pinocchio's ``getFrameId`` then raises);
    the link (BODY) frame is preferred, then OP_FRAME, FIXED_JOINT and JOINT frames.

    Args:
        model: A Pinocchio model.
        name: Frame name.

    Returns:
        The frame index, or None if no frame has this name.
    """
    matches = [i for i, frame in enumerate(model.frames) if frame.name == name]
    if not matches:
        return None

    def rank(index: int) -> int:
        ftype = model.frames[index].type
        return _FRAME_TYPE_PREFERENCE.index(ftype) if ftype in _FRAME_TYPE_PREFERENCE else 99

    return min(matches, key=rank)


def add_frames(path: Path, model: pin.Model, extra_frames: ExtraFrames) -> None:
    """Add operational frames given relative to existing frames (in place).

    Args:
        path: The URDF, for the error messages.
        model: The model to extend.
        extra_frames: ``{name: (parent_frame, (x, y, z) [m] in the parent frame)}``.

    Raises:
        URDFError: A malformed entry, a name already taken, an unknown parent frame or an
            offset that is not 3 finite numbers.
    """
    for name, spec in extra_frames.items():
        try:
            parent, offset = spec
        except (TypeError, ValueError) as err:
            raise URDFError(
                path, f"extra_frames.{name}: expected (parent_frame, (x, y, z)), got {spec!r}"
            ) from err
        if find_frame(model, name) is not None:
            raise URDFError(path, f"extra_frames.{name}: a frame with this name already exists")
        parent_id = find_frame(model, parent)
        if parent_id is None:
            raise URDFError(path, f"extra_frames.{name}: unknown parent frame {parent!r}")
        try:
            xyz = np.asarray(offset, dtype=float)
        except (TypeError, ValueError):
            xyz = np.zeros(0)
        if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
            raise URDFError(path, f"extra_frames.{name}: offset must be 3 finite numbers [m]")
        parent_frame = model.frames[parent_id]
        placement = parent_frame.placement * pin.SE3(np.eye(3), xyz)
        model.addFrame(
            pin.Frame(name, parent_frame.parentJoint, parent_id, placement, pin.FrameType.OP_FRAME)
        )
