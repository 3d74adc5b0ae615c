"""The robustness (Q-) filter and the fractional shift of the learning memory.

Two operations on a learned feedforward stored over a phase grid of spacing ``dt``
(:class:`~impactpb.control.cycle_memory.CycleMemory`), both applied when a cycle is committed:

* :class:`GaussianQFilter`: a zero-phase low-pass over the phase grid, the Q-filter of
  iterative learning control, ``u_{i+1} = Q[u_i + L e_i]``. The kernel is a sampled
  Gaussian, symmetric (so its phase is exactly zero: a feature of the feedforward is not
  moved in phase, however often it is filtered) and positive (no overshoot or ringing
  next to the sharp post-impact part of the feedforward). Its gain at frequency ``f`` [Hz]
  is ``Q(f) = exp(−2π²σ²f²)`` with ``σ = √(ln 2) / (2π f_c)`` [s], so ``Q(f_c) = 1/√2``
  (−3 dB at the cutoff ``f_c``), ``Q(2 f_c) = 1/4`` and at the Nyquist frequency
  ``1/(2 dt)`` the alternating tick-to-tick component is removed to round-off once
  ``f_c`` is below about a quarter of the Nyquist frequency. The kernel is truncated at
  ``±8σ`` and normalised to a DC gain of exactly 1. Both ends of the filtered stretch
  (right after an impact, and the tick held across the next one) are padded by even,
  half-sample reflection (``x(−1−k) = x(k)``, ``x(L+k) = x(L−1−k)``): every output point
  is then a weighted mean of the input with weights ``≥ 0`` summing to 1, the filter's
  matrix is symmetric, and its norm is 1 (``max |Qx| ≤ max |x|``, ``‖Qx‖ ≤ ‖x‖``, the
  sum of ``x`` kept). An end point is smoothed with its neighbours like every interior
  point (a point the filter passed unchanged would integrate whatever error the filter
  keeps its neighbours from removing). Odd reflection at the start
  (``x(−k) = 2x(0) − x(k)``, ``scipy.signal.filtfilt``'s default, which keeps a straight
  line there) has negative weights and a norm of about 4 at 20 Hz on a 5 kHz grid: a pulse
  of the feedforward in the first milliseconds of the cycle, which a soft contact lasting
  that long makes the learning add at every cycle, comes out with its value kept and its
  area spread over the next ``~3σ``, tripled (2 ms, 20 Hz); repeated at every commit, it
  grows without bound (README, "The same controller on MuJoCo's soft contact").
* :func:`shift_rows`: ``y[k] = x(k + d)`` by linear interpolation (a fractional shift of
  ``d`` grid steps, ``|d| ≤ 1``), which re-references the memory to the phases at which
  the next cycle's ticks will read it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from impactpb.errors import ConfigError

FloatArray = NDArray[np.float64]

#: Half-width of the truncated Gaussian kernel, in standard deviations.
KERNEL_HALF_WIDTH_SIGMAS = 8.0


class GaussianQFilter:
    """Zero-phase Gaussian low-pass over a phase grid (see the module docstring).

    Attributes:
        cutoff: −3 dB frequency ``f_c`` [Hz].
        dt: Grid spacing [s].
        sigma: Standard deviation of the kernel [grid steps].
        kernel: The normalised weights ``(2h + 1,)`` (read-only).
    """

    def __init__(self, cutoff: float, dt: float, *, field: str = "controller.filter_cutoff"):
        """Build the kernel for a cutoff ``cutoff`` [Hz] on a grid of spacing ``dt`` [s].

        Raises:
            ConfigError: If ``cutoff`` or ``dt`` is not a positive finite number.
        """
        if not (math.isfinite(cutoff) and cutoff > 0.0):
            raise ConfigError(field, f"expected a positive cutoff [Hz], got {cutoff!r}")
        if not (math.isfinite(dt) and dt > 0.0):
            raise ConfigError(field, f"expected a positive grid spacing [s], got {dt!r}")
        self.cutoff = float(cutoff)
        self.dt = float(dt)
        self.sigma = math.sqrt(math.log(2.0)) / (2.0 * math.pi * self.cutoff * self.dt)
        half = max(1, math.ceil(KERNEL_HALF_WIDTH_SIGMAS * self.sigma))
        k = np.arange(-half, half + 1, dtype=np.float64)
        w = np.exp(-0.5 * (k / self.sigma) ** 2)
        w /= w.sum()
        w.setflags(write=False)
        self.kernel = w

    @property
    def half_width(self) -> int:
        """``h``: the kernel spans ``2h + 1`` grid points."""
        return (self.kernel.size - 1) // 2

    def gain(self, f: float | FloatArray) -> FloatArray:
        """Gain of the sampled, truncated kernel at frequencies ``f`` [Hz] (real: zero phase)."""
        f_a = np.asarray(f, dtype=np.float64)
        k = np.arange(-self.half_width, self.half_width + 1, dtype=np.float64)
        phase = 2.0 * np.pi * np.multiply.outer(f_a, k) * self.dt
        return np.asarray(np.cos(phase) @ self.kernel)

    def apply(self, x: FloatArray) -> None:
        """Filter ``x`` ``(L, n)`` in place along axis 0 (the phase grid).

        Fewer than 3 points are left as they are.
        """
        length = x.shape[0]
        if length < 3:
            return
        h = self.half_width
        padded = np.pad(x, ((h, h), (0, 0)), mode="symmetric")
        for j in range(x.shape[1]):
            x[:, j] = np.convolve(padded[:, j], self.kernel, mode="valid")

    def __repr__(self) -> str:
        return f"GaussianQFilter(cutoff={self.cutoff:g} Hz, dt={self.dt:g} s)"


def shift_rows(x: FloatArray, d: float) -> None:
    """Shift ``x`` ``(K, n)`` in place by ``d`` grid steps: ``x[k] ← x(k + d)``.

    Linear interpolation between the two neighbouring points; indices beyond either end
    take the end value. ``d = 0`` leaves ``x`` untouched; an integer ``d`` is a plain
    index shift.

    Args:
        x: The rows to shift (modified in place, so buffers held elsewhere stay valid).
        d: The shift [grid steps], finite.
    """
    if d == 0.0:
        return
    size = x.shape[0]
    whole = math.floor(d)
    frac = d - whole
    k = np.arange(size) + whole
    idx = np.clip(k, 0, size - 1)
    if frac == 0.0:
        x[:] = x[idx]
        return
    idx1 = np.clip(k + 1, 0, size - 1)
    x[:] = (1.0 - frac) * x[idx] + frac * x[idx1]
