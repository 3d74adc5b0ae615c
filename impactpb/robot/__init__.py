"""The robot model: a fixed-base URDF arm with a tip frame, on top of Pinocchio.

:class:`Robot` is the only place the plant's rigid-body dynamics are evaluated. It wraps a
``pin.Model`` of an arm whose joints are all revolute or prismatic (``n == nq == nv``) and a
tip frame (the point that strikes the surface), and provides the quantities of the paper's
dynamics (3), ``R(q) q̈ + C(q, q̇) q̇ + D q̇ + g(q) = τ``, the tip kinematics and the inverse
kinematics of the tip position. Every method accepts a single state ``(n,)`` or a batch
``(B, n)`` and answers in kind. The package, one concept per module:

- :mod:`~impactpb.robot.robot`: :class:`Robot`, built from a URDF or the catalogue;
- :mod:`~impactpb.robot.model`: the validated model, tip frame, gravity, damping D, armature;
- :mod:`~impactpb.robot.model_checks`: the checks that a model is a simulable arm;
- :mod:`~impactpb.robot.dynamics`: R(q) (CRBA), RNEA, ABA, damping, energy, batched;
- :mod:`~impactpb.robot.kinematics`: tip position, Jacobian, velocity, singular values;
- :mod:`~impactpb.robot.ik`: inverse kinematics (damped least squares);
- :mod:`~impactpb.robot.inputs`: array arguments and their shape checks;
- :mod:`~impactpb.robot.urdf`: loading a URDF (:mod:`~impactpb.robot.urdf_xml`,
  :mod:`~impactpb.robot.urdf_validation`, :mod:`~impactpb.robot.urdf_inertia`,
  :mod:`~impactpb.robot.locking`, :mod:`~impactpb.robot.frames`);
- :mod:`~impactpb.robot.catalog`: the example-robot-data arms.

The batch pools of the batched dynamics live in :mod:`impactpb.threads`.
"""

from __future__ import annotations

from impactpb.errors import KinematicsError
from impactpb.robot.catalog import ExampleRobotInfo
from impactpb.robot.robot import Robot

__all__ = ["ExampleRobotInfo", "KinematicsError", "Robot"]
