"""Model-free controllers: PD feedback (20) and the repetitive controller (32)-(33).

Nothing in this package knows the robot model: it never imports Pinocchio,
:mod:`impactpb.robot` or :mod:`impactpb.impact` (a test parses the imports).

- :mod:`~impactpb.control.base`: the :class:`Controller` protocol and the abstract
  :class:`BaseController` of the shipped controllers.
- :mod:`~impactpb.control.arguments`, :mod:`~impactpb.control.gains`: argument and
  gain validation.
- :mod:`~impactpb.control.zero_torque`, :mod:`~impactpb.control.pd`,
  :mod:`~impactpb.control.repetitive` (with its :mod:`~impactpb.control.cycle_memory`):
  the controllers.
"""

from impactpb.control.arguments import validate_scalar
from impactpb.control.base import BaseController, Controller
from impactpb.control.cycle_memory import CycleMemory
from impactpb.control.gains import Gain, validate_gain
from impactpb.control.pd import PassivityPD
from impactpb.control.repetitive import RepetitiveController
from impactpb.control.zero_torque import ZeroTorque

__all__ = [
    "BaseController",
    "Controller",
    "CycleMemory",
    "Gain",
    "PassivityPD",
    "RepetitiveController",
    "ZeroTorque",
    "validate_gain",
    "validate_scalar",
]
