"""The validated model of a robot: a fixed-base Pinocchio arm, its tip frame and parameters.

:class:`RobotModel` wraps a copy of a ``pin.Model`` whose joints are all revolute or
prismatic (``n == nq == nv``) and a tip frame (the point that strikes the surface), checked
by :mod:`impactpb.robot.model_checks`, with the physical parameters of the paper's
dynamics (3), ``R(q) q̈ + C(q, q̇) q̇ + D q̇ + g(q) = τ``: gravity, the viscous damping D and
the joint armature. It is the base of :class:`impactpb.robot.Robot`, whose dynamics and tip
kinematics (:mod:`impactpb.robot.dynamics`, :mod:`impactpb.robot.kinematics`) evaluate
this model; it also turns their array arguments into checked states
(:mod:`impactpb.robot.inputs`).

Pinocchio's ABA ignores ``model.damping``; the damping D of eq. (3) is applied by the
dynamics. Joint armature (rotor inertia reflected through the gearbox, which real arms have
and URDFs omit) is ``model.armature``, set from the ``armature`` argument (zero from a
URDF): Pinocchio adds it to the diagonal of R(q) in CRBA and honours it in ABA, RNEA and the
kinetic energy, so every quantity includes it. URDF Coulomb friction
(``<dynamics friction>``) is not modelled. Treat ``robot.model`` as read-only: the batch
pools (:class:`impactpb.threads.ModelPools`) copy it when first created.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from impactpb.robot.frames import movable_frame_names
from impactpb.robot.inputs import FloatArray, as_like, as_states, frozen
from impactpb.robot.limits import JointLimits, joint_limits
from impactpb.robot.model_checks import (
    Source,
    check_gravity,
    check_joints,
    check_mass_matrix,
    check_tip_frame,
    joint_vector,
)
from impactpb.threads import ModelPools

DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
"""Gravity of a robot built without one: −z [m/s²]."""

#: Builds a robot's visual geometry on request: ``() -> (GeometryModel or None, why None)``.
VisualSource = Callable[[], "tuple[pin.GeometryModel | None, str | None]"]


def _joint_kinds(model: pin.Model) -> tuple[tuple[str, ...], tuple[bool, ...]]:
    """The joint names in q order and, per joint, whether it is prismatic.

    Prismatic: JointModelPX/PY/PZ/PrismaticUnaligned (planar and free joints are rejected
    at load).
    """
    joints = range(1, model.njoints)
    return (tuple(model.names[i] for i in joints),
            tuple(model.joints[i].shortname().startswith("JointModelP") for i in joints))


class RobotModel:
    """A fixed-base arm with a tip frame and its physical parameters (see the module docstring).

    Attributes:
        n: Number of joints (``nq == nv == n``).
    """

    def __init__(
        self,
        model: pin.Model,
        tip_frame: str,
        *,
        visual_model: pin.GeometryModel | None = None,
        visual_source: VisualSource | None = None,
        gravity: ArrayLike = DEFAULT_GRAVITY,
        damping: ArrayLike | None = None,
        name: str | None = None,
        urdf_path: str | Path | None = None,
        package_dirs: Sequence[str] = (),
        armature: ArrayLike | None = None,
    ) -> None:
        """Wrap a Pinocchio model.

        Args:
            model: A fixed-base model whose joints all have nq == nv == 1; copied.
            tip_frame: Name of the frame that strikes the surface.
            visual_model: Visual geometry for the viewer, or None.
            visual_source: Instead of ``visual_model``, a :data:`VisualSource` called on the
                first access of :attr:`visual_model` (loading meshes is slow; only viewers do).
            gravity: Gravity vector in the world frame (3,) [m/s²]; written into
                ``model.gravity``.
            damping: Viscous joint damping D, diagonal (n,) [N·m·s/rad] or [N·s/m] for a
                prismatic joint; None uses ``model.damping`` (the URDF's
                ``<dynamics damping>``, zero where absent).
            name: Robot name; default ``model.name``.
            urdf_path: The source URDF, if any.
            package_dirs: Folders searched for meshes.
            armature: Joint armature (rotor inertia), added to the diagonal of R(q), (n,)
                [kg·m²] or [kg] for a prismatic joint; written into ``model.armature``.
                None keeps ``model.armature`` (zero for a model loaded from a URDF).

        Raises:
            URDFError: Not an nq == nv arm, no joint, unknown or base-fixed tip frame, bad
                gravity, damping or armature, or a singular mass matrix (a joint that moves
                no mass).
        """
        self._urdf_path = None if urdf_path is None else Path(urdf_path)
        source: Source = self._urdf_path or name or (model.name or None)
        self._model = model = pin.Model(model)
        self._name = name or model.name or "robot"
        self._n = n = check_joints(model, source)
        self._tip_frame = tip_frame
        self._tip_frame_id = check_tip_frame(model, tip_frame, source)
        self._set_parameters(source, gravity, damping, armature)
        self._lower = frozen(model.lowerPositionLimit)
        self._upper = frozen(model.upperPositionLimit)
        self._joint_names, self._prismatic = _joint_kinds(model)
        self._lower_triangle = np.tril_indices(n, -1)
        self._data = model.createData()
        self._pools = ModelPools(model)  # the batched dynamics' threads (impactpb.threads)
        self._visual_model = visual_model
        self._visual_source = visual_source
        self._package_dirs = tuple(str(d) for d in package_dirs)
        self._converted_joints: tuple[str, ...] = ()
        self._locked_joints: Mapping[str, float] = {}
        self._visual_error: str | None = None if visual_model is not None else "no visual model"
        check_mass_matrix(model, self._data, source)

    def _set_parameters(
        self,
        source: Source,
        gravity: ArrayLike,
        damping: ArrayLike | None,
        armature: ArrayLike | None,
    ) -> None:
        """Check gravity, damping D and armature and write them into the model."""
        model, n = self._model, self._n
        self._gravity = frozen(check_gravity(gravity, source))
        model.gravity = pin.Motion(self._gravity.copy(), np.zeros(3))
        self._damping = frozen(
            joint_vector(source, "damping", damping, model.damping, "N·m·s/rad", n)
        )
        model.damping[:] = self._damping  # informative only: Pinocchio's ABA ignores it
        self._armature = frozen(
            joint_vector(source, "armature", armature, model.armature, "kg·m^2", n)
        )
        model.armature[:] = self._armature  # CRBA, ABA, RNEA and the energy include it

    # ----------------------------------------------------------------------------------------
    # The model and where it came from
    # ----------------------------------------------------------------------------------------

    @property
    def model(self) -> pin.Model:
        """The Pinocchio model (treat as read-only)."""
        return self._model

    @property
    def data(self) -> pin.Data:
        """This robot's private Pinocchio data (scratch space of every call)."""
        return self._data

    @property
    def visual_model(self) -> pin.GeometryModel | None:
        """Visual geometry, or None when the meshes could not be resolved (built on first use)."""
        if self._visual_source is not None:
            built, error = self._visual_source()
            self._visual_model, self._visual_source = built, None
            self._visual_error = error or "no visual model"
        return self._visual_model

    @property
    def visual_error(self) -> str | None:
        """Why ``visual_model`` is None, else None."""
        return None if self.visual_model is not None else self._visual_error

    @property
    def name(self) -> str:
        """Robot name."""
        return self._name

    @property
    def urdf_path(self) -> Path | None:
        """The URDF the robot was loaded from, or None."""
        return self._urdf_path

    @property
    def package_dirs(self) -> list[str]:
        """Folders searched for meshes (a copy)."""
        return list(self._package_dirs)

    @property
    def converted_joints(self) -> tuple[str, ...]:
        """URDF ``continuous`` joints loaded as unlimited revolute joints."""
        return self._converted_joints

    @property
    def locked_joints(self) -> dict[str, float]:
        """Joints removed by locking, with their value [rad] or [m] (a copy)."""
        return dict(self._locked_joints)

    # ----------------------------------------------------------------------------------------
    # Joints, tip frame and physical parameters
    # ----------------------------------------------------------------------------------------

    @property
    def n(self) -> int:
        """Number of joints."""
        return self._n

    @property
    def nq(self) -> int:
        """Configuration size (== n)."""
        return self._n

    @property
    def nv(self) -> int:
        """Velocity size (== n)."""
        return self._n

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names in q order."""
        return self._joint_names

    @property
    def prismatic(self) -> tuple[bool, ...]:
        """Per joint in q order: prismatic (q [m], q̇ [m/s], τ [N]), else revolute.

        A revolute joint's q is in [rad], q̇ in [rad/s], τ in [N·m].
        """
        return self._prismatic

    def joint_unit(self, revolute: str, prismatic: str) -> str:
        """The unit string of a joint-space vector, given its revolute and prismatic units.

        ``revolute`` on an arm of revolute joints, ``prismatic`` on an arm of prismatic
        joints; on a mixed arm the revolute unit followed by the prismatic joints and theirs:
        ``joint_unit("rad", "m") == "rad (lift: m)"``.
        """
        names = [name for name, p in zip(self._joint_names, self._prismatic, strict=True) if p]
        if not names:
            return revolute
        if len(names) == self._n:
            return prismatic
        return f"{revolute} ({', '.join(names)}: {prismatic})"

    @property
    def lower_limits(self) -> FloatArray:
        """Lower joint limits (n,) [rad] or [m] (−inf when unlimited), read-only."""
        return self._lower

    @property
    def upper_limits(self) -> FloatArray:
        """Upper joint limits (n,) [rad] or [m] (+inf when unlimited), read-only."""
        return self._upper

    @property
    def velocity_limits(self) -> FloatArray:
        """Velocity limits ``|q̇_j|`` (n,) [rad/s] or [m/s] (inf: none), read-only.

        The model's (Pinocchio reads the URDF's ``<limit velocity>``);
        :meth:`urdf_limits` reads them with yourdfpy and cross-checks.
        """
        return self._model_limits().velocity

    @property
    def effort_limits(self) -> FloatArray:
        """Effort limits ``|τ_j|`` (n,) [N·m] or [N] (inf: none), read-only (as above)."""
        return self._model_limits().effort

    def _model_limits(self) -> JointLimits:
        """The model's joint limits, read on first use."""
        cached: JointLimits | None = getattr(self, "_joint_limits", None)
        if cached is None:
            cached = joint_limits(self._model, self._joint_names, None)
            self._joint_limits = cached
        return cached

    def urdf_limits(self) -> JointLimits:
        """The URDF's velocity and effort limits read with yourdfpy, cross-checked.

        yourdfpy (and the trimesh it imports: about a second) is loaded only here, so a
        run does not pay for it; ``impactpb check`` calls it.

        Raises:
            URDFError: yourdfpy cannot read the URDF, or its limits disagree with the
                model's.
        """
        return joint_limits(self._model, self._joint_names, self._urdf_path)

    @property
    def tip_frame(self) -> str:
        """Name of the tip frame."""
        return self._tip_frame

    @property
    def tip_frame_id(self) -> int:
        """Pinocchio index of the tip frame."""
        return self._tip_frame_id

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Frames that move with the arm (each usable as a tip frame)."""
        return movable_frame_names(self._model)

    @property
    def gravity(self) -> FloatArray:
        """Gravity in the world frame (3,) [m/s²], read-only."""
        return self._gravity

    @property
    def damping(self) -> FloatArray:
        """Diagonal of the joint damping D (n,) [N·m·s/rad], read-only."""
        return self._damping

    @property
    def armature(self) -> FloatArray:
        """Joint armature (rotor inertia) added to the diagonal of R(q), (n,) [kg·m²], read-only."""
        return self._armature

    @property
    def urdf_friction(self) -> FloatArray:
        """The URDF's Coulomb friction ``<dynamics friction>`` per joint (n,) [N·m], read-only.

        Not modelled: the dynamics ignore it (``impactpb check`` lists it as ignored).
        """
        return frozen(self._model.friction)

    # ----------------------------------------------------------------------------------------
    # State arguments
    # ----------------------------------------------------------------------------------------

    def _as_states(self, label: str, x: ArrayLike) -> tuple[FloatArray, bool]:
        """(n,) → single, (B, n) → batch (C-contiguous float64); anything else is an error."""
        return as_states(label, x, self._n, self._name)

    def _as_pair(
        self, label_a: str, a: ArrayLike, label_b: str, b: ArrayLike
    ) -> tuple[FloatArray, FloatArray, bool]:
        """Two state arrays of the same shape."""
        aa, single = self._as_states(label_a, a)
        return aa, as_like(label_b, b, aa.shape), single

    def _as_like(self, label: str, x: ArrayLike, shape: tuple[int, ...]) -> FloatArray:
        """An array of exactly ``shape``."""
        return as_like(label, x, shape)
