"""Build the robot and the surface of a config: the model-based parts of the plant.

Errors that one config field causes while the robot loads (unknown tip frame, unknown
example-robot-data arm, damping of the wrong size, unknown locked joint, URDF file not
found) are mapped to a :class:`~impactpb.errors.ConfigError` naming that field
(:func:`robot_field_error`); problems inside the URDF stay URDFErrors naming the file.

Pinocchio-heavy modules are imported inside the functions.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from impactpb.config.schema import ExperimentConfig
from impactpb.config.schema_robot import RobotConfig
from impactpb.errors import ConfigError, URDFError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.robot import Robot
    from impactpb.surfaces import Surface

__all__ = ["build_surface", "load_robot", "robot_field_error"]


def load_robot(rc: RobotConfig) -> Robot:
    """Load the arm of the ``robot`` section.

    Args:
        rc: The resolved ``robot`` section (absolute paths).

    Returns:
        The robot.

    Raises:
        URDFError: The URDF is missing or invalid, the tip frame, a locked joint or the
            example-robot-data arm is unknown, or a vector does not fit the arm (see
            :func:`robot_field_error` for the field at fault).
    """
    from impactpb.robot import Robot

    locked: Any = rc.locked_joints
    kwargs: dict[str, Any] = {"gravity": tuple(rc.gravity), "locked_joints": locked}
    if rc.damping is not None:  # None: the URDF's <dynamics damping> (zero if absent)
        kwargs["damping"] = tuple(rc.damping)
    if rc.armature is not None:  # None: no armature
        kwargs["armature"] = tuple(rc.armature)
    if rc.urdf is not None:
        return Robot.from_urdf(
            rc.urdf,
            tip_frame=str(rc.tip_frame),
            package_dirs=list(rc.package_dirs) or None,
            **kwargs,
        )
    return Robot.from_example_robot_data(
        str(rc.example_robot_data), tip_frame=rc.tip_frame,
        locked_joints_replace=rc.locked_joints_replace, **kwargs
    )


def robot_field_error(err: URDFError, from_urdf: bool) -> ConfigError | None:
    """Name the config field behind a robot-loading error, when one field is at fault.

    Problems inside the URDF itself (a negative mass, malformed XML) stay URDFErrors: their
    message names the file, which is what the user must fix.

    Args:
        err: The error of :func:`load_robot`.
        from_urdf: The robot was loaded from ``robot.urdf`` (not example-robot-data).

    Returns:
        The error naming the field, or None when the URDF itself is at fault.
    """
    msg = err.message
    for key in ("damping", "armature", "gravity", "locked_joints"):
        if msg.startswith(key + ":") or msg.startswith(key + "."):
            head, _, rest = msg.partition(": ")
            return ConfigError(f"robot.{head}", rest)
    if msg.startswith("unknown tip frame") or msg.startswith("tip frame"):
        return ConfigError("robot.tip_frame", msg)
    if msg.startswith("unknown example-robot-data arm"):
        known = msg.partition(";")[2].strip()
        return ConfigError("robot.example_robot_data",
                           f"unknown arm {err.path!r}" + (f" ({known})" if known else ""))
    if from_urdf and msg in ("file not found", "not a file"):
        return ConfigError("robot.urdf", f"{err.path}: {msg}")
    return None


def build_surface(config: ExperimentConfig) -> Surface:
    """Build the surface of the ``surface`` section.

    Raises:
        SurfaceError: A surface parameter is invalid.
    """
    from impactpb.surfaces import make_surface

    spec = config.model_dump(mode="python")["surface"]
    return make_surface(spec, "surface")
