"""``c_wmax`` of eq. (13): the distance between the reference and the surface.

``‖q_r(Td) − q_f‖ ≤ c_wmax ‖q_r(t) − q_f‖`` for ``Td − Ts < t < Td + Ts`` and every
``q_f`` on the joint-space surface ``S = {q : f(x(q)) = 0}`` (Section II-E, Fig. 2).
:func:`distance_condition_constant` estimates the supremum of that ratio by a search
on ``S`` in the steps

1. project the window postures onto ``S`` (:func:`_project_window`),
2. candidates around each projection (:func:`_tangent_plane_optimum`,
   :func:`_random_tangent_offsets`), projected onto ``S`` (:func:`_best_candidates`),
3. a pattern search on ``S`` from the best one (:func:`_pattern_search`),
4. the result against the ``t → Td`` limit (:func:`impact_limit`) and 1
   (:func:`_supremum`).

Uses the robot model: design time and analysis only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impactpb.reference.condition_window import (
    ConditionConstant,
    condition_window,
    window_phases,
)
from impactpb.reference.protocol import FloatArray, Reference
from impactpb.reference.surface_kinematics import distance_and_gradient, project_onto_surface

__all__ = ["DEFAULT_CWMAX_SAMPLES", "DEFAULT_CWMAX_TIMES", "distance_condition_constant"]

#: Phases of the window in :func:`distance_condition_constant`.
DEFAULT_CWMAX_TIMES = 61
#: Random surface configurations per phase in :func:`distance_condition_constant`.
DEFAULT_CWMAX_SAMPLES = 16


@dataclass(frozen=True)
class _Projections:
    """The window postures ``q_r(t)`` ``(m, n)`` projected onto ``S``, one row a phase.

    Attributes:
        q_p: The projections ``(m, n)`` [rad].
        converged: Whether each projection reached ``S`` ``(m,)``.
        d: ``‖q_r(t) − q_p‖`` ``(m,)`` [rad].
        normal: Unit normals of ``S`` at ``q_p`` ``(m, n)``.
        offset: Tangential offset of ``q_p`` from ``q_r(Td)`` ``(m, n)`` [rad].
        p: Its length ``(m,)`` [rad].
    """

    q_p: FloatArray
    converged: NDArray[np.bool_]
    d: FloatArray
    normal: FloatArray
    offset: FloatArray
    p: FloatArray


def _tangent_bases(g: FloatArray) -> FloatArray:
    """Orthonormal bases ``(M, n−1, n)`` of the planes orthogonal to the rows of ``g``."""
    _, _, vt = np.linalg.svd(g[:, None, :])
    return vt[:, 1:, :]


def _ratio(q_a: FloatArray, q_t: FloatArray, q_f: FloatArray, rows: NDArray[np.intp]) -> FloatArray:
    """``‖q_a − q_f‖ / ‖q_t[rows] − q_f‖`` per row of ``q_f`` (``inf`` on ``q_r(t)``)."""
    num = np.linalg.norm(q_a - q_f, axis=-1)
    den = np.linalg.norm(q_t[rows] - q_f, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0.0, num / den, np.inf)


def impact_limit(robot: Any, surface: Any, q_a: FloatArray, v_a: FloatArray) -> float:
    """The ``t → Td`` limit ``‖q̇_r(Td)‖ / |ĝᵀ q̇_r(Td)|`` of the ratio of eq. (13).

    ``ĝ`` is the unit normal of ``S`` at ``q_a = q_r(Td)``: the sup over a tangent plane
    of the first-order motion. ``inf`` for a tangent ``q̇_r(Td)``.
    """
    _, g_a = distance_and_gradient(robot, surface, q_a[None, :])
    g_hat = g_a[0] / np.linalg.norm(g_a[0])
    vn = abs(float(g_hat @ v_a))
    return float(np.linalg.norm(v_a)) / vn if vn > 0.0 else math.inf


def _project_window(robot: Any, surface: Any, q_t: FloatArray, q_a: FloatArray) -> _Projections:
    """Step 1: ``q_p``, the Gauss–Newton projection of every ``q_r(t)`` onto ``S``."""
    q_p, ok = project_onto_surface(robot, surface, q_t)
    d = np.linalg.norm(q_t - q_p, axis=1)
    _, g_p = distance_and_gradient(robot, surface, q_p)
    g_p /= np.linalg.norm(g_p, axis=1, keepdims=True)
    off = q_p - q_a
    off_t = off - np.einsum("mn,mn->m", off, g_p)[:, None] * g_p
    return _Projections(q_p, ok, d, g_p, off_t, np.linalg.norm(off_t, axis=1))


def _tangent_plane_optimum(proj: _Projections) -> FloatArray:
    """Step 2a: the optimum of the tangent-plane model ``(m, n)`` [rad].

    For a plane through ``q_r(Td)`` the ratio peaks at the tangential offset ``d²/p``
    beyond ``q_p`` (capped at 2π).
    """
    d, p = proj.d, proj.p
    with np.errstate(divide="ignore", invalid="ignore"):
        shift = np.where(p > 0, np.minimum(d**2 / p, 2 * math.pi), 0.0)
        unit = np.where(p[:, None] > 0, proj.offset / p[:, None], 0.0)
    return proj.q_p + shift[:, None] * unit


def _random_tangent_offsets(
    proj: _Projections, samples: int, rng: np.random.Generator
) -> FloatArray:
    """Step 2b: ``q_p + r u`` ``(m, samples, n)``, ``u`` a random unit tangent of ``S``.

    ``r`` is log-uniform in ``[d/20, 20 max(d, p)]``.
    """
    q_p, d, p = proj.q_p, proj.d, proj.p
    m, n = q_p.shape
    basis = _tangent_bases(proj.normal)  # (m, n-1, n)
    xi = rng.normal(size=(m, samples, n - 1)) if n > 1 else np.zeros((m, samples, 0))
    xi /= np.maximum(np.linalg.norm(xi, axis=2, keepdims=True), 1e-300)
    r_lo = np.maximum(d / 20.0, 1e-12)
    r_hi = np.maximum(20.0 * np.maximum(d, p), 2.0 * r_lo)
    radius = np.exp(rng.uniform(np.log(r_lo)[:, None], np.log(r_hi)[:, None],
                                size=(m, samples)))
    dirs = np.einsum("msk,mkn->msn", xi, basis)
    out: FloatArray = q_p[:, None, :] + radius[..., None] * dirs
    return out


def _best_candidates(
    robot: Any, surface: Any, q_a: FloatArray, q_t: FloatArray, cand: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Step 2c: project the candidates ``(m, c, n)`` onto ``S``; the best of each phase.

    Returns:
        The best configurations ``(m, n)`` [rad] and their ratios ``(m,)`` (``−inf``
        where no projection converged).
    """
    m, c, n = cand.shape
    rows = np.repeat(np.arange(m), c)
    proj, conv = project_onto_surface(robot, surface, cand.reshape(-1, n))
    r = np.where(conv, _ratio(q_a, q_t, proj, rows), -np.inf).reshape(m, c)
    best_k = np.argmax(r, axis=1)
    return proj.reshape(m, c, n)[np.arange(m), best_k], r[np.arange(m), best_k]


