"""The MJCF model of a robot and its surface, written from the Pinocchio model.

The MJCF is generated from the robot's Pinocchio model rather than imported from its URDF, so
it is exactly the model impactpb simulates, locked joints, merged fixed links and armature
included: one MuJoCo body per Pinocchio joint, placed at ``model.jointPlacements[i]`` in its
parent's body, with the joint's axis (revolute or prismatic, from its motion subspace), the
joint's ``model.inertias[i]`` (mass, centre of mass, full inertia about it), the robot's
damping and armature, no limits. The only geometry is a small collision sphere at the tip
frame and the surface (:mod:`~.geometry`); they are the only pair that collides.
:func:`compare_models` checks masses, the mass matrix and the bias forces against Pinocchio.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from impactpb.errors import ConfigError
from impactpb.mujoco_engine.geometry import TIP_RADIUS, numbers, quaternion, surface_geoms

if TYPE_CHECKING:  # pragma: no cover
    from impactpb.robot import Robot
    from impactpb.surfaces import Surface

__all__ = ["compare_models", "robot_mjcf"]


def _joint(robot: Robot, i: int) -> str:
    """The ``<joint>`` of Pinocchio joint ``i``: axis from its motion subspace S(q0)."""
    model = robot.model
    jmodel = model.joints[i]
    if jmodel.nq != 1 or jmodel.nv != 1:
        raise ConfigError("plant.engine", f"joint '{model.names[i]}' ({jmodel.shortname()}) "
                          "has nq or nv != 1; the MuJoCo plant takes revolute and prismatic "
                          "joints only")
    jdata = jmodel.createData()
    jmodel.calc(jdata, pin.neutral(model))
    motion = np.array(jdata.S).ravel()  # (linear, angular) in the joint frame
    kind, axis = ("hinge", motion[3:]) if np.linalg.norm(motion[3:]) > 0.5 else (
        "slide", motion[:3])
    k = jmodel.idx_v
    return (f'<joint name="{model.names[i]}" type="{kind}" axis="{numbers(axis)}" limited="false" '
            f'damping="{float(robot.damping[k]):.17g}" '
            f'armature="{float(model.armature[k]):.17g}"/>')


def _inertial(robot: Robot, i: int) -> str:
    inertia = robot.model.inertias[i]
    if not inertia.mass > 0.0:
        raise ConfigError("plant.engine", f"joint '{robot.model.names[i]}' moves a body of "
                          "zero mass; MuJoCo needs a positive mass on every moving body")
    full = np.asarray(inertia.inertia)
    six = [full[0, 0], full[1, 1], full[2, 2], full[0, 1], full[0, 2], full[1, 2]]
    return (f'<inertial pos="{numbers(inertia.lever)}" mass="{inertia.mass:.17g}" '
            f'fullinertia="{numbers(six)}"/>')


def _bodies(robot: Robot, parent: int) -> list[str]:
    """The nested ``<body>`` elements of the children of Pinocchio joint ``parent``."""
    model = robot.model
    tip = model.frames[robot.tip_frame_id]
    out: list[str] = []
    for i in range(1, model.njoints):
        if model.parents[i] != parent:
            continue
        placement = model.jointPlacements[i]
        out.append(f'<body name="{model.names[i]}" pos="{numbers(placement.translation)}" '
                   f'quat="{quaternion(placement.rotation)}">')
        out += [_joint(robot, i), _inertial(robot, i)]
        if tip.parentJoint == i:
            out.append(f'<geom name="tip" type="sphere" size="{TIP_RADIUS:.17g}" '
                       f'pos="{numbers(tip.placement.translation)}" contype="1" '
                       'conaffinity="0" mass="0"/>')
        out += _bodies(robot, i)
        out.append("</body>")
    return out


def robot_mjcf(
    robot: Robot, surface: Surface, timestep: float, solref: tuple[float, float],
    solimp: tuple[float, ...],
) -> str:
    """The MJCF text of ``robot`` with its tip sphere and ``surface``.

    Args:
        robot: The robot (its Pinocchio model, damping, gravity, tip frame).
        surface: The surface the tip strikes.
        timestep: MuJoCo's step [s] (RK4).
        solref: The contact's ``solref`` (:func:`~.contact.solref`).
        solimp: The contact's ``solimp``.

    Raises:
        ConfigError: A joint or a surface MuJoCo cannot represent.
    """
    contact = f'solref="{numbers(solref)}" solimp="{numbers(solimp)}"'
    lines = [
        '<mujoco model="impactpb">',
        '<compiler angle="radian" inertiafromgeom="false" balanceinertia="false"/>',
        f'<option timestep="{timestep:.17g}" integrator="RK4" gravity="{numbers(robot.gravity)}">',
        '<flag filterparent="disable"/>',
        "</option>",
        f"<default><geom {contact} condim=\"1\"/></default>",
        "<worldbody>",
        *surface_geoms(surface),
        *_bodies(robot, 0),
        "</worldbody>",
        "</mujoco>",
    ]
    return "\n".join(lines)


def compare_models(
    robot: Robot, mj_model: Any, samples: int = 20, seed: int = 0
) -> dict[str, float]:
    """Largest differences between the MuJoCo model and Pinocchio's at random states.

    Returns:
        ``mass`` (total [kg]), ``mass_matrix`` (M(q) [kg·m²]), ``bias_forces`` (C q̇ + g,
        with the damping D q̇ [N·m]) and ``tip`` (tip position [m]).
    """
    import mujoco

    data = mujoco.MjData(mj_model)
    rng = np.random.default_rng(seed)
    full = np.zeros((mj_model.nv, mj_model.nv))
    tip = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_GEOM, "tip")
    out = {"mass": abs(float(np.sum(mj_model.body_mass))
                       - float(sum(robot.model.inertias[i].mass
                                   for i in range(1, robot.model.njoints)))),
           "mass_matrix": 0.0, "bias_forces": 0.0, "tip": 0.0}
    for _ in range(samples):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        v = rng.uniform(-2.0, 2.0, robot.n)
        data.qpos[:], data.qvel[:] = q, v
        mujoco.mj_forward(mj_model, data)
        mujoco.mj_fullM(mj_model, data, full)
        bias = data.qfrc_bias - data.qfrc_passive  # MuJoCo's passive force is −D q̇
        ours = robot.inverse_dynamics(q, v, np.zeros(robot.n))
        out["mass_matrix"] = max(out["mass_matrix"],
                                 float(np.abs(full - robot.mass_matrix(q)).max()))
        out["bias_forces"] = max(out["bias_forces"], float(np.abs(bias - ours).max()))
        out["tip"] = max(out["tip"],
                         float(np.abs(data.geom_xpos[tip] - robot.tip_position(q)).max()))
    return out
