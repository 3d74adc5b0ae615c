"""Inverse kinematics of the tip position: damped least squares (Levenberg–Marquardt).

Solves x(q) = x* for the tip position x(q) of an arm from an initial guess:

1. *initial guess*: the seed, clipped to the joint limits when they are respected;
2. *damped least-squares iteration*: ``Δq = Jᵀ (J Jᵀ + λ I)⁻¹ (x* − x(q))``, with λ starting
   at ``damping``, raised ×10 whenever a step does not reduce the error and lowered ×10
   (never below ``damping``) after a successful one; every iterate is clipped to the limits
   when they are respected; the iteration stops when ‖x(q) − x*‖ ≤ tol, after ``max_iter``
   steps, or when λ exceeds 10¹² (no step reduces the error: a local minimum);
3. *convergence check*: an unconverged answer, or one whose smallest Jacobian singular value
   is below ``singular_tol``, raises :class:`~impactpb.errors.KinematicsError` with a hint
   (near a singularity, joints at their limits, outside the workspace, or more iterations).

For a redundant arm the answer is the solution reached from the seed, not a particular
optimum. The solver needs only the arm's tip map (:class:`TipChain`), not the robot.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from impactpb.errors import InputError, KinematicsError
from impactpb.robot.inputs import FloatArray, describe, to_float

_MAX_LAMBDA = 1e12
"""λ above which no step reduces the error: the iteration has stalled [m²]."""


@dataclass(frozen=True)
class TipChain:
    """What the solver needs of an arm: its tip map of one configuration and its limits.

    Attributes:
        position: x(q): configuration (n,) [rad] → tip position (3,) [m].
        jacobian: J(q) = ∂x/∂q: configuration (n,) [rad] → (3, n) [m/rad].
        lower: Lower joint limits (n,) [rad] (−inf when unlimited).
        upper: Upper joint limits (n,) [rad] (+inf when unlimited).
        joint_names: Joint names in q order, for the error messages.
    """

    position: Callable[[FloatArray], FloatArray]
    jacobian: Callable[[FloatArray], FloatArray]
    lower: FloatArray
    upper: FloatArray
    joint_names: tuple[str, ...]


@dataclass(frozen=True)
class _Iterate:
    """Where the damped least-squares iteration stopped."""

    q: FloatArray
    error: float  # ‖x(q) − x*‖ [m]
    iterations: int
    stalled: bool  # λ exceeded _MAX_LAMBDA: no step reduces the error


def solve_inverse_kinematics(
    chain: TipChain,
    target: ArrayLike,
    q_seed: ArrayLike,
    *,
    tol: float,
    max_iter: int,
    damping: float,
    respect_limits: bool,
    singular_tol: float,
) -> FloatArray:
    """Joint configuration that puts the tip at ``target`` (see the module docstring).

    Args:
        chain: The arm's tip map and limits.
        target: Desired tip position in the world frame (3,) [m].
        q_seed: Initial guess (n,) [rad].
        tol: Convergence threshold on ‖x(q) − target‖ [m], > 0.
        max_iter: Maximum number of accepted or rejected steps, >= 1.
        damping: Initial (and smallest) regularisation λ added to J Jᵀ [m²], >= 0.
        respect_limits: Keep the seed and every iterate inside the joint limits.
        singular_tol: Smallest accepted singular value of J at the solution [m/rad], >= 0.

    Returns:
        q (n,) [rad] with ‖x(q) − target‖ ≤ tol.

    Raises:
        InputError: Bad arguments (shape, non-finite, non-positive tolerances).
        KinematicsError: No convergence, or convergence onto a singular configuration.
    """
    x_star, seed = _checked_arguments(
        len(chain.joint_names), target, q_seed, tol, max_iter, damping, singular_tol
    )
    q0 = _clip(chain, seed.copy(), respect_limits)
    result = _damped_least_squares(chain, x_star, q0, tol, max_iter, damping, respect_limits)
    _check_convergence(chain, x_star, result, tol, singular_tol, respect_limits)
    return result.q


def _checked_arguments(
    n: int,
    target: ArrayLike,
    q_seed: ArrayLike,
    tol: float,
    max_iter: int,
    damping: float,
    singular_tol: float,
) -> tuple[FloatArray, FloatArray]:
    """The target (3,) and the seed (n,) as arrays, once every argument is checked."""
    x_star = to_float(target)
    if x_star is None or x_star.shape != (3,) or not np.all(np.isfinite(x_star)):
        raise InputError(f"target: expected 3 finite values [m], got {describe(target)}")
    q = to_float(q_seed)
    if q is None or q.shape != (n,) or not np.all(np.isfinite(q)):
        raise InputError(f"q_seed: expected {n} finite values [rad], got {describe(q_seed)}")
    for label, value in (("tol", tol), ("damping", damping), ("singular_tol", singular_tol)):
        if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise InputError(f"{label}: expected a finite number >= 0, got {value!r}")
    if tol <= 0:
        raise InputError(f"tol: expected a number > 0, got {tol!r}")
    if not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise InputError(f"max_iter: expected a positive integer, got {max_iter!r}")
    return x_star, q


def _clip(chain: TipChain, q: FloatArray, respect_limits: bool) -> FloatArray:
    """``q`` clipped to the joint limits, or ``q`` itself when they are not respected."""
    return np.clip(q, chain.lower, chain.upper) if respect_limits else q


def _damped_least_squares(
    chain: TipChain,
    x_star: FloatArray,
    q0: FloatArray,
    tol: float,
    max_iter: int,
    damping: float,
    respect_limits: bool,
) -> _Iterate:
    """Levenberg–Marquardt steps from ``q0`` until converged, out of steps or stalled."""
    q = q0
    err_vec = x_star - chain.position(q)
    err = float(np.linalg.norm(err_vec))
    lam = max(float(damping), 1e-300)
    iterations = 0
    while err > tol and iterations < max_iter:
        iterations += 1
        q_new = _clip(chain, q + _step(chain.jacobian(q), err_vec, lam), respect_limits)
        new_vec = x_star - chain.position(q_new)
        new_err = float(np.linalg.norm(new_vec))
        if new_err < err:
            q, err_vec, err = q_new, new_vec, new_err
            lam = max(lam / 10.0, float(damping))
        else:
            lam *= 10.0
            if lam > _MAX_LAMBDA:  # no step reduces the error: a local minimum of ‖x − x*‖
                return _Iterate(q, err, iterations, stalled=True)
    return _Iterate(q, err, iterations, stalled=False)


def _step(jac: FloatArray, err_vec: FloatArray, lam: float) -> FloatArray:
    """The damped least-squares step Jᵀ (J Jᵀ + λ I)⁻¹ e [rad]."""
    return jac.T @ np.linalg.solve(jac @ jac.T + lam * np.eye(3), err_vec)


def _check_convergence(
    chain: TipChain,
    x_star: FloatArray,
    result: _Iterate,
    tol: float,
    singular_tol: float,
    respect_limits: bool,
) -> None:
    """Raise KinematicsError unless the iteration converged onto a regular configuration."""
    q, err = result.q, result.error
    sigma = float(np.linalg.svd(chain.jacobian(q), compute_uv=False)[-1])
    if err > tol:
        raise KinematicsError(
            f"inverse kinematics did not converge to target {x_star.tolist()} m: residual "
            f"{err:.3e} m after {result.iterations} iterations, smallest singular value of J "
            f"{sigma:.3e} m/rad ({_failure_hint(chain, result, sigma, respect_limits)})",
            target=x_star,
            q=q,
            residual=err,
            min_singular_value=sigma,
            iterations=result.iterations,
        )
    if sigma < singular_tol:
        raise KinematicsError(
            f"inverse kinematics converged onto a singular configuration for target "
            f"{x_star.tolist()} m: smallest singular value of J {sigma:.3e} m/rad "
            f"< singular_tol = {singular_tol:.1e}",
            target=x_star,
            q=q,
            residual=err,
            min_singular_value=sigma,
            iterations=result.iterations,
        )


def _failure_hint(chain: TipChain, result: _Iterate, sigma: float, respect_limits: bool) -> str:
    """The likely reason the iteration did not converge, for the error message."""
    at_limits = [
        name
        for name, qi, lo, hi in zip(chain.joint_names, result.q, chain.lower, chain.upper)
        if respect_limits and (qi <= lo or qi >= hi)
    ]
    if sigma < 1e-3:
        return "near a singularity: the target is probably out of reach"
    if at_limits:
        return f"joints at their limits: {', '.join(at_limits)}"
    if result.stalled:
        return "no step reduces the distance: the target is outside the workspace"
    return "increase max_iter or try another q_seed"
