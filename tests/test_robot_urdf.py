"""Tests of impactpb.robot.urdf and its steps (validation, joint locking, extra frames):
conversions on load and a URDFError naming the fault for every bad file or argument.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from impactpb.errors import ImpactPBError, URDFError
from impactpb.robot import Robot

# ---------------------------------------------------------------------------------------------
# URDF loading: conversions and bad input
# ---------------------------------------------------------------------------------------------


def test_user_urdf_outside_robots_dir(test_data_dir: Path) -> None:
    robot = Robot.from_urdf(test_data_dir / "three_link_arm.urdf", "tool", name="user arm")
    assert robot.name == "user arm"
    assert robot.n == 3
    assert robot.urdf_path == (test_data_dir / "three_link_arm.urdf").resolve()
    assert robot.visual_model is not None and robot.visual_model.ngeoms == 5
    np.testing.assert_allclose(robot.tip_position(np.zeros(3)), [0.65, 0.0, 0.4], atol=1e-15)


def test_locked_joint_at_given_value(test_data_dir: Path) -> None:
    path = test_data_dir / "three_link_arm.urdf"
    full = Robot.from_urdf(path, "tool")
    reduced = Robot.from_urdf(path, "tool", locked_joints={"joint2": 0.5})
    assert reduced.n == 2
    assert reduced.joint_names == ("joint1", "joint3")
    assert reduced.locked_joints == {"joint2": 0.5}
    assert reduced.visual_model is not None
    for q in ([0.3, -0.7], [-1.0, 1.2]):
        np.testing.assert_allclose(
            reduced.tip_position(np.array(q)),
            full.tip_position(np.array([q[0], 0.5, q[1]])),
            atol=1e-14,
        )


def test_continuous_joint_becomes_unlimited_revolute(test_data_dir: Path) -> None:
    robot = Robot.from_urdf(test_data_dir / "continuous_joint.urdf", "tip")
    assert robot.converted_joints == ("joint1",)
    assert robot.n == robot.nq == robot.nv == 2
    assert robot.lower_limits[0] == -np.inf and robot.upper_limits[0] == np.inf
    # the angle is the configuration: a full turn brings the tip back
    q = np.array([0.7, 0.2])
    np.testing.assert_allclose(
        robot.tip_position(q + [2 * np.pi, 0.0]), robot.tip_position(q), atol=1e-14
    )


def test_placeholder_limits_are_unlimited(test_data_dir: Path) -> None:
    robot = Robot.from_urdf(test_data_dir / "placeholder_limits.urdf", "tip")
    np.testing.assert_array_equal(robot.lower_limits, [-3.14, -np.inf])
    np.testing.assert_array_equal(robot.upper_limits, [3.14, np.inf])


def test_missing_mesh_loads_without_visuals(test_data_dir: Path) -> None:
    with pytest.warns(UserWarning, match="missing.stl") as caught:
        robot = Robot.from_urdf(test_data_dir / "missing_mesh.urdf", "tip")
    assert robot.visual_model is None
    assert robot.visual_error is not None and "missing.stl" in robot.visual_error
    assert robot.n == 2
    # the warning names the file and every package dir searched (issue 12: no silent balls)
    text = str(caught[0].message)
    assert "package://nowhere/meshes/missing.stl" in text
    for d in robot.package_dirs:
        assert d in text
    assert str(test_data_dir.resolve()) in text


def test_mesh_found_through_a_package_dir_does_not_warn(tmp_path: Path,
                                                         test_data_dir: Path) -> None:
    import shutil
    import warnings

    mesh_dir = tmp_path / "pkgs" / "nowhere" / "meshes"
    mesh_dir.mkdir(parents=True)
    shutil.copy(test_data_dir / "missing_mesh.urdf", tmp_path / "arm.urdf")
    (mesh_dir / "missing.stl").write_text("solid x\nendsolid x\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        robot = Robot.from_urdf(tmp_path / "arm.urdf", "tip", package_dirs=[tmp_path / "pkgs"])
    assert robot.visual_error is None or "not found" not in robot.visual_error


BAD_FILES = [
    ("malformed.urdf", r"malformed XML at line 10, column \d+: mismatched tag"),
    ("not_a_robot.urdf", r"root element is <sdf>, expected <robot>"),
    ("no_name.urdf", r"<robot> has no name"),
    ("negative_mass.urdf", r"link 'link2' has a negative mass -1\.0 kg"),
    ("zero_mass.urdf", r"link 'link2' has zero mass but a non-zero inertia"),
    ("indefinite_inertia.urdf", r"link 'link1' .* not positive definite"),
    ("triangle_inertia.urdf", r"link 'link1' .* triangle inequality"),
    ("floating_joint.urdf", r"joint 'float_base' is floating: .*fixed-base"),
    ("planar_joint.urdf", r"joint 'slide_base' is planar"),
    ("no_limit.urdf", r"joint 'joint2' is revolute but has no <limit>"),
    ("undefined_link.urdf", r"child link 'ghost' is not defined"),
    ("two_parents.urdf", r"link 'link2' is the child of two joints"),
    ("massless_joint.urdf", r"mass matrix is singular .* joint 'joint2' moves no mass"),
]


@pytest.mark.parametrize(("filename", "message"), BAD_FILES)
def test_bad_urdf_raises_urdf_error(
    filename: str, message: str, test_data_dir: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    path = test_data_dir / filename
    with pytest.raises(URDFError, match=message) as info:
        Robot.from_urdf(path, "tip")
    assert info.value.path == str(path.resolve())
    # caught before Pinocchio/urdfdom, which would print to stderr
    assert capfd.readouterr().err == ""


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(URDFError, match="file not found") as info:
        Robot.from_urdf(tmp_path / "nothing.urdf", "tip")
    assert info.value.path == str((tmp_path / "nothing.urdf").resolve())


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"tip_frame": "nope"}, r"unknown tip frame 'nope'; frames that move .*link2, .*tip"),
        ({"tip_frame": "base"}, r"tip frame 'base' is fixed to the base"),
        ({"gravity": (0.0, -9.81)}, r"gravity: expected 3 finite values"),
        ({"gravity": (0.0, np.nan, 0.0)}, r"gravity: expected 3 finite values"),
        ({"damping": (0.1,)}, r"damping: expected 2 finite values .* 2-joint robot"),
        ({"damping": (0.1, -0.2)}, r"damping: values must be >= 0"),
        ({"armature": (0.1,)}, r"armature: expected 2 finite values >= 0 \[kg·m\^2\] for a "
                               r"2-joint robot"),
        ({"armature": (0.1, np.inf)}, r"armature: expected 2 finite values"),
        ({"armature": (0.1, -0.2)}, r"armature: values must be >= 0"),
        ({"locked_joints": ["elbow"]}, r"locked_joints: unknown joint 'elbow'; movable joints: "),
        ({"locked_joints": "joint1"}, r"locked_joints: expected a list of joint names"),
        ({"locked_joints": {"joint1": 4.0}}, r"locked_joints\.joint1: value 4\.0 is outside"),
        ({"locked_joints": ["joint1", "joint2"]}, r"every joint is locked"),
        ({"extra_frames": {"tip": ("link2", (0, 0, 0))}}, r"extra_frames\.tip: .* already exists"),
        ({"extra_frames": {"t2": ("nowhere", (0, 0, 0))}}, r"unknown parent frame 'nowhere'"),
    ],
)
def test_bad_arguments_raise_urdf_error(kwargs: dict, message: str, test_data_dir: Path) -> None:
    arguments = {"tip_frame": "tip", **kwargs}
    with pytest.raises(URDFError, match=message):
        Robot.from_urdf(test_data_dir / "valid_two_link.urdf", **arguments)


def test_extra_frame_offsets_tip(test_data_dir: Path) -> None:
    robot = Robot.from_urdf(
        test_data_dir / "valid_two_link.urdf",
        "probe",
        extra_frames={"probe": ("tip", (0.05, 0.0, 0.0))},
    )
    np.testing.assert_allclose(robot.tip_position(np.zeros(2)), [0.45, 0.0, 0.0], atol=1e-15)
    assert "probe" in robot.frame_names


def test_nq_not_equal_nv_model_rejected() -> None:
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "wheel")
    model.appendBodyToJoint(joint, pin.Inertia.FromCylinder(1.0, 0.1, 0.1), pin.SE3.Identity())
    model.addBodyFrame("rim", joint, pin.SE3.Identity(), 0)
    with pytest.raises(URDFError, match=r"joint 'wheel' .* nq = 2, nv = 1"):
        Robot(model, "rim")


def test_errors_share_the_base_class(test_data_dir: Path) -> None:
    with pytest.raises(ImpactPBError):
        Robot.from_urdf(test_data_dir / "negative_mass.urdf", "tip")
