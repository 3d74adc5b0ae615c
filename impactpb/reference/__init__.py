"""The reference motion ``q_r(s)`` of one cycle (paper Section II-E and V) and its design.

The desired motion of cycle ``i`` is ``q_d(t) = q_r(t − t_s(i−1))`` (eq. (8)).

- :mod:`~impactpb.reference.protocol`: the :class:`Reference` protocol.
- :mod:`~impactpb.reference.cubic`: :class:`CubicImpactReference`, the cubic of Section V
  with the conditions (10)-(12).
- :mod:`~impactpb.reference.adaptive`: :class:`AdaptiveCubicReference`, the cubic with Φ̂
  of (12) re-estimated at every impact (:mod:`~impactpb.reference.adaptive_phi`:
  :class:`ImpactMapEstimator`, least squares with forgetting).
- :mod:`~impactpb.reference.design`: :func:`design_cubic_reference`, from a tip impact
  point and velocity (the model is used once, at design time); its result
  :class:`DesignedReference` (:mod:`~impactpb.reference.designed`).
- The conditions of Section II-E: the free-flight / inside checks
  (:mod:`~impactpb.reference.distance_profile`), ``c_v`` of eq. (14)
  (:mod:`~impactpb.reference.velocity_condition`) and ``c_wmax`` of eq. (13)
  (:mod:`~impactpb.reference.distance_condition`), on the joint-space surface of
  :mod:`~impactpb.reference.surface_kinematics`.
"""

from impactpb.reference.adaptive import AdaptiveCubicReference
from impactpb.reference.adaptive_phi import ImpactMapEstimator
from impactpb.reference.condition_window import ConditionConstant
from impactpb.reference.cubic import PHASE_TOL, CubicImpactReference
from impactpb.reference.design import design_cubic_reference
from impactpb.reference.designed import DesignedReference
from impactpb.reference.distance_condition import distance_condition_constant
from impactpb.reference.distance_profile import DistanceProfile, check_distance_profile
from impactpb.reference.protocol import Reference
from impactpb.reference.surface_kinematics import distance_and_gradient, project_onto_surface
from impactpb.reference.velocity_condition import velocity_condition_constant

__all__ = [
    "PHASE_TOL",
    "AdaptiveCubicReference",
    "ConditionConstant",
    "CubicImpactReference",
    "DesignedReference",
    "DistanceProfile",
    "ImpactMapEstimator",
    "Reference",
    "check_distance_profile",
    "design_cubic_reference",
    "distance_and_gradient",
    "distance_condition_constant",
    "project_onto_surface",
    "velocity_condition_constant",
]
