"""Exception hierarchy of impactpb.

Every error the library raises on purpose derives from :class:`ImpactPBError`,
so a caller (and the CLI, which turns them into exit code 2 or 1) can catch one
base class. Each subclass carries the fields that locate the problem.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

#: Deprecated names of this module -> their new names (kept for one release).
DEPRECATED_NAMES = {"ReferenceError": "ReferenceDesignError"}


class ImpactPBError(Exception):
    """Base class of every error raised by impactpb."""


class InputError(ImpactPBError):
    """Bad input from the user: a config, a file, an argument (CLI exit code 2)."""


class ConfigError(InputError):
    """A config field holds a bad value.

    Attributes:
        field: Dotted path of the field, e.g. ``controller.kv``.
        message: What was expected and what was found.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}" if field else message)


class UnknownShippedFileError(InputError):
    """A name is not one of the files shipped with the package (:mod:`impactpb.shipped`).

    Attributes:
        kind: What was looked up: ``"config"`` or ``"robot"``.
        name: The name asked for.
        available: The names that exist, sorted.
    """

    def __init__(self, kind: str, name: str, available: Sequence[str]) -> None:
        self.kind = kind
        self.name = name
        self.available = tuple(available)
        listed = ", ".join(self.available) if self.available else "none"
        super().__init__(f"unknown shipped {kind} {name!r} (available: {listed})")


class URDFError(InputError):
    """A robot description cannot be loaded or is physically invalid.

    Attributes:
        path: The URDF file (or example-robot-data name) concerned.
        message: What is wrong.
    """

    def __init__(self, path: str | Path | None, message: str) -> None:
        self.path = None if path is None else str(path)
        self.message = message
        super().__init__(f"{self.path}: {message}" if self.path else message)


class KinematicsError(InputError):
    """Inverse kinematics failed: no convergence, or convergence onto a singularity.

    Attributes:
        target: The requested tip position (3,) [m].
        q: The best configuration found (n,) [rad] or [m].
        residual: Distance from the tip to the target at ``q`` [m].
        min_singular_value: Smallest singular value of the tip Jacobian at ``q`` [m/rad].
        iterations: Iterations performed.
        message: What went wrong.
    """

    def __init__(
        self,
        message: str,
        target: object,
        q: object,
        residual: float,
        min_singular_value: float,
        iterations: int,
    ) -> None:
        self.message = message
        self.target = target
        self.q = q
        self.residual = residual
        self.min_singular_value = min_singular_value
        self.iterations = iterations
        super().__init__(message)


class SurfaceError(InputError):
    """A surface is ill-defined (zero normal, negative radius, ...)."""


class ImpactError(ImpactPBError):
    """The impact map cannot be formed (singular contact, tip not at the surface)."""


class ReferenceDesignError(InputError):
    """A reference motion violates the paper's conditions (10)-(14) or cannot be designed."""


class PenetrationError(InputError):
    """An initial state has the tip inside the surface (f < 0)."""


class RunDirInconsistentError(InputError):
    """A run directory whose files do not belong to one run (``outputs.load_run``)."""


class SimulationError(ImpactPBError):
    """The simulation failed (divergence, NaN); the partial trajectory is kept.

    Attributes:
        time: Simulated time of the failure [s].
        cause: Short description of the cause.
        robot: Index of the robot in the batch, or None.
        trajectory: The trajectory up to the failure, when available.
        diverged: The state became NaN/inf or a joint speed exceeded ``sim.max_speed``.
    """

    def __init__(
        self,
        time: float,
        cause: str,
        robot: int | None = None,
        trajectory: object | None = None,
        diverged: bool = False,
    ) -> None:
        self.time = time
        self.cause = cause
        self.robot = robot
        self.trajectory = trajectory
        self.diverged = diverged
        who = "" if robot is None else f" (robot {robot})"
        super().__init__(f"simulation failed at t = {time:.6f} s{who}: {cause}")


class SimulationInterrupted(SimulationError):
    """The run was interrupted (SIGINT / SIGTERM); the trajectory up to there is kept.

    Attributes:
        signal_name: ``"SIGINT"`` or ``"SIGTERM"``.
    """

    def __init__(
        self, time: float, trajectory: object | None = None, signal_name: str = "SIGINT"
    ) -> None:
        super().__init__(time, f"interrupted ({signal_name})", None, trajectory)
        self.signal_name = signal_name
        self.args = (f"simulation interrupted at t = {time:.6f} s ({signal_name})",)

    def __str__(self) -> str:
        return str(self.args[0])


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that a run stops the same way and keeps its data."""

    signal_name = "SIGTERM"


def deprecated_name(module: str, name: str) -> Any:
    """The class a deprecated name of :data:`DEPRECATED_NAMES` stands for, with a warning.

    Args:
        module: Module the name was looked up in (for the messages), e.g. ``"impactpb"``.
        name: The attribute asked for.

    Returns:
        The class under its new name.

    Raises:
        AttributeError: If ``name`` is not a deprecated name.
    """
    new = DEPRECATED_NAMES.get(name)
    if new is None:
        raise AttributeError(f"module {module!r} has no attribute {name!r}")
    warnings.warn(
        f"{module}.{name} is deprecated (it shadows a builtin) and will be removed in the "
        f"next release: use {module}.{new}",
        DeprecationWarning,
        stacklevel=3,
    )
    return globals()[new]


def __getattr__(name: str) -> Any:
    """Deprecated aliases (PEP 562): ``ReferenceError`` is :class:`ReferenceDesignError`."""
    return deprecated_name(__name__, name)
