"""Small rigid-transform helpers of the scene: homogeneous matrices, unit vectors, frames."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from impactpb.errors import InputError

FloatArray = npt.NDArray[np.float64]


def homogeneous(
    rotation: npt.ArrayLike | None = None, translation: npt.ArrayLike | None = None
) -> FloatArray:
    """The (4, 4) homogeneous transform of a rotation (3, 3) and a translation (3,) [m].

    A missing rotation is the identity, a missing translation zero.
    """
    out = np.eye(4)
    if rotation is not None:
        out[:3, :3] = np.asarray(rotation, dtype=float)
    if translation is not None:
        out[:3, 3] = np.asarray(translation, dtype=float)
    return out


def unit(v: npt.ArrayLike, what: str) -> FloatArray:
    """``v`` (3 finite numbers) normalised to length 1.

    Raises:
        InputError: If ``v`` is not 3 finite numbers or is zero (``what`` names it).
    """
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(f"{what}: expected 3 finite numbers, got {np.asarray(v).tolist()}")
    norm = float(np.linalg.norm(a))
    if norm < 1e-12:
        raise InputError(f"{what}: zero vector")
    return np.asarray(a / norm)


def frame_with_axis(axis: FloatArray, column: int, hint: FloatArray | None = None) -> FloatArray:
    """A rotation matrix whose column ``column`` is the unit vector ``axis``.

    The other columns are chosen so that, when ``hint`` is given and not parallel to
    ``axis``, the next column (cyclically) is the component of ``hint`` orthogonal to
    ``axis``.
    """
    a = unit(axis, "axis")
    candidates = [] if hint is None else [np.asarray(hint, dtype=float)]
    candidates += [np.eye(3)[i] for i in np.argsort(np.abs(a))]
    for cand in candidates:
        b = cand - a * float(a @ cand)
        if np.linalg.norm(b) > 1e-6:
            b = b / np.linalg.norm(b)
            break
    c = np.cross(a, b)
    cols = np.empty((3, 3))
    cols[:, column] = a
    cols[:, (column + 1) % 3] = b
    cols[:, (column + 2) % 3] = c
    return cols
