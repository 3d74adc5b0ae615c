"""The motion of a run as the scene shows it: checked arrays, animation frames, tracks.

Pinocchio's ``MeshcatVisualizer`` has no animation of its own: the frames are sampled here
at ``fps`` frames per second of simulated time, with the joint positions linearly
interpolated between samples (``q`` is continuous across impacts; only ``q̇`` jumps).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from impactpb.errors import InputError

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "fill_gaps",
    "finite_rows",
    "poses_to_tracks",
    "sample_motion",
    "stack_points",
    "validate_motion",
]


def validate_motion(t: npt.ArrayLike, q: npt.ArrayLike, nq: int, name: str = "q",
                    allow_nan: bool = False) -> tuple[FloatArray, FloatArray]:
    """Check ``t (N,)`` and ``q (N, nq)`` or ``(B, N, nq)``; raise InputError otherwise.

    Args:
        t: Sample times [s], finite and non-decreasing.
        q: Joint positions [rad].
        nq: Number of joints.
        name: Name of ``q`` in error messages.
        allow_nan: Accept NaN rows (a trajectory marks the rows of a robot after its failure,
            or the desired motion of a passive run, with NaN); infinities are never accepted.

    Returns:
        ``(t, q)`` as float arrays.
    """
    ts = np.asarray(t, dtype=float)
    qs = np.asarray(q, dtype=float)
    if ts.ndim != 1 or ts.size < 1:
        raise InputError(f"t: expected a 1-D array of sample times, got shape {ts.shape}")
    if not np.all(np.isfinite(ts)) or np.any(np.diff(ts) < 0):
        raise InputError("t: sample times must be finite and non-decreasing")
    if qs.ndim not in (2, 3) or qs.shape[-2] != ts.size or qs.shape[-1] != nq:
        raise InputError(
            f"{name}: expected shape ({ts.size}, {nq}) or (B, {ts.size}, {nq}) for "
            f"{ts.size} samples of a {nq}-joint robot, got {qs.shape}"
        )
    bad = ~np.isfinite(qs)
    if np.any(bad) and not (allow_nan and not np.any(np.isinf(qs))):
        raise InputError(f"{name}: contains NaN or infinite values")
    return ts, qs


def sample_motion(t: npt.ArrayLike, q: npt.ArrayLike, fps: float) -> tuple[FloatArray, FloatArray]:
    """Joint positions at frame times ``t0 + k / fps`` by linear interpolation.

    Args:
        t: Sample times (N,) [s], non-decreasing.
        q: Joint positions (N, n) [rad] or a batch (B, N, n).
        fps: Frames per second of simulated time [1/s].

    Returns:
        ``(t_frames (F,), q_frames (F, n) or (B, F, n))`` with ``F = floor(duration * fps) + 1``.
    """
    ts = np.asarray(t, dtype=float)
    qs = np.asarray(q, dtype=float)
    n_frames = int(math.floor((ts[-1] - ts[0]) * fps + 1e-9)) + 1
    t_frames = ts[0] + np.arange(n_frames) / fps
    flat = qs.reshape(-1, ts.size, qs.shape[-1])
    out = np.empty((flat.shape[0], n_frames, qs.shape[-1]))
    for b in range(flat.shape[0]):
        for j in range(qs.shape[-1]):
            out[b, :, j] = np.interp(t_frames, ts, flat[b, :, j])
    return t_frames, (out[0] if qs.ndim == 2 else out)


def fill_gaps(q: FloatArray) -> FloatArray:
    """Rows with NaN replaced by the previous finite row (the first finite one at the start).

    Args:
        q: (N, n) joint positions with NaN rows.

    Returns:
        (N, n) finite copy.

    Raises:
        InputError: If no row is finite.
    """
    ok = np.all(np.isfinite(q), axis=1)
    if np.all(ok):
        return q
    if not np.any(ok):
        raise InputError("q: no finite joint positions to show")
    idx = np.where(ok, np.arange(len(q)), 0)
    np.maximum.accumulate(idx, out=idx)
    idx[: int(np.argmax(ok))] = int(np.argmax(ok))
    return np.asarray(q[idx])


def finite_rows(x: FloatArray) -> FloatArray:
    """Rows of a 2-D array without NaN (the padding of per-robot impact arrays)."""
    return x[np.all(np.isfinite(x), axis=-1)] if x.size else x


def stack_points(parts: Sequence[FloatArray]) -> FloatArray:
    """Concatenate point arrays (P_i, 3)."""
    parts = [p for p in parts if p.size]
    return np.concatenate(parts, axis=0) if parts else np.zeros((0, 3))


def poses_to_tracks(placements: FloatArray) -> tuple[list[list[float]], list[list[float]]]:
    """Positions and three.js quaternions ``[x, y, z, w]`` of (F, 4, 4) placements.

    Consecutive quaternions are kept on the same hemisphere so interpolation is smooth.
    """
    positions: list[list[float]] = []
    quats: list[list[float]] = []
    prev: FloatArray | None = None
    for m in placements:
        qv = np.asarray(pin.Quaternion(np.ascontiguousarray(m[:3, :3])).coeffs(), dtype=float)
        if prev is not None and float(qv @ prev) < 0:
            qv = -qv
        prev = qv
        positions.append([float(x) for x in m[:3, 3]])
        quats.append([float(x) for x in qv])
    return positions, quats
