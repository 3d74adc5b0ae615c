"""A surface from a user function ``f(x)``, with an analytic or finite-difference gradient."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from impactpb.errors import SurfaceError
from impactpb.surfaces.base import FloatArray, SurfaceBase
from impactpb.surfaces.rowwise import normalize_rows
from impactpb.surfaces.validation import check_points, check_positive

__all__ = ["FromFunction"]


def _format_vec(v: FloatArray) -> str:
    return "(" + ", ".join(f"{c:.6g}" for c in np.ravel(v)) + ")"


class FromFunction(SurfaceBase):
    """Surface from a user function ``f(x)`` with an optional gradient.

    Args:
        f: Signed distance (or any function with the same sign convention) [m]. It must
            accept points of shape (..., 3) [m] and return shape (...) (NumPy broadcasting);
            set ``vectorized=False`` if it only takes one point (3,) and returns a float.
        grad: Gradient ∇f with the same calling convention returning (..., 3), or None for
            central differences with ``step``. It is normalised; it need not be unit.
        step: Central-difference step [m] of the gradient (used when ``grad`` is None).
        rate_step: Central-difference step [m] of ``normal_rate`` (directional derivative of
            the normal along ``ẋ``). The default 1e-4 balances truncation against the noise of
            a finite-difference gradient.
        vectorized: Whether ``f`` and ``grad`` accept arrays of points.

    Not an exact SDF in general: ``nᵀ ẋ`` equals ``ḟ`` only where ``|∇f| = 1``. The config
    form (``describe``) names the function but :func:`make_surface` cannot rebuild it.

    Raises:
        SurfaceError: Non-callable ``f``/``grad``, bad steps, a function returning the wrong
            shape, or a vanishing gradient where the normal is asked for.
    """

    __slots__ = ("_f", "_grad", "_step", "_rate_step", "_vectorized")
    _f: Callable[[FloatArray], Any]
    _grad: Callable[[FloatArray], Any] | None
    _step: float
    _rate_step: float
    _vectorized: bool
    type_name = "function"
    exact_sdf = False

    def __init__(
        self,
        f: Callable[[FloatArray], Any],
        grad: Callable[[FloatArray], Any] | None = None,
        step: float = 1e-6,
        rate_step: float = 1e-4,
        vectorized: bool = True,
    ) -> None:
        if not callable(f):
            raise SurfaceError(f"FromFunction.f: expected a callable, got {type(f).__name__}")
        if grad is not None and not callable(grad):
            raise SurfaceError(
                f"FromFunction.grad: expected a callable or None, got {type(grad).__name__}"
            )
        self._set("_f", f)
        self._set("_grad", grad)
        self._set("_step", check_positive(step, "FromFunction.step"))
        self._set("_rate_step", check_positive(rate_step, "FromFunction.rate_step"))
        self._set("_vectorized", bool(vectorized))

    def _call(self, fn: Callable[[FloatArray], Any], p: FloatArray, tail: tuple[int, ...]) -> Any:
        if self._vectorized:
            out = np.asarray(fn(p), dtype=np.float64)
        else:
            flat = p.reshape(-1, 3)
            out = np.array([np.asarray(fn(pt), dtype=np.float64) for pt in flat])
            out = out.reshape(p.shape[:-1] + tail)
        expected = p.shape[:-1] + tail
        if out.shape != expected:
            raise SurfaceError(
                f"FromFunction: {getattr(fn, '__name__', 'function')} returned shape "
                f"{out.shape} for points of shape {p.shape}, expected {expected}"
            )
        return out

    def _gradient(self, p: FloatArray) -> FloatArray:
        if self._grad is not None:
            return self._call(self._grad, p, (3,))
        h = self._step
        offsets = np.concatenate([np.eye(3), -np.eye(3)]) * h  # (6, 3)
        fs = self._call(self._f, p[..., None, :] + offsets, ())  # (..., 6)
        return (fs[..., :3] - fs[..., 3:]) / (2.0 * h)

    def _unit(self, g: FloatArray, p: FloatArray) -> FloatArray:
        norm = np.linalg.norm(g, axis=-1)
        if not np.all(norm > 0.0):
            bad = p[norm <= 0.0][0] if p.ndim > 1 else p
            raise SurfaceError(
                f"FromFunction: the gradient vanishes at x = {_format_vec(bad)} m; "
                "the normal is undefined there"
            )
        return g / norm[..., None]

    def distance(self, x: npt.ArrayLike) -> FloatArray:
        """f(x) [m] of points (..., 3) [m]."""
        p = check_points(x)
        return self._call(self._f, p, ())

    def distance_and_normal(self, x: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """f(x) (...) [m] and ∇f/|∇f| (..., 3) of points (..., 3) [m]."""
        p = check_points(x)
        return self._call(self._f, p, ()), self._unit(self._gradient(p), p)

    def normal(self, x: npt.ArrayLike) -> FloatArray:
        """∇f/|∇f| (..., 3) of points (..., 3) [m]."""
        p = check_points(x)
        return self._unit(self._gradient(p), p)

    def normal_rate(self, x: npt.ArrayLike, xdot: npt.ArrayLike) -> FloatArray:
        """ṅ (..., 3) [1/s] by central differences of the normal along ``xdot`` [m/s]."""
        p = check_points(x)
        v = check_points(xdot, "xdot")
        p, v = np.broadcast_arrays(p, v)
        speed = np.linalg.norm(v, axis=-1)
        u = normalize_rows(v, speed, np.zeros(3))
        eps = self._rate_step
        both = np.stack([p + eps * u, p - eps * u])  # (2, ..., 3)
        n = self._unit(self._gradient(both), both)
        return (n[0] - n[1]) * (speed / (2.0 * eps))[..., None]

    def describe(self) -> dict[str, Any]:
        """``{"type": "function", "function": name, "gradient": name | None, ...}``."""
        return {
            "type": "function",
            "function": getattr(self._f, "__qualname__", repr(self._f)),
            "gradient": None
            if self._grad is None
            else getattr(self._grad, "__qualname__", repr(self._grad)),
            "step": self._step,
            "rate_step": self._rate_step,
            "vectorized": self._vectorized,
        }

    def _ctor_args(self) -> tuple[Any, ...]:
        return (self._f, self._grad, self._step, self._rate_step, self._vectorized)

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        assert isinstance(other, FromFunction)
        return self._ctor_args() == other._ctor_args()

    def __hash__(self) -> int:
        return hash(self._ctor_args())
