"""The joint-space surface ``S = {q : f(x(q)) = 0}`` of the conditions (11) and (13).

The signed distance of the tip ``f(x(q))``, its gradient ``∇_q f = J(q)ᵀ n`` and the
projection of configurations onto ``S``. These use the robot model (forward kinematics
and the tip Jacobian) and are meant for design time and analysis only; the controllers
never call them.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from impactpb.reference.protocol import FloatArray

__all__ = ["distance_and_gradient", "project_onto_surface", "tip_distance"]


def distance_and_gradient(robot: Any, surface: Any, q: FloatArray) -> tuple[FloatArray,
                                                                             FloatArray]:
    """Signed distance ``f(x(q))`` and its joint-space gradient ``Jᵀ n``.

    For an exact signed-distance surface ``|∇f| = 1`` and ``∇_q f = J(q)ᵀ n(x(q))``
    (``Jn`` of the impact map, transposed).

    Args:
        robot: The robot (``tip_position``, ``tip_jacobian``).
        surface: The surface (``distance_and_normal``).
        q: Configurations ``(M, n)`` [rad].

    Returns:
        ``f`` ``(M,)`` [m] and ``∇_q f`` ``(M, n)`` [m/rad].
    """
    x = np.asarray(robot.tip_position(q), dtype=np.float64)
    jac = np.asarray(robot.tip_jacobian(q), dtype=np.float64)
    f, nrm = surface.distance_and_normal(x)
    g = np.einsum("mi,min->mn", nrm, jac)
    return np.asarray(f, dtype=np.float64), g


def tip_distance(robot: Any, surface: Any, q: FloatArray) -> FloatArray:
    """Signed distance ``f(x(q))`` [m] of the tip at configurations ``q`` ``(M, n)`` [rad]."""
    x = np.asarray(robot.tip_position(q), dtype=np.float64)
    return np.asarray(surface.distance(x), dtype=np.float64)


def project_onto_surface(
    robot: Any,
    surface: Any,
    q: FloatArray,
    tol: float = 1e-12,
    max_iter: int = 50,
    max_step: float = 0.5,
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Project configurations onto the joint-space surface ``{q : f(x(q)) = 0}``.

    Gauss–Newton along the gradient: ``q ← q − f ∇f / ‖∇f‖²`` (the least-norm step to
    the linearised surface), with steps limited to ``max_step`` [rad]. It lands near the
    closest point of the surface (exactly on it, not exactly the closest point).

    Args:
        robot: The robot.
        surface: The surface.
        q: Configurations ``(M, n)`` [rad].
        tol: Convergence threshold on ``|f|`` [m].
        max_iter: Maximum number of iterations.
        max_step: Largest step norm [rad].

    Returns:
        The projected configurations ``(M, n)`` and a mask of those that converged.
    """
    out = np.array(q, dtype=np.float64, ndmin=2, copy=True)
    f = tip_distance(robot, surface, out)
    for _ in range(max_iter):
        active = np.flatnonzero(~(np.abs(f) <= tol) & np.isfinite(f))
        if active.size == 0:
            break
        fa, ga = distance_and_gradient(robot, surface, out[active])
        gn2 = np.einsum("mn,mn->m", ga, ga)
        ok = gn2 > 1e-24
        step = np.zeros_like(ga)
        step[ok] = (fa[ok] / gn2[ok])[:, None] * ga[ok]
        norm = np.linalg.norm(step, axis=1)
        big = norm > max_step
        step[big] *= (max_step / norm[big])[:, None]
        out[active] -= step
        f[active] = tip_distance(robot, surface, out[active])
    return out, np.abs(f) <= tol
