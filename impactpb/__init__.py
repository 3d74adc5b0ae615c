"""impactpb: periodic robot motions with impacts.

Exact hybrid simulation of robot arms whose tip strikes a surface once per cycle,
controlled by the model-free passivity-based controllers of Uemura & Kawamura:
the PD feedback (20) and the repetitive controller (32)-(33).

The public names below are re-exported lazily (PEP 562): ``import impactpb`` does
not import Pinocchio, so the model-free ``impactpb.control`` package stays free of
it, and start-up does no work.
"""

from __future__ import annotations

import importlib
import warnings
from typing import TYPE_CHECKING, Any

from impactpb.errors import (
    DEPRECATED_NAMES,
    ConfigError,
    ImpactError,
    ImpactPBError,
    InputError,
    KinematicsError,
    PenetrationError,
    ReferenceDesignError,
    SimulationError,
    SimulationInterrupted,
    SurfaceError,
    UnknownShippedFileError,
    URDFError,
    deprecated_name,
)

__version__ = "0.1.0"

# public name -> module that defines it
_LAZY: dict[str, str] = {
    "Robot": "impactpb.robot",
    "Surface": "impactpb.surfaces",
    "Plane": "impactpb.surfaces",
    "Sphere": "impactpb.surfaces",
    "Box": "impactpb.surfaces",
    "Cylinder": "impactpb.surfaces",
    "SurfaceUnion": "impactpb.surfaces",
    "Intersection": "impactpb.surfaces",
    "Inverted": "impactpb.surfaces",
    "FromFunction": "impactpb.surfaces",
    "make_surface": "impactpb.surfaces",
    "impact_map": "impactpb.impact",
    "post_impact_velocity": "impactpb.impact",
    "ImpactLaw": "impactpb.impact",
    "ImpactResult": "impactpb.impact",
    "CubicImpactReference": "impactpb.reference",
    "DesignedReference": "impactpb.reference",
    "design_cubic_reference": "impactpb.reference",
    "Controller": "impactpb.control",
    "PassivityPD": "impactpb.control",
    "RepetitiveController": "impactpb.control",
    "ZeroTorque": "impactpb.control",
    "Plant": "impactpb.sim",
    "InitialState": "impactpb.sim",
    "SimSettings": "impactpb.sim",
    "simulate": "impactpb.sim",
    "Trajectory": "impactpb.sim",
    "BuiltExperiment": "impactpb.config",
    "Experiment": "impactpb.config",
    "load_experiment": "impactpb.config",
}

__all__ = [
    "Box",
    "BuiltExperiment",
    "ConfigError",
    "Controller",
    "CubicImpactReference",
    "Cylinder",
    "DesignedReference",
    "Experiment",
    "FromFunction",
    "ImpactError",
    "ImpactLaw",
    "ImpactPBError",
    "ImpactResult",
    "InitialState",
    "InputError",
    "KinematicsError",
    "Intersection",
    "Inverted",
    "PassivityPD",
    "PenetrationError",
    "Plane",
    "Plant",
    "ReferenceDesignError",
    "RepetitiveController",
    "Robot",
    "SimSettings",
    "SimulationError",
    "SimulationInterrupted",
    "Sphere",
    "Surface",
    "SurfaceError",
    "SurfaceUnion",
    "Trajectory",
    "URDFError",
    "UnknownShippedFileError",
    "ZeroTorque",
    "design_cubic_reference",
    "impact_map",
    "load_experiment",
    "make_surface",
    "post_impact_velocity",
    "simulate",
    "__version__",
]


def __getattr__(name: str) -> Any:
    """Import a public name on first use (PEP 562); warn on a deprecated name."""
    if name in DEPRECATED_NAMES:  # ReferenceError -> ReferenceDesignError, one release
        return deprecated_name(__name__, name)
    if name == "Union":  # Union -> SurfaceUnion (it shadowed typing.Union), one release
        warnings.warn("impactpb.Union is deprecated and will be removed in the next release: "
                      "use impactpb.SurfaceUnion", DeprecationWarning, stacklevel=2)
        return __getattr__("SurfaceUnion")
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'impactpb' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from impactpb.config import BuiltExperiment, Experiment, load_experiment
    from impactpb.control import Controller, PassivityPD, RepetitiveController, ZeroTorque
    from impactpb.impact import ImpactLaw, ImpactResult, impact_map, post_impact_velocity
    from impactpb.reference import CubicImpactReference, DesignedReference, design_cubic_reference
    from impactpb.robot import Robot
    from impactpb.sim import InitialState, Plant, SimSettings, Trajectory, simulate
    from impactpb.surfaces import (
        Box,
        Cylinder,
        FromFunction,
        Intersection,
        Inverted,
        Plane,
        Sphere,
        Surface,
        SurfaceUnion,
        make_surface,
    )