def _pattern_search(
    robot: Any,
    surface: Any,
    q_a: FloatArray,
    q_t: FloatArray,
    best: tuple[FloatArray, FloatArray],
    h: FloatArray,
    rounds: int,
) -> tuple[FloatArray, FloatArray, int]:
    """Step 3: pattern search on ``S`` from the best candidate of every phase.

    Each round tries steps ``±h`` along a tangent basis, projected onto ``S``; a
    phase's ``h`` is halved when no step improves its ratio.

    Args:
        robot: The robot.
        surface: The surface.
        q_a: ``q_r(Td)`` ``(n,)`` [rad].
        q_t: The window postures ``(m, n)`` [rad].
        best: The start configurations ``(m, n)`` [rad] and their ratios ``(m,)``.
        h: Initial step per phase ``(m,)`` [rad].
        rounds: Number of rounds.

    Returns:
        The best configurations, their ratios and the number of ratio evaluations.
    """
    best_q, best_r = best
    m, n = best_q.shape
    all_rows = np.arange(m)
    evaluations = 0
    for _ in range(rounds):
        _, g_b = distance_and_gradient(robot, surface, best_q)
        basis = _tangent_bases(g_b)  # (m, n-1, n)
        steps = np.concatenate([basis, -basis], axis=1) * h[:, None, None]
        trial = (best_q[:, None, :] + steps).reshape(-1, n)
        k = steps.shape[1]
        t_rows = np.repeat(all_rows, k)
        proj_t, conv_t = project_onto_surface(robot, surface, trial)
        r_t = np.where(conv_t, _ratio(q_a, q_t, proj_t, t_rows), -np.inf).reshape(m, k)
        evaluations += m * k
        j = np.argmax(r_t, axis=1)
        gain = r_t[all_rows, j] > best_r
        best_q = np.where(gain[:, None], proj_t.reshape(m, k, n)[all_rows, j], best_q)
        best_r = np.where(gain, r_t[all_rows, j], best_r)
        h = np.where(gain, h, 0.5 * h)
    return best_q, best_r, evaluations


