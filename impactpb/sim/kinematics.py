"""Signed distance of the tip and its rate, ``f(x(q))`` and ``ḟ = n(x)ᵀ ẋ`` (eq. (4)).

The one place the simulator evaluates the surface at the tip: the kernel writes the tip
position ``x`` and velocity ``ẋ = J(q) q̇`` (LOCAL_WORLD_ALIGNED) of every robot after each
step, and :class:`TipGap` turns them into ``(f, ḟ)`` with the surface's vectorised
:meth:`~impactpb.surfaces.Surface.distance_and_normal`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from impactpb.sim.kernel import RobotKernel
from impactpb.surfaces import Surface

__all__ = ["TipGap"]

FloatArray = NDArray[np.float64]


class TipGap:
    """``(f, ḟ)`` of the tips of up to ``batch_size`` robots.

    Args:
        kernel: The robot's kernel (tip kinematics).
        surface: The surface.
        batch_size: Largest number of robots of one call.
    """

    def __init__(self, kernel: RobotKernel, surface: Surface, batch_size: int) -> None:
        self.kernel = kernel
        self.surface = surface
        self._tip = np.zeros((batch_size, 6))

    def from_tips(self, tip: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Signed distances (B,) [m] and rates (B,) [m/s] of tips ``[x | ẋ]`` (B, 6)."""
        dist, nrm = self.surface.distance_and_normal(tip[:, :3])
        fd = np.einsum("bi,bi->b", np.asarray(nrm, dtype=np.float64), tip[:, 3:])
        return np.array(dist, dtype=np.float64), fd

    def __call__(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Signed distances (B,) [m] and rates (B,) [m/s] at states ``q, v`` (B, n)."""
        tip = self._tip[: q.shape[0]]
        self.kernel.tip(q, v, tip)
        return self.from_tips(tip)

    def one(self, q: FloatArray, v: FloatArray) -> tuple[float, float]:
        """``(f [m], ḟ [m/s])`` of one robot at ``q`` (n,) [rad], ``v`` (n,) [rad/s]."""
        f, fd = self(np.ascontiguousarray(q)[None, :], np.ascontiguousarray(v)[None, :])
        return float(f[0]), float(fd[0])
