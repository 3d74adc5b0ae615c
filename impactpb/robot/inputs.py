"""Array arguments of the robot: conversion to float64, shape checks, error descriptions.

Every :class:`~impactpb.robot.Robot` method accepts a single state ``(n,)`` or a batch
``(B, n)`` and answers in kind; the helpers here decide which it is and turn anything else
into an :class:`~impactpb.errors.InputError` that says what was expected. Inputs are checked
for shape, not for NaN (a NaN propagates and the simulator reports it).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impactpb.errors import InputError

FloatArray = NDArray[np.float64]


def to_float(x: object) -> FloatArray | None:
    """``x`` as a C-contiguous float64 array, or None if it is not numeric.

    Args:
        x: Any value.

    Returns:
        The array (not copied when ``x`` already is one), or None.
    """
    if x is None or isinstance(x, (str, bytes)):
        return None
    try:
        return np.ascontiguousarray(x, dtype=float)
    except (TypeError, ValueError):
        return None


def describe(x: object) -> str:
    """Short description of a bad value for an error message.

    Args:
        x: The value that was rejected.

    Returns:
        Its scalar value, its entries and shape when small, its shape, or its ``repr``.
    """
    arr = to_float(x)
    if arr is not None:
        if arr.ndim == 0:
            return f"the scalar {float(arr)!r}"
        if arr.size <= 6:
            return f"{arr.tolist()} (shape {arr.shape})"
        return f"an array of shape {arr.shape}"
    return repr(x)


def frozen(array: ArrayLike) -> FloatArray:
    """A read-only float64 copy.

    Args:
        array: The values.

    Returns:
        A new array whose ``writeable`` flag is off.
    """
    out = np.array(array, dtype=float)
    out.setflags(write=False)
    return out


def as_states(label: str, x: ArrayLike, n: int, robot_name: str) -> tuple[FloatArray, bool]:
    """A single state ``(n,)`` or a batch ``(B, n)``, C-contiguous float64.

    Args:
        label: Argument name for the error message, e.g. ``"q"``.
        x: The argument.
        n: Number of joints of the robot.
        robot_name: Robot name for the error message.

    Returns:
        The array and True for a single state, False for a batch.

    Raises:
        InputError: Any other shape, or not numeric.
    """
    arr = to_float(x)
    if arr is not None:
        if arr.ndim == 1 and arr.shape[0] == n:
            return arr, True
        if arr.ndim == 2 and arr.shape[1] == n and arr.shape[0] > 0:
            return arr, False
    raise InputError(
        f"{label}: expected shape ({n},) or (B, {n}) for the {n}-joint "
        f"robot {robot_name!r}, got {describe(x)}"
    )


def as_like(label: str, x: ArrayLike, shape: tuple[int, ...]) -> FloatArray:
    """An array of exactly ``shape``, C-contiguous float64.

    Args:
        label: Argument name for the error message.
        x: The argument.
        shape: The required shape (that of the first state argument).

    Returns:
        The array.

    Raises:
        InputError: Another shape, or not numeric.
    """
    arr = to_float(x)
    if arr is None or arr.shape != shape:
        raise InputError(f"{label}: expected shape {shape}, got {describe(x)}")
    return arr
