"""impactpb: periodic robot motions with impacts.

Exact hybrid simulation of robot arms whose tip strikes a surface once per cycle,
controlled by the model-free passivity-based controllers of Uemura & Kawamura:
the PD feedback (20) and the repetitive controller (32)-(33).
"""

from impactpb.errors import (
    ConfigError,
    ImpactError,
    ImpactPBError,
    InputError,
    PenetrationError,
    ReferenceError,
    SimulationError,
    SurfaceError,
    URDFError,
)

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "ImpactError",
    "ImpactPBError",
    "InputError",
    "PenetrationError",
    "ReferenceError",
    "SimulationError",
    "SurfaceError",
    "URDFError",
    "__version__",
]
