"""The node a meshcat scene is made of, and the colours of the scene.

Every node lives under one scene root (``"impactpb"``); its placement is in the robot's
world frame [m] (the root carries ``viewer_T_world``, see :mod:`~.framing`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

__all__ = ["COLORS", "SceneNode"]

#: Colours used by the scene (0xRRGGBB).
COLORS: dict[str, int] = {
    "surface": 0x8FA3B8,  # blue-grey wall
    "desired": 0x1F9E3A,  # green: desired tip path x_d = f(q_r)
    "actual": 0xD62728,  # red: actual tip trace
    "impact": 0x7B2CBF,  # violet: impact points
}


@dataclass(frozen=True)
class SceneNode:
    """One meshcat object and its fixed placement.

    Attributes:
        path: Path below the scene root, e.g. ``"robot/0/link1_0"``.
        obj: The meshcat object (a :class:`meshcat.geometry.Object`) to ``set_object``.
        transform: Placement of the node in the robot's world frame, (4, 4) homogeneous [m].
        extent: Corners of a box around the object in the robot's world frame (P, 3) [m]
            (used to frame the camera; empty when not needed).
    """

    path: str
    obj: Any
    transform: FloatArray
    extent: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
