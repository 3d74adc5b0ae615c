"""Tests of impactpb.robot.visual_geometry: the meshes are loaded on the first use of
``Robot.visual_model``, never by loading the arm or running it, and the geometry built then
is the arm's: every visual sits where Pinocchio's own URDF loader (``buildModelsFromUrdf``
of the file, reduced by the same joints) puts it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from call_counter import count_calls

import impactpb as ipb
from impactpb.robot import Robot
from impactpb.robot.catalog import resolve
from impactpb.robot.locking import reduction


@pytest.fixture
def mesh_loads(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Counts the calls of ``pin.buildGeomFromUrdfString`` (the mesh loading)."""
    return count_calls(monkeypatch, pin, "buildGeomFromUrdfString")


def test_the_meshes_are_loaded_on_first_use_only(mesh_loads: list[int]) -> None:
    robot = Robot.from_example_robot_data("ur5")
    assert mesh_loads == []
    assert robot.visual_model is not None and robot.visual_model.ngeoms == 7
    assert robot.visual_error is None
    assert robot.visual_model is robot.visual_model
    assert len(mesh_loads) == 1


def test_a_run_never_loads_the_meshes(mesh_loads: list[int]) -> None:
    exp = ipb.load_experiment("ur5_hammer_table", ["sim.duration=0.2"])
    result = exp.run()
    assert result.t[-1] == pytest.approx(0.2)
    assert mesh_loads == []


def _oracle_placements(name: str, q: np.ndarray) -> tuple[list[str], np.ndarray]:
    """Names and world placements (4 × 4) of the visuals, by Pinocchio's URDF loader."""
    entry, urdf, package_dirs = resolve(name)
    model, _, visual = pin.buildModelsFromUrdf(str(urdf), [str(d) for d in package_dirs])
    locked = {joint: 0.0 for joint in entry.locked_joints}
    if locked:
        ids, q_ref = reduction(model, locked)
        model, visual = pin.buildReducedModel(model, visual, ids, q_ref)
    data, gdata = model.createData(), pin.GeometryData(visual)
    pin.updateGeometryPlacements(model, data, visual, gdata, q)
    names = [g.name for g in visual.geometryObjects]
    return names, np.array([m.homogeneous for m in gdata.oMg])


@pytest.mark.parametrize("name", ["ur5", "panda", "so101", "talos_left_arm"])
def test_the_visuals_sit_where_pinocchio_puts_them(name: str) -> None:
    """Reduced arms included (panda: fingers, so101 and talos: the gripper locked)."""
    robot = Robot.from_example_robot_data(name)
    visual = robot.visual_model
    assert visual is not None, robot.visual_error
    q = np.random.default_rng(3).uniform(-1.0, 1.0, robot.n)
    data, gdata = robot.model.createData(), pin.GeometryData(visual)
    pin.updateGeometryPlacements(robot.model, data, visual, gdata, q)
    names, expected = _oracle_placements(name, q)
    assert [g.name for g in visual.geometryObjects] == names
    got = np.array([m.homogeneous for m in gdata.oMg])
    np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-12)
    for ours, theirs in zip(visual.geometryObjects, pin.buildModelsFromUrdf(
            str(resolve(name)[1]), [str(d) for d in resolve(name)[2]])[2].geometryObjects,
            strict=True):
        assert ours.meshPath == theirs.meshPath


def test_a_missing_mesh_warns_at_load_and_explains_the_none(test_data_dir: Path,
                                                            mesh_loads: list[int]) -> None:
    with pytest.warns(UserWarning, match="missing.stl"):
        robot = Robot.from_urdf(test_data_dir / "missing_mesh.urdf", "tip")
    assert mesh_loads == []
    assert robot.visual_model is None
    assert robot.visual_error is not None and "missing.stl" in robot.visual_error
