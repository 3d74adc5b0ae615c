"""Checks of the arrays the run figures take (trajectory layout, one robot).

Arrays follow the trajectory layout: ``t (N,)``, ``q (N, n)``, ``impact_t (K,)``; a batch
adds a leading robot axis and pads per-robot impact arrays with NaN.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.errors import InputError

FloatArray = npt.NDArray[np.float64]


def check_times(t: npt.ArrayLike) -> FloatArray:
    """Sample times (N,) [s]: at least 2, finite and non-decreasing.

    Raises:
        InputError: Otherwise.
    """
    ts = np.asarray(t, dtype=float)
    if ts.ndim != 1 or ts.size < 2:
        raise InputError(f"t: expected a 1-D array of at least 2 sample times [s], got {ts.shape}")
    if not np.all(np.isfinite(ts)) or np.any(np.diff(ts) < 0):
        raise InputError("t: sample times must be finite and non-decreasing")
    return ts


def check_series(x: npt.ArrayLike | None, n_samples: int, name: str, n: int | None = None
                 ) -> FloatArray:
    """A per-sample series as (N, n) (a 1-D array is one column).

    Args:
        x: The series, (N,) or (N, n).
        n_samples: Number of samples N.
        name: Name of ``x`` in error messages.
        n: Required number of columns, or None for any.

    Raises:
        InputError: If ``x`` is None or has the wrong shape.
    """
    if x is None:
        raise InputError(f"{name}: required")
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] != n_samples or (n is not None and a.shape[1] != n):
        want = f"({n_samples}, {'n' if n is None else n})"
        raise InputError(f"{name}: expected shape {want}, got {np.asarray(x).shape}")
    return a


def joint_kinds(prismatic: Any, n: int) -> list[bool]:
    """Per joint, whether it is prismatic: ``prismatic`` (n flags) or None (all revolute).

    Raises:
        InputError: Not n flags.
    """
    if prismatic is None:
        return [False] * n
    kinds = [bool(p) for p in np.atleast_1d(np.asarray(prismatic, dtype=bool))]
    if len(kinds) != n:
        raise InputError(f"prismatic: expected {n} flags (one per joint), got {len(kinds)}")
    return kinds


def impact_times(impact_t: npt.ArrayLike | None) -> FloatArray:
    """The finite impact times (K,) [s] (none for None; NaN padding dropped)."""
    if impact_t is None:
        return np.zeros(0)
    a = np.asarray(impact_t, dtype=float).reshape(-1)
    return a[np.isfinite(a)]


def lyapunov_values(lyapunov: Any) -> FloatArray | None:
    """V(t_si⁺) per impact (K,) [J] from an array or an object with ``v_post``, or None."""
    if lyapunov is None:
        return None
    values = getattr(lyapunov, "v_post", lyapunov)
    return np.asarray(values, dtype=float).reshape(-1)
