"""The robot model: a fixed-base URDF arm with a tip frame, on top of Pinocchio.

:class:`Robot` is the only place the plant's rigid-body dynamics are evaluated. It wraps a
``pin.Model`` of an arm whose joints are all revolute or prismatic (``n == nq == nv``) and a
tip frame (the point that strikes the surface), and provides the quantities of the paper's
dynamics (3), ``R(q) q̈ + C(q, q̇) q̇ + D q̇ + g(q) = τ``:

- ``mass_matrix`` R(q) (CRBA), ``bias_forces`` C(q, q̇) q̇ + g(q) (RNEA with q̈ = 0),
  ``gravity_torque`` g(q), ``forward_dynamics`` (ABA with τ − D q̇),
  ``inverse_dynamics`` (RNEA + D q̇);
- the tip kinematics x(q), J(q) = ∂x/∂q (LOCAL_WORLD_ALIGNED, linear part) and ẋ = J q̇;
- kinetic and potential energy consistent with the model's gravity (KE + PE is conserved by
  the passive undamped dynamics), inverse kinematics of the tip position.

Every method accepts a single state ``(n,)`` or a batch ``(B, n)`` and answers in kind.
Batched forward/inverse dynamics go through ``pin.ModelPool`` + ``pin.abaInParallel`` /
``pin.rneaInParallel``, whose arrays are column-major ``(n, B)``: the transposition happens
only at that call. Inputs are checked for shape, not for NaN (a NaN propagates and the
simulator reports it).

Loading (validation, continuous → revolute conversion, joint locking) is done by
:mod:`impactpb.robot_urdf`; the example-robot-data catalogue lives in
:mod:`impactpb.robot_catalog`.

Pinocchio's ABA ignores ``model.damping``; the damping D of eq. (3) is applied here. Joint
armature (rotor inertia reflected through the gearbox, which real arms have and URDFs
omit) is ``model.armature``, set from the ``armature`` argument (zero from a URDF):
Pinocchio adds it to the diagonal of R(q) in CRBA and honours it in ABA, RNEA and the
kinetic energy, so every quantity here includes it. URDF Coulomb friction
(``<dynamics friction>``) is not modelled. Treat ``robot.model`` as read-only: the batch
pools copy it when first created.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from impactpb import robot_catalog
from impactpb.errors import InputError, KinematicsError, URDFError
from impactpb.robot_catalog import ExampleRobotInfo
from impactpb.robot_urdf import (
    ExtraFrames,
    LockedJoints,
    find_frame,
    load_urdf,
    movable_frame_names,
)
from impactpb.threads import resolve_threads

FloatArray = NDArray[np.float64]

__all__ = ["BatchPool", "ExampleRobotInfo", "KinematicsError", "Robot"]

_DEFAULT_GRAVITY = (0.0, 0.0, -9.81)


@dataclass(frozen=True)
class BatchPool:
    """The Pinocchio objects behind batched dynamics.

    Attributes:
        pool: A ``pin.ModelPool`` holding one model/data per thread.
        threads: Number of threads used by ``pin.abaInParallel`` / ``pin.rneaInParallel``.
    """

    pool: Any
    threads: int


def _frozen(array: ArrayLike) -> FloatArray:
    """A read-only float64 copy."""
    out = np.array(array, dtype=float)
    out.setflags(write=False)
    return out


class Robot:
    """A fixed-base arm with a tip frame (see the module docstring).

    Build one with :meth:`from_urdf` or :meth:`from_example_robot_data`; the constructor
    takes an existing ``pin.Model`` (it is copied) for programmatic models.

    Attributes:
        n: Number of joints (``nq == nv == n``).
    """

    def __init__(
        self,
        model: pin.Model,
        tip_frame: str,
        *,
        visual_model: pin.GeometryModel | None = None,
        gravity: ArrayLike = _DEFAULT_GRAVITY,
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
        source: str | Path | None = self._urdf_path or name or (model.name or None)
        self._model = pin.Model(model)
        model = self._model
        self._name = name or model.name or "robot"

        for joint_id in range(1, model.njoints):
            joint = model.joints[joint_id]
            if joint.nq != 1 or joint.nv != 1:
                raise URDFError(
                    source,
                    f"joint {model.names[joint_id]!r} ({joint.shortname()}) has nq = {joint.nq}, "
                    f"nv = {joint.nv}: impactpb needs a fixed-base arm of revolute/prismatic "
                    "joints (nq == nv)",
                )
        if model.nq != model.nv or model.nv == 0:
            raise URDFError(
                source, f"expected a fixed-base arm, got nq = {model.nq}, nv = {model.nv}"
            )
        self._n = int(model.nv)

        frame_id = find_frame(model, tip_frame) if isinstance(tip_frame, str) else None
        if frame_id is None:
            raise URDFError(
                source,
                f"unknown tip frame {tip_frame!r}; frames that move with the arm: "
                f"{', '.join(movable_frame_names(model))}",
            )
        self._tip_frame = tip_frame
        self._tip_frame_id = int(frame_id)
        if model.frames[self._tip_frame_id].parentJoint == 0:
            raise URDFError(
                source,
                f"tip frame {tip_frame!r} is fixed to the base and never moves; frames that "
                f"move with the arm: {', '.join(movable_frame_names(model))}",
            )

        g = _to_float(gravity)
        if g is None or g.shape != (3,) or not np.all(np.isfinite(g)):
            raise URDFError(
                source, f"gravity: expected 3 finite values [m/s^2], got {_describe(gravity)}"
            )
        self._gravity = _frozen(g)
        model.gravity = pin.Motion(self._gravity.copy(), np.zeros(3))

        d = self._joint_vector(source, "damping", damping, model.damping, "N·m·s/rad")
        self._damping = _frozen(d)
        model.damping[:] = self._damping  # informative only: Pinocchio's ABA ignores it
        self._armature = _frozen(self._joint_vector(source, "armature", armature,
                                                    model.armature, "kg·m^2"))
        model.armature[:] = self._armature  # CRBA, ABA, RNEA and the energy include it

        self._lower = _frozen(model.lowerPositionLimit)
        self._upper = _frozen(model.upperPositionLimit)
        self._joint_names = tuple(model.names[i] for i in range(1, model.njoints))
        self._lower_triangle = np.tril_indices(self._n, -1)
        self._data = model.createData()
        self._visual_model = visual_model
        self._package_dirs = tuple(str(d) for d in package_dirs)
        self._pools: dict[int, BatchPool] = {}
        self._converted_joints: tuple[str, ...] = ()
        self._locked_joints: Mapping[str, float] = {}
        self._visual_error: str | None = None if visual_model is not None else "no visual model"
        self._check_mass_matrix(source)

    # ----------------------------------------------------------------------------------------
    # Construction
    # ----------------------------------------------------------------------------------------

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        tip_frame: str,
        package_dirs: Sequence[str | Path] | None = None,
        gravity: ArrayLike = _DEFAULT_GRAVITY,
        damping: ArrayLike | None = None,
        locked_joints: LockedJoints | None = None,
        name: str | None = None,
        *,
        extra_frames: ExtraFrames | None = None,
        armature: ArrayLike | None = None,
    ) -> Robot:
        """Load an arm from a URDF file.

        The file is validated first (see :mod:`impactpb.robot_urdf`): continuous joints
        become unlimited revolute joints, floating/planar joints are rejected, link inertias
        must be physically valid. Meshes are resolved through ``package_dirs``; when they
        cannot be, ``visual_model`` is None and ``visual_error`` says why (loading succeeds).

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
            visual_model=loaded.visual_model,
            gravity=gravity,
            damping=damping,
            name=name or loaded.robot_name,
            urdf_path=Path(path).expanduser().resolve(),
            package_dirs=loaded.package_dirs,
            armature=armature,
        )
        robot._converted_joints = loaded.converted_joints
        robot._locked_joints = dict(loaded.locked_joints)
        robot._visual_error = loaded.visual_error
        return robot

    @classmethod
    def from_example_robot_data(
        cls,
        name: str,
        tip_frame: str | None = None,
        locked_joints: LockedJoints | None = None,
        gravity: ArrayLike = _DEFAULT_GRAVITY,
        damping: ArrayLike | None = None,
        armature: ArrayLike | None = None,
    ) -> Robot:
        """Load an arm of the example-robot-data catalogue (see :mod:`impactpb.robot_catalog`).

        Args:
            name: Catalogue name, e.g. ``"ur5"``, ``"panda"``; see
                :meth:`available_example_robots`.
            tip_frame: Tip frame; default the catalogue's.
            locked_joints: Joints to lock; None uses the catalogue's default (e.g. the Panda
                fingers); an explicit value replaces it (``[]`` locks nothing).
            gravity: Gravity in the world frame (3,) [m/s²].
            damping: Joint viscous damping (n,) [N·m·s/rad]; None reads the URDF's.
            armature: Joint armature (rotor inertia) (n,) [kg·m²]; None = zero
                (example-robot-data's arms carry none).

        Returns:
            The robot, named ``name``.

        Raises:
            URDFError: Unknown name (the message lists the known ones) or a bad argument.
        """
        entry, urdf, package_dirs = robot_catalog.resolve(name)
        return cls.from_urdf(
            urdf,
            tip_frame=entry.tip_frame if tip_frame is None else tip_frame,
            package_dirs=package_dirs,
            gravity=gravity,
            damping=damping,
            locked_joints=entry.locked_joints if locked_joints is None else locked_joints,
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
        return robot_catalog.available()

    # ----------------------------------------------------------------------------------------
    # Properties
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
        """Visual geometry, or None when the meshes could not be resolved."""
        return self._visual_model

    @property
    def visual_error(self) -> str | None:
        """Why ``visual_model`` is None, else None."""
        return None if self._visual_model is not None else self._visual_error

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
    def tip_frame(self) -> str:
        """Name of the tip frame."""
        return self._tip_frame

    @property
    def tip_frame_id(self) -> int:
        """Pinocchio index of the tip frame."""
        return self._tip_frame_id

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
        return _frozen(self._model.friction)

    @property
    def lower_limits(self) -> FloatArray:
        """Lower joint limits (n,) [rad] or [m] (−inf when unlimited), read-only."""
        return self._lower

    @property
    def upper_limits(self) -> FloatArray:
        """Upper joint limits (n,) [rad] or [m] (+inf when unlimited), read-only."""
        return self._upper

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names in q order."""
        return self._joint_names

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Frames that move with the arm (each usable as a tip frame)."""
        return movable_frame_names(self._model)

    @property
    def converted_joints(self) -> tuple[str, ...]:
        """URDF ``continuous`` joints loaded as unlimited revolute joints."""
        return self._converted_joints

    @property
    def locked_joints(self) -> dict[str, float]:
        """Joints removed by locking, with their value [rad] or [m] (a copy)."""
        return dict(self._locked_joints)

    def __repr__(self) -> str:
        """Short description."""
        return f"Robot(name={self._name!r}, n={self._n}, tip_frame={self._tip_frame!r})"

    # ----------------------------------------------------------------------------------------
    # Dynamics, eq. (3)
    # ----------------------------------------------------------------------------------------

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """Joint-space inertia matrix R(q) of eq. (3) (CRBA, symmetrised).

        Args:
            q: Configuration (n,) or (B, n) [rad] or [m].

        Returns:
            (n, n) or (B, n, n) [kg·m²].
        """
        qa, single = self._as_states("q", q)
        model, data = self._model, self._data
        rows, cols = self._lower_triangle  # CRBA fills the upper triangle: mirror it
        if single:
            m = np.array(pin.crba(model, data, qa))
            m[rows, cols] = m[cols, rows]
            return m
        out = np.empty((qa.shape[0], self._n, self._n))
        for b in range(qa.shape[0]):
            out[b] = pin.crba(model, data, qa[b])
        out[:, rows, cols] = out[:, cols, rows]
        return out

    def bias_forces(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """C(q, q̇) q̇ + g(q) of eq. (3): RNEA with q̈ = 0 (gravity included, damping not).

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].

        Returns:
            Generalised forces, same shape [N·m].
        """
        qa, va, single = self._as_pair("q", q, "v", v)
        if single:  # RNEA (not nonLinearEffects) so that single == batched bitwise
            return np.array(pin.rnea(self._model, self._data, qa, va, np.zeros(self._n)))
        return self._rnea_batch(qa, va, np.zeros_like(qa))

    def gravity_torque(self, q: ArrayLike) -> FloatArray:
        """Gravity torque g(q) of eq. (3).

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            Same shape [N·m].
        """
        qa, single = self._as_states("q", q)
        if single:
            return np.array(pin.computeGeneralizedGravity(self._model, self._data, qa))
        zeros = np.zeros_like(qa)
        return self._rnea_batch(qa, zeros, zeros)

    def forward_dynamics(
        self, q: ArrayLike, v: ArrayLike, tau: ArrayLike, threads: int | None = None
    ) -> FloatArray:
        """Joint acceleration q̈ of eq. (3): ABA with the torque τ − D q̇.

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].
            tau: Joint torque, same shape [N·m].
            threads: Threads for a batch (``pin.abaInParallel``); None picks by batch size.

        Returns:
            q̈, same shape [rad/s²].
        """
        qa, va, single = self._as_pair("q", q, "v", v)
        ta = self._as_like("tau", tau, qa.shape)
        tau_eff = ta - va * self._damping
        if single:
            # WORLD convention: the variant abaInParallel runs, so single == batched bitwise
            return np.array(pin.aba(self._model, self._data, qa, va, tau_eff, pin.Convention.WORLD))
        batch = self.batch_pool(qa.shape[0], threads)
        out = np.empty_like(qa)
        # Pinocchio's batched API is column-major (n, B): transpose at this boundary only.
        pin.abaInParallel(batch.threads, batch.pool, qa.T, va.T, tau_eff.T, out.T)
        return out

    def inverse_dynamics(
        self, q: ArrayLike, v: ArrayLike, a: ArrayLike, threads: int | None = None
    ) -> FloatArray:
        """Torque τ of eq. (3) producing q̈ = a: RNEA(q, q̇, a) + D q̇.

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].
            a: Joint acceleration, same shape [rad/s²].
            threads: Threads for a batch; None picks by batch size.

        Returns:
            τ, same shape [N·m].
        """
        qa, va, single = self._as_pair("q", q, "v", v)
        aa = self._as_like("a", a, qa.shape)
        if single:
            return np.array(pin.rnea(self._model, self._data, qa, va, aa)) + self._damping * va
        return self._rnea_batch(qa, va, aa, threads) + va * self._damping

    def batch_pool(self, batch_size: int, threads: int | None = None) -> BatchPool:
        """The cached ``pin.ModelPool`` used for a batch of ``batch_size`` robots.

        Args:
            batch_size: Number of robots B in the batch.
            threads: Threads; None picks :func:`impactpb.threads.default_threads`. Never
                more than ``batch_size``.

        Returns:
            The pool (cached per thread count, so per batch size with ``threads=None``).

        Raises:
            InputError: ``batch_size`` or ``threads`` is not a positive integer.
        """
        if not isinstance(batch_size, (int, np.integer)) or batch_size < 1:
            raise InputError(f"batch_size: expected a positive integer, got {batch_size!r}")
        if threads is not None and not (isinstance(threads, (int, np.integer)) and threads >= 1):
            raise InputError(f"threads: expected a positive integer or None, got {threads!r}")
        count = resolve_threads(int(batch_size), threads)
        pool = self._pools.get(count)
        if pool is None:
            pool = BatchPool(pool=pin.ModelPool(self._model, count), threads=count)
            self._pools[count] = pool
        return pool

    def _rnea_batch(
        self, q: FloatArray, v: FloatArray, a: FloatArray, threads: int | None = None
    ) -> FloatArray:
        """RNEA over a (B, n) batch through the pool (no damping)."""
        batch = self.batch_pool(q.shape[0], threads)
        out = np.empty_like(q)
        pin.rneaInParallel(batch.threads, batch.pool, q.T, v.T, a.T, out.T)
        return out

    # ----------------------------------------------------------------------------------------
    # Tip kinematics
    # ----------------------------------------------------------------------------------------

    def tip_position(self, q: ArrayLike) -> FloatArray:
        """Tip position x(q) in the world frame.

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            (3,) or (B, 3) [m].
        """
        qa, single = self._as_states("q", q)
        if single:
            return self._tip_position(qa)
        return np.stack([self._tip_position(qb) for qb in qa])

    def _tip_position(self, q: FloatArray) -> FloatArray:
        pin.forwardKinematics(self._model, self._data, q)
        placement = pin.updateFramePlacement(self._model, self._data, self._tip_frame_id)
        return np.array(placement.translation)

    def tip_jacobian(self, q: ArrayLike) -> FloatArray:
        """Tip Jacobian J(q) = ∂x/∂q: linear part, LOCAL_WORLD_ALIGNED.

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            (3, n) or (B, 3, n) [m/rad].
        """
        qa, single = self._as_states("q", q)
        if single:
            return self._tip_jacobian(qa)
        return np.stack([self._tip_jacobian(qb) for qb in qa])

    def _tip_jacobian(self, q: FloatArray) -> FloatArray:
        jac = pin.computeFrameJacobian(
            self._model, self._data, q, self._tip_frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        return np.array(jac[:3])

    def tip_velocity(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """Tip velocity ẋ = J(q) q̇ in the world frame.

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].

        Returns:
            (3,) or (B, 3) [m/s].
        """
        qa, va, single = self._as_pair("q", q, "v", v)
        if single:
            return self._tip_velocity(qa, va)
        return np.stack([self._tip_velocity(qb, vb) for qb, vb in zip(qa, va)])

    def _tip_velocity(self, q: FloatArray, v: FloatArray) -> FloatArray:
        pin.forwardKinematics(self._model, self._data, q, v)
        motion = pin.getFrameVelocity(
            self._model, self._data, self._tip_frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        return np.array(motion.linear)

    def min_singular_value(self, q: ArrayLike) -> FloatArray | float:
        """Smallest singular value of the tip Jacobian (distance to a singularity).

        For n < 3 the Jacobian has n singular values and this is the smallest of them.

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            A float, or (B,) for a batch [m/rad].
        """
        sv = np.linalg.svd(self.tip_jacobian(q), compute_uv=False)
        return float(sv[-1]) if sv.ndim == 1 else np.asarray(sv[:, -1], dtype=float)

    def manipulability(self, q: ArrayLike) -> FloatArray | float:
        """Yoshikawa's manipulability of the tip position: product of J's singular values.

        Equals sqrt(det(J Jᵀ)) for n ≥ 3 and sqrt(det(Jᵀ J)) for n < 3.

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            A float, or (B,) for a batch [m^k/rad^k], k = min(3, n).
        """
        sv = np.linalg.svd(self.tip_jacobian(q), compute_uv=False)
        return float(np.prod(sv)) if sv.ndim == 1 else np.asarray(np.prod(sv, axis=1), dtype=float)

    # ----------------------------------------------------------------------------------------
    # Energy
    # ----------------------------------------------------------------------------------------

    def kinetic_energy(self, q: ArrayLike, v: ArrayLike) -> FloatArray | float:
        """Kinetic energy ½ q̇ᵀ R(q) q̇.

        Args:
            q: Configuration (n,) or (B, n) [rad].
            v: Joint velocity, same shape [rad/s].

        Returns:
            A float, or (B,) for a batch [J].
        """
        qa, va, single = self._as_pair("q", q, "v", v)
        model, data = self._model, self._data
        if single:
            return float(pin.computeKineticEnergy(model, data, qa, va))
        return np.array([pin.computeKineticEnergy(model, data, qb, vb) for qb, vb in zip(qa, va)])

    def potential_energy(self, q: ArrayLike) -> FloatArray | float:
        """Gravitational potential energy −Σ mᵢ gᵀ cᵢ(q) for the robot's gravity g.

        Its gradient is the gravity torque g(q) of eq. (3), so KE + PE is conserved by the
        passive, undamped dynamics. The zero is at world height 0 of each link's COM.

        Args:
            q: Configuration (n,) or (B, n) [rad].

        Returns:
            A float, or (B,) for a batch [J].
        """
        qa, single = self._as_states("q", q)
        model, data = self._model, self._data
        if single:
            return float(pin.computePotentialEnergy(model, data, qa))
        return np.array([pin.computePotentialEnergy(model, data, qb) for qb in qa])

    # ----------------------------------------------------------------------------------------
    # Inverse kinematics
    # ----------------------------------------------------------------------------------------

    def inverse_kinematics(
        self,
        target: ArrayLike,
        q_seed: ArrayLike,
        tol: float = 1e-10,
        max_iter: int = 200,
        damping: float = 1e-6,
        respect_limits: bool = True,
        singular_tol: float = 1e-6,
    ) -> FloatArray:
        """Joint configuration that puts the tip at ``target`` (damped least squares).

        Levenberg–Marquardt on the tip position: ``Δq = Jᵀ (J Jᵀ + λ I)⁻¹ (x* − x(q))``,
        with λ starting at ``damping`` and raised ×10 whenever a step does not reduce the
        error (lowered ×10 after a successful one). With ``respect_limits`` every iterate is
        clipped to the joint limits. For a redundant arm the answer is the solution reached
        from ``q_seed``, not a particular optimum.

        Args:
            target: Desired tip position in the world frame (3,) [m].
            q_seed: Initial guess (n,) [rad] (clipped to the limits if ``respect_limits``).
            tol: Convergence threshold on ‖x(q) − target‖ [m].
            max_iter: Maximum number of accepted or rejected steps.
            damping: Initial regularisation λ added to J Jᵀ [m²].
            respect_limits: Keep iterates inside ``[lower_limits, upper_limits]``.
            singular_tol: A solution whose smallest Jacobian singular value is below this
                [m/rad] is rejected as singular.

        Returns:
            q (n,) [rad] with ‖x(q) − target‖ ≤ tol.

        Raises:
            InputError: Bad arguments (shape, non-finite, non-positive tolerances).
            KinematicsError: No convergence within ``max_iter`` (target out of reach or
                blocked by limits), or convergence onto a singular configuration.
        """
        x_star = _to_float(target)
        if x_star is None or x_star.shape != (3,) or not np.all(np.isfinite(x_star)):
            raise InputError(f"target: expected 3 finite values [m], got {_describe(target)}")
        q = _to_float(q_seed)
        if q is None or q.shape != (self._n,) or not np.all(np.isfinite(q)):
            raise InputError(
                f"q_seed: expected {self._n} finite values [rad], got {_describe(q_seed)}"
            )
        for label, value in (("tol", tol), ("damping", damping), ("singular_tol", singular_tol)):
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise InputError(f"{label}: expected a finite number >= 0, got {value!r}")
        if tol <= 0:
            raise InputError(f"tol: expected a number > 0, got {tol!r}")
        if not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
            raise InputError(f"max_iter: expected a positive integer, got {max_iter!r}")

        def clip(qq: FloatArray) -> FloatArray:
            return np.clip(qq, self._lower, self._upper) if respect_limits else qq

        q = clip(q.copy())
        err_vec = x_star - self._tip_position(q)
        err = float(np.linalg.norm(err_vec))
        lam = max(float(damping), 1e-300)
        iterations = 0
        stalled = False
        while err > tol and iterations < max_iter:
            iterations += 1
            jac = self._tip_jacobian(q)
            step = jac.T @ np.linalg.solve(jac @ jac.T + lam * np.eye(3), err_vec)
            q_new = clip(q + step)
            new_vec = x_star - self._tip_position(q_new)
            new_err = float(np.linalg.norm(new_vec))
            if new_err < err:
                q, err_vec, err = q_new, new_vec, new_err
                lam = max(lam / 10.0, float(damping))
            else:
                lam *= 10.0
                if lam > 1e12:  # no step reduces the error: a local minimum of ‖x − x*‖
                    stalled = True
                    break

        sigma = float(np.linalg.svd(self._tip_jacobian(q), compute_uv=False)[-1])
        if err > tol:
            at_limits = [
                name
                for name, qi, lo, hi in zip(self._joint_names, q, self._lower, self._upper)
                if respect_limits and (qi <= lo or qi >= hi)
            ]
            if sigma < 1e-3:
                hint = "near a singularity: the target is probably out of reach"
            elif at_limits:
                hint = f"joints at their limits: {', '.join(at_limits)}"
            elif stalled:
                hint = "no step reduces the distance: the target is outside the workspace"
            else:
                hint = "increase max_iter or try another q_seed"
            raise KinematicsError(
                f"inverse kinematics did not converge to target {x_star.tolist()} m: residual "
                f"{err:.3e} m after {iterations} iterations, smallest singular value of J "
                f"{sigma:.3e} m/rad ({hint})",
                target=x_star,
                q=q,
                residual=err,
                min_singular_value=sigma,
                iterations=iterations,
            )
        if sigma < singular_tol:
            raise KinematicsError(
                f"inverse kinematics converged onto a singular configuration for target "
                f"{x_star.tolist()} m: smallest singular value of J {sigma:.3e} m/rad "
                f"< singular_tol = {singular_tol:.1e}",
                target=x_star,
                q=q,
                residual=err,
                min_singular_value=sigma,
                iterations=iterations,
            )
        return q

    # ----------------------------------------------------------------------------------------
    # Input handling and checks
    # ----------------------------------------------------------------------------------------

    def _as_states(self, label: str, x: ArrayLike) -> tuple[FloatArray, bool]:
        """(n,) → single, (B, n) → batch (C-contiguous float64); anything else is an error."""
        arr = _to_float(x)
        if arr is not None:
            if arr.ndim == 1 and arr.shape[0] == self._n:
                return arr, True
            if arr.ndim == 2 and arr.shape[1] == self._n and arr.shape[0] > 0:
                return arr, False
        raise InputError(
            f"{label}: expected shape ({self._n},) or (B, {self._n}) for the {self._n}-joint "
            f"robot {self._name!r}, got {_describe(x)}"
        )

    def _as_pair(
        self, label_a: str, a: ArrayLike, label_b: str, b: ArrayLike
    ) -> tuple[FloatArray, FloatArray, bool]:
        """Two state arrays of the same shape."""
        aa, single = self._as_states(label_a, a)
        bb = self._as_like(label_b, b, aa.shape)
        return aa, bb, single

    def _as_like(self, label: str, x: ArrayLike, shape: tuple[int, ...]) -> FloatArray:
        """An array of exactly ``shape``."""
        arr = _to_float(x)
        if arr is None or arr.shape != shape:
            raise InputError(f"{label}: expected shape {shape}, got {_describe(x)}")
        return arr

    def _joint_vector(
        self,
        source: str | Path | None,
        label: str,
        value: ArrayLike | None,
        default: ArrayLike,
        unit: str,
    ) -> FloatArray:
        """A per-joint vector argument: (n,), finite, >= 0 (``default`` when None)."""
        if value is None:
            return np.array(default, dtype=float)
        arr = _to_float(value)
        if arr is None or arr.shape != (self._n,) or not np.all(np.isfinite(arr)):
            raise URDFError(
                source,
                f"{label}: expected {self._n} finite values >= 0 [{unit}] for a "
                f"{self._n}-joint robot, got {_describe(value)}",
            )
        if np.any(arr < 0):
            raise URDFError(source, f"{label}: values must be >= 0, got {arr.tolist()}")
        return arr

    def _check_mass_matrix(self, source: str | Path | None) -> None:
        """R(q) must be positive definite: every joint has to move some inertia."""
        rng = np.random.default_rng(0)
        # unlimited joints (±inf, or Pinocchio's ±DBL_MAX default of a model built in code)
        lo = np.where(np.abs(self._lower) < 1e6, self._lower, -math.pi)
        hi = np.where(np.abs(self._upper) < 1e6, self._upper, math.pi)
        samples = [np.clip(np.zeros(self._n), lo, hi)] + [rng.uniform(lo, hi) for _ in range(2)]
        for q in samples:
            m = self.mass_matrix(q)
            eig = np.linalg.eigvalsh(m)
            if not np.all(np.isfinite(eig)) or eig[0] <= 1e-12 * max(float(eig[-1]), 1e-300):
                diag = np.diag(m)
                suspects = [
                    name
                    for name, d in zip(self._joint_names, diag)
                    if d <= 1e-12 * max(float(diag.max()), 1e-300)
                ]
                if len(suspects) == 1:
                    who = f"joint {suspects[0]!r} moves no mass"
                elif suspects:
                    who = f"joints {', '.join(map(repr, suspects))} move no mass"
                else:
                    who = "a combination of joints moves no mass"
                raise URDFError(
                    source,
                    f"the mass matrix is singular at q = {np.round(q, 4).tolist()} "
                    f"(smallest eigenvalue {eig[0]:.3e}): {who}; give the links they carry an "
                    "<inertial> with mass > 0",
                )


def _to_float(x: object) -> FloatArray | None:
    """``x`` as a C-contiguous float64 array, or None if it is not numeric."""
    if x is None or isinstance(x, (str, bytes)):
        return None
    try:
        return np.ascontiguousarray(x, dtype=float)
    except (TypeError, ValueError):
        return None


def _describe(x: object) -> str:
    """Short description of a bad value for an error message."""
    arr = _to_float(x)
    if arr is not None:
        if arr.ndim == 0:
            return f"the scalar {float(arr)!r}"
        if arr.size <= 6:
            return f"{arr.tolist()} (shape {arr.shape})"
        return f"an array of shape {arr.shape}"
    return repr(x)
