"""The robot: a fixed-base URDF arm with a tip frame, built from a file or the catalogue.

:class:`Robot` is the only place the plant's rigid-body dynamics are evaluated. It joins
the validated model (:mod:`impactpb.robot.model`), the dynamics (3) and energy
(:mod:`impactpb.robot.dynamics`) and the tip kinematics with inverse kinematics
(:mod:`impactpb.robot.kinematics`), and builds itself from a URDF
(:mod:`impactpb.robot.urdf`) or from an arm of the example-robot-data catalogue
(:mod:`impactpb.robot.catalog`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from numpy.typing import ArrayLike

from impactpb.robot.catalog import ExampleRobotInfo, available, resolve
from impactpb.robot.dynamics import RobotDynamics
from impactpb.robot.frames import ExtraFrames
from impactpb.robot.kinematics import TipKinematics
from impactpb.robot.locking import LockedJoints, merge_locked
from impactpb.robot.model import DEFAULT_GRAVITY
from impactpb.robot.urdf import load_urdf


class Robot(RobotDynamics, TipKinematics):
    """A fixed-base arm with a tip frame: its model, dynamics (3) and tip kinematics.

    Build one with :meth:`from_urdf` or :meth:`from_example_robot_data`; the constructor
    (:class:`~impactpb.robot.model.RobotModel`) takes an existing ``pin.Model`` (it is
    copied) for programmatic models.

    Attributes:
        n: Number of joints (``nq == nv == n``).
    """

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        tip_frame: str,
        package_dirs: Sequence[str | Path] | None = None,
        gravity: ArrayLike = DEFAULT_GRAVITY,
        damping: ArrayLike | None = None,
        locked_joints: LockedJoints | None = None,
        name: str | None = None,
        *,
        extra_frames: ExtraFrames | None = None,
        armature: ArrayLike | None = None,
    ) -> Robot:
        """Load an arm from a URDF file.

        The file is validated first (see :mod:`impactpb.robot.urdf`): continuous joints
        become unlimited revolute joints, floating/planar joints are rejected, link inertias
        must be physically valid. Meshes are resolved through ``package_dirs``; when they
        cannot be, a warning says so, ``visual_model`` is None and ``visual_error`` says why
        (loading succeeds). The meshes are loaded on the first access of ``visual_model``.

        Args:
            path: The URDF file.
            tip_frame: Frame (link, fixed joint or added frame) that strikes the surface.
            package_dirs: Folders searched for ``package://`` meshes; default the URDF's folder
                and its two parents.
            gravity: Gravity in the world frame (3,) [m/s²].
            damping: Joint viscous damping (n,) [N·m·s/rad]; None reads the URDF's
                ``<dynamics damping>`` (zero where absent).
            locked_joints: Joints to lock: names (locked at 0) or ``{name: value}`` [rad]/[m].
            name: Robot name; default the URDF's ``<robot name>``.
            extra_frames: Operational frames to add before the tip is looked up,
                ``{name: (parent_frame, (x, y, z) [m] in the parent frame)}``.
            armature: Joint armature (rotor inertia) (n,) [kg·m²], joints in the order of
                the loaded model (after locking); None = zero (URDF has no armature).

        Returns:
            The robot.

        Raises:
            URDFError: Any problem with the file or the arguments, naming it.
        """
        loaded = load_urdf(
            path, package_dirs=package_dirs, locked_joints=locked_joints, extra_frames=extra_frames
        )
        robot = cls(
            loaded.model,
            tip_frame,
            visual_source=None if loaded.visual is None else loaded.visual.build,
            gravity=gravity,
            damping=damping,
            name=name or loaded.robot_name,
            urdf_path=Path(path).expanduser().resolve(),
            package_dirs=loaded.package_dirs,
            armature=armature,
        )
        robot._converted_joints = loaded.converted_joints
        robot._locked_joints = dict(loaded.locked_joints)
        return robot

    @classmethod
    def from_example_robot_data(
        cls,
        name: str,
        tip_frame: str | None = None,
        locked_joints: LockedJoints | None = None,
        gravity: ArrayLike = DEFAULT_GRAVITY,
        damping: ArrayLike | None = None,
        armature: ArrayLike | None = None,
        *,
        locked_joints_replace: bool = False,
    ) -> Robot:
        """Load an arm of the example-robot-data catalogue (see :mod:`impactpb.robot.catalog`).

        Args:
            name: Catalogue name, e.g. ``"ur5"``, ``"panda"``; see
                :meth:`available_example_robots`.
            tip_frame: Tip frame; default the catalogue's.
            locked_joints: Joints to lock in addition to the catalogue's default (e.g. the
                Panda fingers); None: the default alone.
            locked_joints_replace: ``locked_joints`` replaces the default instead (``[]``
                then locks nothing).
            gravity: Gravity in the world frame (3,) [m/s²].
            damping: Joint viscous damping (n,) [N·m·s/rad]; None reads the URDF's.
            armature: Joint armature (rotor inertia) (n,) [kg·m²]; None = zero
                (example-robot-data's arms carry none).

        Returns:
            The robot, named ``name``.

        Raises:
            URDFError: Unknown name (the message lists the known ones) or a bad argument.
        """
        entry, urdf, package_dirs = resolve(name)
        return cls.from_urdf(
            urdf,
            tip_frame=entry.tip_frame if tip_frame is None else tip_frame,
            package_dirs=package_dirs,
            gravity=gravity,
            damping=damping,
            locked_joints=merge_locked(entry.locked_joints, locked_joints, locked_joints_replace),
            name=name,
            extra_frames=entry.extra_frames,
            armature=armature,
        )

    @staticmethod
    def available_example_robots() -> list[ExampleRobotInfo]:
        """The example-robot-data arms that load, with n, default tip and usable tip frames.

        Returns:
            One entry per arm, sorted by name (each model is loaded once, without meshes).
        """
        return available()

    def __repr__(self) -> str:
        """Short description."""
        return f"Robot(name={self._name!r}, n={self._n}, tip_frame={self._tip_frame!r})"
