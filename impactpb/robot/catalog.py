"""Catalogue of the serial fixed-base arms shipped by the ``example-robot-data`` package.

``example-robot-data`` 6.0.0 ships URDFs and meshes only (no Python module). The URDFs
live under ``cmeel.prefix/share/example-robot-data/robots`` of the installed distribution
and refer to their meshes as ``package://example-robot-data/robots/...``, so the ``share``
folder two levels up is the package directory Pinocchio needs.

Every entry below was loaded with Pinocchio 4.1 and checked: nq == nv == n after the default
locked joints, valid link inertias, positive-definite mass matrix, and a tip frame at the end
of the kinematic chain. Notes per entry:

- ``panda``: the two finger joints (one mimics the other) are locked, so n = 7.
- ``double_pendulum``: the URDF has no frame at the end of the second link, so an
  operational frame ``tip`` is added on ``link2`` at (0, 0, 0.22) m, the far end of
  ``link2.stl`` (its bounding box reaches z = 0.22 m in the link frame). Its joint limits are
  ``0 0`` placeholders, read as unlimited.
- ``kinova`` (Jaco 2, j2s6s200): joints 1, 4 and 6 are ``continuous`` in the URDF and are
  converted to unlimited revolute joints (see :mod:`impactpb.robot.urdf`).
- ``z1``, ``so101``, ``talos_left_arm``: the gripper joint is locked.
- ``so100``: its gripper *joint* and gripper *link* share the name ``gripper``, which makes
  ``pin.buildReducedModel`` fail (ambiguous frame lookup), so the jaw joint stays free and
  n = 6; the tip is the ``gripper`` link (the fixed jaw, at the wrist-roll output).

Left out: ``ur3.urdf`` (no robot name, urdfdom rejects it; ``ur3`` uses ``ur3_robot.urdf``),
the ``*_gripper`` / ``*_joint_limited`` UR variants (same arms), ``double_pendulum_continuous``
and ``double_pendulum_simple`` (same arm as ``double_pendulum``), and everything that is a
legged, humanoid, mobile, flying or multi-arm robot rather than one serial arm.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

from impactpb.errors import URDFError
from impactpb.robot.frames import movable_frame_names
from impactpb.robot.urdf import load_urdf

_DATA_SUBDIR = "cmeel.prefix/share/example-robot-data/robots"


@dataclass(frozen=True)
class CatalogEntry:
    """How to load one example-robot-data arm.

    Attributes:
        urdf: URDF path relative to the example-robot-data ``robots`` folder.
        n: Number of joints after locking the default locked joints.
        tip_frame: Default tip frame.
        locked_joints: Joints locked by default (at their neutral value).
        extra_frames: Operational frames added on load,
            ``{name: (parent_frame, (x, y, z) [m])}``.
        description: One line for listings.
    """

    urdf: str
    n: int
    tip_frame: str
    locked_joints: tuple[str, ...] = ()
    extra_frames: Mapping[str, tuple[str, tuple[float, float, float]]] = field(default_factory=dict)
    description: str = ""


@dataclass(frozen=True)
class ExampleRobotInfo:
    """A catalogue entry as listed by ``Robot.available_example_robots()``.

    Attributes:
        name: Catalogue name (``Robot.from_example_robot_data(name)``).
        n: Number of joints with the default locked joints.
        tip_frame: Default tip frame.
        frames: Every frame that moves with the arm, usable as ``tip_frame``.
        locked_joints: Joints locked by default.
        urdf: Absolute path of the URDF file.
        description: One-line description.
    """

    name: str
    n: int
    tip_frame: str
    frames: tuple[str, ...]
    locked_joints: tuple[str, ...]
    urdf: Path
    description: str


CATALOG: Mapping[str, CatalogEntry] = {
    "ur3": CatalogEntry(
        "ur_description/urdf/ur3_robot.urdf", 6, "tool0", description="Universal Robots UR3"
    ),
    "ur5": CatalogEntry(
        "ur_description/urdf/ur5_robot.urdf", 6, "tool0", description="Universal Robots UR5"
    ),
    "ur10": CatalogEntry(
        "ur_description/urdf/ur10_robot.urdf", 6, "tool0", description="Universal Robots UR10"
    ),
    "panda": CatalogEntry(
        "panda_description/urdf/panda.urdf",
        7,
        "panda_hand_tcp",
        locked_joints=("panda_finger_joint1", "panda_finger_joint2"),
        description="Franka Emika Panda, fingers locked closed",
    ),
    "double_pendulum": CatalogEntry(
        "double_pendulum_description/urdf/double_pendulum.urdf",
        2,
        "tip",
        extra_frames={"tip": ("link2", (0.0, 0.0, 0.22))},
        description="planar double pendulum (joints about x), tip frame added at link 2's end",
    ),
    "asr_twodof": CatalogEntry(
        "asr_twodof_description/urdf/TwoDofs.urdf", 2, "Tip", description="ASR planar 2-DoF arm"
    ),
    "finger_edu": CatalogEntry(
        "finger_edu_description/robots/finger_edu.urdf",
        3,
        "finger_tip_link",
        description="Open Dynamic Robot Initiative educational finger (3 DoF)",
    ),
    "kinova": CatalogEntry(
        "kinova_description/robots/kinova.urdf",
        6,
        "j2s6s200_end_effector",
        description="Kinova Jaco 2 j2s6s200 (continuous joints converted to revolute)",
    ),
    "xarm7": CatalogEntry(
        "xarm_description/urdf/xarm7.urdf", 7, "link_eef", description="UFactory xArm 7"
    ),
    "z1": CatalogEntry(
        "z1_description/urdf/z1.urdf",
        6,
        "gripperStator",
        locked_joints=("jointGripper",),
        description="Unitree Z1, gripper locked",
    ),
    "so100": CatalogEntry(
        "so_arm_description/urdf/so100.urdf",
        6,
        "gripper",
        description="SO-ARM100 (gripper joint left free: see the module docstring)",
    ),
    "so101": CatalogEntry(
        "so_arm_description/urdf/so101.urdf",
        5,
        "gripper_frame_link",
        locked_joints=("gripper",),
        description="SO-101, gripper locked",
    ),
    "talos_left_arm": CatalogEntry(
        "talos_data/robots/talos_left_arm.urdf",
        6,
        "wrist_left_ft_tool_link",
        locked_joints=("gripper_left_joint",),
        description="PAL TALOS left arm, gripper locked",
    ),
}
"""The catalogue: name → how to load it. Static data; nothing is loaded at import time."""


def example_robot_data_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data distribution.

    Returns:
        The folder holding the ``*_description`` subfolders.

    Raises:
        URDFError: example-robot-data is not installed or has an unexpected layout.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as err:
        raise URDFError(
            "example-robot-data",
            "the example-robot-data package is not installed "
            "(pip install example-robot-data==6.0.0)",
        ) from err
    folder = Path(str(dist.locate_file(_DATA_SUBDIR)))
    if not folder.is_dir():
        raise URDFError(
            "example-robot-data",
            f"expected the robot descriptions in {folder}, which does not exist "
            f"(example-robot-data {dist.version} has an unexpected layout)",
        )
    return folder


def resolve(name: str) -> tuple[CatalogEntry, Path, list[str]]:
    """Find a catalogue entry and its files.

    Args:
        name: Catalogue name, e.g. ``"ur5"``.

    Returns:
        The entry, the absolute URDF path and the ``package_dirs`` for Pinocchio.

    Raises:
        URDFError: Unknown name (the message lists the known names) or missing files.
    """
    if not isinstance(name, str) or name not in CATALOG:
        raise URDFError(
            str(name),
            f"unknown example-robot-data arm; known names: {', '.join(sorted(CATALOG))}",
        )
    entry = CATALOG[name]
    robots = example_robot_data_dir()
    urdf = robots / entry.urdf
    if not urdf.is_file():
        raise URDFError(name, f"the catalogue's URDF {urdf} is missing from example-robot-data")
    return entry, urdf, [str(robots.parent.parent)]


@cache
def movable_frames(name: str) -> tuple[str, ...]:
    """Frames usable as a tip for a catalogue arm (loads the model once, without meshes).

    Args:
        name: Catalogue name.

    Returns:
        Names of the frames that move with the arm, default locked joints applied.
    """
    entry, urdf, package_dirs = resolve(name)
    loaded = load_urdf(
        urdf,
        package_dirs=package_dirs,
        locked_joints=entry.locked_joints,
        extra_frames=entry.extra_frames,
        visual=False,
    )
    return movable_frame_names(loaded.model)


def available() -> list[ExampleRobotInfo]:
    """List the catalogue with the frames usable as a tip (see ``Robot.available_example_robots``).

    Returns:
        One :class:`ExampleRobotInfo` per entry, sorted by name.
    """
    robots = example_robot_data_dir()
    return [
        ExampleRobotInfo(
            name=name,
            n=entry.n,
            tip_frame=entry.tip_frame,
            frames=movable_frames(name),
            locked_joints=entry.locked_joints,
            urdf=robots / entry.urdf,
            description=entry.description,
        )
        for name, entry in sorted(CATALOG.items())
    ]
