"""Checks of the arguments of the impact law (restitution, tolerance, robot, surface, states).

Joint states are a single state (n,) or a batch (B, n), handled as a batch. A restitution
outside [0, 1] raises :class:`~impactpb.errors.ConfigError` (field ``impact.restitution``), a
surface that is not a Surface :class:`~impactpb.errors.SurfaceError`, anything else
:class:`~impactpb.errors.InputError`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.errors import ConfigError, InputError, SurfaceError
from impactpb.surfaces import Surface

FloatArray = npt.NDArray[np.float64]

#: Default distance [m] within which the tip counts as on the surface.
DEFAULT_CONTACT_TOL = 1e-6


def validate_restitution(restitution: Any, field: str = "impact.restitution") -> float:
    """Check a Newton restitution coefficient.

    Args:
        restitution: The coefficient e [-], a real number in [0, 1].
        field: Config field named in the error.

    Returns:
        ``e`` as a float.

    Raises:
        ConfigError: ``e`` is not a real number in [0, 1] (NaN included).
    """
    if isinstance(restitution, bool) or not isinstance(
        restitution, (int, float, np.integer, np.floating)
    ):
        raise ConfigError(field, f"expected a number in [0, 1], got {restitution!r}")
    e = float(restitution)
    if not (0.0 <= e <= 1.0):  # also rejects NaN
        raise ConfigError(field, f"expected a value in [0, 1], got {e}")
    return e


def restitutions(restitution: Any, batch: int) -> FloatArray | float:
    """Check the restitution of ``batch`` impacts: one number, or one per impact (B,) [-].

    Raises:
        ConfigError: Not numbers in [0, 1], or not ``batch`` of them.
    """
    if np.ndim(restitution) == 0:
        value = restitution.item() if isinstance(restitution, np.ndarray) else restitution
        return validate_restitution(value, "restitution")
    e = np.asarray(restitution)
    if e.shape != (batch,):
        raise ConfigError("restitution", f"expected one per impact ({batch},), got {e.shape}")
    return np.array([validate_restitution(x, "restitution") for x in e.tolist()])


def check_contact_tol(contact_tol: Any) -> float:
    """Check the contact tolerance, a positive finite distance [m].

    Raises:
        InputError: Not a real number, or not positive and finite.
    """
    if isinstance(contact_tol, bool) or not isinstance(
        contact_tol, (int, float, np.integer, np.floating)
    ):
        raise InputError(f"contact_tol: expected a positive distance [m], got {contact_tol!r}")
    tol = float(contact_tol)
    if not (math.isfinite(tol) and tol > 0.0):
        raise InputError(f"contact_tol: expected a positive finite distance [m], got {tol}")
    return tol


def check_robot(robot: object) -> int:
    """Check that ``robot`` has the Robot API the law uses; return its joint count n.

    Raises:
        InputError: A method or attribute of the Robot API is missing.
    """
    for attr in ("n", "mass_matrix", "tip_position", "tip_jacobian", "tip_velocity"):
        if not hasattr(robot, attr):
            raise InputError(
                f"robot: expected an impactpb.Robot (missing {attr!r}), got {type(robot).__name__}"
            )
    return int(getattr(robot, "n"))


def check_surface(surface: Any) -> Surface:
    """Check that ``surface`` satisfies the Surface protocol.

    Raises:
        SurfaceError: It does not.
    """
    if not isinstance(surface, Surface):
        raise SurfaceError(
            f"surface: expected a Surface (distance_and_normal, normal, ...), "
            f"got {type(surface).__name__}"
        )
    return surface


def as_states(label: str, x: npt.ArrayLike, n: int) -> tuple[FloatArray, bool]:
    """A single state or a batch as a batch: (n,) → ((1, n), True); (B, n) → ((B, n), False).

    Raises:
        InputError: Any other shape, or not numbers.
    """
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise InputError(f"{label}: expected shape ({n},) or (B, {n}), got {x!r}") from err
    if arr.ndim == 1 and arr.shape[0] == n:
        return arr[None, :], True
    if arr.ndim == 2 and arr.shape[1] == n and arr.shape[0] > 0:
        return arr, False
    raise InputError(f"{label}: expected shape ({n},) or (B, {n}), got shape {arr.shape}")


def as_like(label: str, x: npt.ArrayLike, shape: tuple[int, ...]) -> FloatArray:
    """``x`` as an array of the batch shape ``shape`` of the states it goes with.

    Raises:
        InputError: A different shape, or not numbers.
    """
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise InputError(f"{label}: expected shape {shape}, got {x!r}") from err
    if arr.ndim == 1 and len(shape) == 2 and shape[0] == 1:
        arr = arr[None, :]
    if arr.shape != shape:
        raise InputError(f"{label}: expected shape {shape}, got shape {arr.shape}")
    return arr
