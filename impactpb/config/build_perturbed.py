"""Build the perturbed plant of the ``plant`` section and the adaptive reference.

The reference is designed, and the controller tuned, on the nominal arm and
``impact.restitution``; :func:`build_plant` builds what the simulator integrates: the
plant's arm (link masses and inertias scaled, viscous friction added to its joint damping),
its restitution, and the :class:`~impactpb.sim.perturbations.PlantPerturbations` applied by
the loop. Without a ``plant`` section it is ``Plant(robot, surface, impact.restitution)``,
exactly the unperturbed plant. :func:`run_reference` wraps the designed cubic into an
:class:`~impactpb.reference.AdaptiveCubicReference` for ``reference.phi_hat: adaptive``.

Pinocchio-heavy modules are imported inside the functions.
"""

from __future__ import annotations

from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from impactpb.config.schema import ExperimentConfig
from impactpb.config.schema_adaptive import PhiHatAdaptive
from impactpb.config.schema_plant import PlantConfig
from impactpb.config.schema_robot import RobotConfig
from impactpb.errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.reference import DesignedReference, Reference
    from impactpb.robot import Robot
    from impactpb.sim import Plant
    from impactpb.surfaces import Surface

__all__ = ["build_plant", "plant_robot", "run_reference"]

FloatArray = np.ndarray[Any, np.dtype[np.float64]]


def _vector(value: float | list[float] | None) -> FloatArray | None:
    """None, or the values as a 1-d array."""
    return None if value is None else np.asarray(value, dtype=np.float64).reshape(-1)


def _per_joint(value: float | list[float], field: str, n: int) -> FloatArray:
    """One value for all joints, or one per joint, as an ``(n,)`` array."""
    arr = np.array(value if isinstance(value, list) else [value], dtype=np.float64)
    if arr.size == 1:
        return np.full(n, arr[0])
    if arr.size != n:
        raise ConfigError(field, f"expected 1 or {n} values for a {n}-joint robot, got "
                                 f"{arr.size}")
    return arr


def _other_arm(robot: Robot, rc: RobotConfig, urdf: str) -> Robot:
    """The arm of ``plant.robot.urdf``, loaded as the nominal one; its joints must match.

    Raises:
        URDFError: The URDF cannot be loaded.
        ConfigError: Its free joints are not the nominal arm's (names and order).
    """
    from impactpb.config.build_plant import load_robot

    other = load_robot(rc.model_copy(update={"urdf": urdf, "example_robot_data": None,
                                             "tip_frame": robot.tip_frame}))
    if tuple(other.joint_names) != tuple(robot.joint_names):
        raise ConfigError("plant.robot.urdf", f"{urdf}: its free joints "
                          f"{list(other.joint_names)} are not the nominal arm's "
                          f"{list(robot.joint_names)}")
    return other


def _visual_of(robot: Robot) -> tuple[Any, str | None]:
    """``robot``'s visual geometry and why it is None (built on its first use)."""
    return robot.visual_model, robot.visual_error


def plant_robot(robot: Robot, pc: PlantConfig, rc: RobotConfig | None = None) -> Robot:
    """The plant's arm: another URDF, scaled links, viscous friction added to D.

    ``plant.robot.urdf`` replaces the nominal arm (loaded with the ``robot`` section's
    settings, ``rc``); the factors then apply to it.

    Joint j's body (its link with the fixed children Pinocchio merged into it) gets
    mass ``s_m,j m`` and rotational inertia about its centre of mass ``s_I,j I_c``; the
    centre of mass stays. Without ``plant.robot`` and viscous friction it is ``robot``.

    Raises:
        ConfigError: A scale vector does not fit the robot.
    """
    if pc.robot is not None and pc.robot.urdf is not None:
        if rc is None:
            raise ConfigError("plant.robot.urdf", "needs the robot section to load the arm")
        robot = _other_arm(robot, rc, pc.robot.urdf)
    n = int(robot.n)
    scale = pc.robot
    viscous = pc.friction.viscous if pc.friction is not None else 0.0
    if scale is None and viscous == 0.0:
        return robot
    import pinocchio as pin

    from impactpb.robot import Robot

    model = pin.Model(robot.model)
    if scale is not None:
        ms = _per_joint(scale.mass_scale, "plant.robot.mass_scale", n)
        inertia = _per_joint(scale.inertia_scale, "plant.robot.inertia_scale", n)
        for j in range(1, model.njoints):
            body = model.inertias[j]
            k = model.joints[j].idx_v
            model.inertias[j] = pin.Inertia(body.mass * ms[k], body.lever,
                                            body.inertia * inertia[k])
    damping = np.asarray(robot.damping) + _per_joint(viscous, "plant.friction.viscous", n)
    return Robot(model, robot.tip_frame, visual_source=partial(_visual_of, robot),
                 gravity=robot.gravity, damping=damping, name=robot.name,
                 urdf_path=robot.urdf_path, package_dirs=robot.package_dirs,
                 armature=robot.armature)


def build_plant(robot: Robot, surface: Surface, cfg: ExperimentConfig) -> Plant:
    """The plant the simulator integrates (the nominal one without a ``plant`` section).

    Raises:
        ConfigError: A ``plant`` vector does not fit the robot.
    """
    from impactpb.sim import Plant
    from impactpb.sim.perturbations import PlantPerturbations

    pc: PlantConfig | None = getattr(cfg, "plant", None)
    if pc is None:
        return Plant(robot, surface, cfg.impact.restitution)
    e = cfg.impact.restitution
    spread = None
    if isinstance(pc.restitution, float):
        e = pc.restitution
    elif pc.restitution is not None:
        lo, hi = pc.restitution.uniform
        e, spread = 0.5 * (lo + hi), (lo, hi)
    friction = pc.friction
    coulomb = None if friction is None or friction.coulomb == 0.0 else friction.coulomb
    pert = PlantPerturbations(
        restitution_range=spread, torque_limit=_vector(pc.torque_limit), delay=pc.delay,
        noise_q=0.0 if pc.noise is None else pc.noise.q,
        noise_v=0.0 if pc.noise is None else pc.noise.v, coulomb=_vector(coulomb),
        coulomb_speed=0.01 if friction is None else friction.coulomb_speed, seed=pc.seed,
    )
    return Plant(plant_robot(robot, pc, cfg.robot), surface, e, pert if pert.active else None)


def run_reference(design: DesignedReference, cfg: ExperimentConfig) -> Reference:
    """The reference the simulator follows: the designed cubic, or it with an adaptive Φ̂."""
    ref = cfg.reference
    spec = None if ref is None else ref.phi_hat
    if spec == "adaptive":
        spec = PhiHatAdaptive()
    if not isinstance(spec, PhiHatAdaptive):
        return design.reference
    from impactpb.reference import AdaptiveCubicReference

    return AdaptiveCubicReference(design.reference, design.phi_hat, design.phi,
                                  forgetting=spec.forgetting, prior_weight=spec.prior_weight,
                                  posture_scale=spec.posture_scale)
