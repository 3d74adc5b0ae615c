"""Model-free controllers: PD feedback (20) and the repetitive controller (32)-(33).

Nothing in this package knows the robot model: it never imports Pinocchio,
:mod:`impactpb.robot` or :mod:`impactpb.impact` (a test parses the imports).
"""

from impactpb.control.base import Controller, Gain, ZeroTorque, validate_gain, validate_scalar
from impactpb.control.pd import PassivityPD
from impactpb.control.repetitive import CycleMemory, RepetitiveController

__all__ = [
    "Controller",
    "CycleMemory",
    "Gain",
    "PassivityPD",
    "RepetitiveController",
    "ZeroTorque",
    "validate_gain",
    "validate_scalar",
]
