"""What the hybrid step of one robot gives back: its events as values, or its failure.

:class:`~.hybrid.HybridStepper` walks each robot through one step and returns, per robot,
the events of that step in time order (an :class:`Impact`, a :class:`ContactStart`, a
:class:`Release`, a :class:`Drift`) with the gap at its end, or the error that failed the
robot (one of :data:`FAILURES`; the other robots of the batch go on).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from impactpb.errors import ImpactPBError
from impactpb.impact import ImpactResult

__all__ = [
    "FAILURES", "ContactStart", "Drift", "Event", "Impact", "ImpactRequest", "Outcome", "Release",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Impact:
    """An impact at ``t`` [s], configuration ``q`` [rad], velocity ``v_pre`` [rad/s] before."""

    t: float
    q: FloatArray
    v_pre: FloatArray
    result: ImpactResult
    contact_after: bool


@dataclass(frozen=True)
class ContactStart:
    """Sustained contact starts at ``t`` [s] (``landing``: without an impact)."""

    t: float
    q: FloatArray
    v: FloatArray
    landing: bool


@dataclass(frozen=True)
class Release:
    """The contact releases at ``t`` [s] (the force would turn tensile)."""

    t: float
    q: FloatArray
    v: FloatArray


@dataclass(frozen=True)
class Drift:
    """|f| [m] removed by the projection after a contact step."""

    drift: float


Event = Impact | ContactStart | Release | Drift


#: What the walk of one robot yields: the state ``(q, q̇⁻)`` (n,) of an impact; it is sent
#: back the law's :class:`ImpactResult` there.
ImpactRequest = tuple[FloatArray, FloatArray]
#: The end of one robot's step: ``(f [m], ḟ [m/s], events)``, or the error that failed it.
Outcome = tuple[float, float, list[Event]] | Exception

#: The errors that fail one robot of a run (the others go on).
FAILURES = (ImpactPBError, ArithmeticError, ValueError, RuntimeError, np.linalg.LinAlgError)