def _supremum(
    best_q: FloatArray, best_r: FloatArray, t: FloatArray, td: float, limit: float,
    evaluations: int,
) -> ConditionConstant:
    """Step 4: the largest ratio of all phases, against the ``t → Td`` limit and 1.

    1 is the limit for ``q_f`` far away on ``S`` (``S`` is unbounded: revolute joints are
    periodic).
    """
    i = int(np.argmax(best_r))
    value, phase, q_f = float(best_r[i]), float(t[i]), best_q[i].copy()
    if limit >= value:
        return ConditionConstant(max(limit, 1.0), td, None, evaluations)
    if value < 1.0:
        return ConditionConstant(1.0, phase, None, evaluations)
    q_f.setflags(write=False)
    return ConditionConstant(value, phase, q_f, evaluations)


def distance_condition_constant(
    robot: Any,
    surface: Any,
    reference: Reference,
    times: int = DEFAULT_CWMAX_TIMES,
    samples: int = DEFAULT_CWMAX_SAMPLES,
    seed: int = 0,
    refine_iters: int = 40,
) -> ConditionConstant:
    """Estimate ``c_wmax`` of eq. (13).

    ``c_wmax = sup_{t, q_f} ‖q_r(Td) − q_f‖ / ‖q_r(t) − q_f‖`` over
    ``t ∈ (Td − Ts, Td + Ts)`` and configurations ``q_f`` on ``S`` (module docstring).
    For each of ``times`` phases of the (closed) window, ``t ≠ Td``: the projection
    ``q_p`` of ``q_r(t)`` onto ``S`` (the ratio is largest where its denominator is
    small); the candidates ``q_p``, the tangent-plane optimum and ``samples`` random
    tangent offsets, each projected onto ``S``; then ``refine_iters`` rounds of pattern
    search, which resolve the maximiser to ``~2^-refine_iters`` of the initial step.
    The estimate is a lower bound of the true supremum that is tight up to the phase
    resolution ``2Ts/(times−1)`` and the local search: it does not explore far branches
    of ``S``.

    Args:
        robot: The robot.
        surface: The surface.
        reference: The reference.
        times: Phases of the window.
        samples: Random surface configurations per phase.
        seed: Seed of the random samples.
        refine_iters: Rounds of the pattern search.

    Returns:
        The :class:`ConditionConstant` (Euclidean norm; square it for the paper's
        squared norm).
    """
    td, _, _ = condition_window(reference)
    rng = np.random.default_rng(seed)
    q_a, v_a, _ = (np.asarray(x, dtype=np.float64) for x in reference.evaluate(td))
    limit = impact_limit(robot, surface, q_a, v_a)
    t = window_phases(reference, times)
    q_t = np.asarray(reference.evaluate(t)[0], dtype=np.float64)
    m, n = q_t.shape
    proj = _project_window(robot, surface, q_t, q_a)
    cands = [proj.q_p[:, None, :], _tangent_plane_optimum(proj)[:, None, :]]
    if samples > 0:
        cands.append(_random_tangent_offsets(proj, samples, rng))
    cand = np.concatenate(cands, axis=1)
    best_q, best_r = _best_candidates(robot, surface, q_a, q_t, cand)
    valid = proj.converged | np.isfinite(best_r)
    h = np.maximum(0.5 * np.maximum(np.linalg.norm(best_q - proj.q_p, axis=1), proj.d), 1e-9)
    best_q, best_r, refined = _pattern_search(
        robot, surface, q_a, q_t, (best_q, best_r), h, refine_iters if n > 1 else 0
    )
    evaluations = m + m * cand.shape[1] + refined
    return _supremum(best_q, np.where(valid, best_r, -np.inf), t, td, limit, evaluations)
