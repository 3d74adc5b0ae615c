"""Checks of a reference against the paper's conditions (Section II-E).

- :func:`check_distance_profile`: the tip is in free space on ``(0, Td)`` and inside the
  surface on ``(Td, Td + Ts]`` (the reference goes into the surface after ``Td``).
- :func:`velocity_condition_constant`: ``c_v`` of eq. (14).
- :func:`distance_condition_constant`: ``c_wmax`` of eq. (13).

These use the robot model (forward kinematics and the tip Jacobian) and are meant for
design time and analysis only; the controllers never call them.

Norms: the paper writes ``‖x‖ = xᵀx`` (the *squared* Euclidean norm) in (13). The
constants here are computed with the Euclidean norm; for the squared "norm" the
ratios, hence the constants, are their squares (``c**2``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from impactpb.errors import ReferenceError

if TYPE_CHECKING:  # pragma: no cover - typing only (reference.py imports this module)
    from impactpb.reference import Reference

FloatArray = NDArray[np.float64]

__all__ = [
    "ConditionConstant",
    "DistanceProfile",
    "check_distance_profile",
    "distance_and_gradient",
    "distance_condition_constant",
    "project_onto_surface",
    "velocity_condition_constant",
]

#: Phases per interval in :func:`check_distance_profile`.
DEFAULT_CONDITION_SAMPLES = 4000
#: Phases of the window in :func:`distance_condition_constant`.
DEFAULT_CWMAX_TIMES = 61
#: Random surface configurations per phase in :func:`distance_condition_constant`.
DEFAULT_CWMAX_SAMPLES = 16
#: |ḟ| below this counts as tangent to the surface [m/s].
RATE_TOL = 1e-9


@dataclass(frozen=True)
class DistanceProfile:
    """Signed distance of the reference tip ``f(x(q_r(s)))`` on the check grids.

    Attributes:
        min_free: Smallest ``f`` on the grid of ``(0, Td)`` [m].
        min_free_phase: Its phase [s].
        max_inside: Largest ``f`` on the grid of ``(Td, Td + Ts]`` [m].
        max_inside_phase: Its phase [s].
        max_travel: Largest ``f`` on ``(0, Td)`` (refined between grid points) [m].
        max_travel_phase: Its phase [s].
        rate_start: ``ḟ`` at ``s = 0⁺`` [m/s].
        rate_impact: ``ḟ`` at ``s = Td⁻`` [m/s].
    """

    min_free: float
    min_free_phase: float
    max_inside: float
    max_inside_phase: float
    max_travel: float
    max_travel_phase: float
    rate_start: float
    rate_impact: float


@dataclass(frozen=True)
class ConditionConstant:
    """An estimated condition constant.

    Attributes:
        value: The constant (Euclidean norm); ``inf`` if unbounded.
        phase: Phase ``t`` where the supremum is attained [s].
        q_f: For ``c_wmax``, the surface configuration attaining it ``(n,)`` [rad], or
            ``None`` (for ``c_v``, or when the supremum is the ``t → Td`` limit).
        evaluations: Number of ratio evaluations used.
    """

    value: float
    phase: float
    q_f: FloatArray | None
    evaluations: int


# ------------------------------------------------------------------------------ kinematics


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


def _distance(robot: Any, surface: Any, q: FloatArray) -> FloatArray:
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
    f = _distance(robot, surface, out)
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
        f[active] = _distance(robot, surface, out[active])
    return out, np.abs(f) <= tol


def _golden_max(fun: Callable[[float], float], a: float, b: float, iters: int = 60) -> tuple[
        float, float]:
    """Maximise a unimodal ``fun`` on ``[a, b]`` by golden-section search."""
    r = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - r * (b - a), a + r * (b - a)
    fc, fd = fun(c), fun(d)
    for _ in range(iters):
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - r * (b - a)
            fc = fun(c)
        else:
            a, c, fc = c, d, fd
            d = a + r * (b - a)
            fd = fun(d)
    return (c, fc) if fc >= fd else (d, fd)


# ------------------------------------------------------------------------ free / inside


def check_distance_profile(
    robot: Any, surface: Any, reference: Reference, samples: int = DEFAULT_CONDITION_SAMPLES
) -> DistanceProfile:
    """Check that the tip is in free space on ``(0, Td)`` and inside on ``(Td, Td + Ts]``.

    The free flight is sampled at ``s_k = Td·k/(N+1)``, ``k = 1…N`` (``N = samples``),
    and ``f(x(q_r(s_k))) > 0`` is required; the ends, where ``f = 0``, are handled by
    the signs of ``ḟ = ∇_q f · q̇_r``: ``ḟ(0⁺) > 0`` (the tip leaves the surface; when
    ``|ḟ(0⁺)| ≤ 1e-9`` m/s, e.g. for ``ê = 0``, the tip must curve away: ``f̈(0⁺) > 0``)
    and ``ḟ(Td⁻) < 0``. The overrun is sampled at ``s_k = Td + Ts·k/N``, ``k = 1…N``,
    and ``f < 0`` is required.

    Args:
        robot: The robot.
        surface: The surface.
        reference: The reference.
        samples: ``N``, phases per interval.

    Returns:
        The :class:`DistanceProfile`.

    Raises:
        ReferenceError: If a check fails; the message gives the phase and the distance.
    """
    td, ts = float(reference.period), float(reference.overrun)
    n_s = int(samples)

    def rate(s: float) -> float:
        q, v, _ = reference.evaluate(np.array([s]))
        _, g = distance_and_gradient(robot, surface, q)
        return float(g[0] @ v[0])

    rate_start = rate(0.0)
    if rate_start < -RATE_TOL:
        raise ReferenceError(
            f"the reference enters the surface right after the impact: df/dt(0+) = "
            f"{rate_start:.6g} m/s < 0 (the post-impact velocity q̇_r(0) = Φ̂ q̇_r(Td) points "
            f"into the surface; check phi_hat)"
        )
    if rate_start <= RATE_TOL:
        h = 1e-6 * td
        curvature = (rate(h) - rate_start) / h
        if not curvature > 0.0:
            raise ReferenceError(
                f"the reference does not leave the surface after the impact: df/dt(0+) = "
                f"{rate_start:.3g} m/s and d2f/dt2(0+) = {curvature:.3g} m/s^2 (the tip "
                f"slides along or into the surface)"
            )
    rate_impact = rate(td)
    if not rate_impact < 0.0:
        raise ReferenceError(
            f"the reference does not hit the surface at Td = {td:g} s: df/dt(Td-) = "
            f"{rate_impact:.6g} m/s must be < 0"
        )

    s_free = td * np.arange(1, n_s + 1) / (n_s + 1)
    f_free = _distance(robot, surface, reference.evaluate(s_free)[0])
    bad = np.flatnonzero(~(f_free > 0.0))
    if bad.size:
        k = int(bad[np.argmin(f_free[bad])])
        raise ReferenceError(
            f"the reference tip reaches the surface during the free flight: f = "
            f"{f_free[k]:.6g} m at s = {s_free[k]:.6g} s (first at s = {s_free[bad[0]]:.6g} s); "
            f"f must be > 0 for 0 < s < Td = {td:g} s"
        )
    s_in = td + ts * np.arange(1, n_s + 1) / n_s
    f_in = _distance(robot, surface, reference.evaluate(s_in)[0])
    bad = np.flatnonzero(~(f_in < 0.0))
    if bad.size:
        k = int(bad[np.argmax(f_in[bad])])
        raise ReferenceError(
            f"the reference does not stay inside the surface after Td: f = {f_in[k]:+.6g} m "
            f"at s = {s_in[k]:.6g} s (first at s = {s_in[bad[0]]:.6g} s); f must be < 0 for "
            f"Td = {td:g} < s <= Td + Ts = {td + ts:g} s"
        )
    k_max = int(np.argmax(f_free))
    lo = s_free[max(k_max - 1, 0)]
    hi = s_free[min(k_max + 1, n_s - 1)]
    s_best, f_best = _golden_max(
        lambda s: float(_distance(robot, surface, reference.evaluate(np.array([s]))[0])[0]),
        float(lo), float(hi), iters=50,
    )
    if f_best < f_free[k_max]:
        s_best, f_best = float(s_free[k_max]), float(f_free[k_max])
    k_min, k_in = int(np.argmin(f_free)), int(np.argmax(f_in))
    return DistanceProfile(
        min_free=float(f_free[k_min]),
        min_free_phase=float(s_free[k_min]),
        max_inside=float(f_in[k_in]),
        max_inside_phase=float(s_in[k_in]),
        max_travel=float(f_best),
        max_travel_phase=float(s_best),
        rate_start=rate_start,
        rate_impact=rate_impact,
    )


# ----------------------------------------------------------------------------- c_v (14)


def _window(reference: Reference) -> tuple[float, float, float]:
    td, ts = float(reference.period), float(reference.overrun)
    return td, max(td - ts, 0.0), td + ts


def velocity_condition_constant(reference: Reference, samples: int = 4001) -> ConditionConstant:
    """``c_v`` of eq. (14): ``sup ‖q̇_r(t) − q̇_r(Td)‖ / ‖q_r(t) − q_r(Td)‖``.

    The supremum over ``t ∈ (Td − Ts, Td + Ts)`` (clipped to ``t > 0``) is the maximum
    of the continuous ratio over the closed window: it is evaluated on ``samples``
    equally spaced phases, at ``t → Td`` through its limit ``‖q̈_r(Td)‖ / ‖q̇_r(Td)‖``,
    and refined by golden-section search around the best sample. Works for any
    :class:`~impactpb.reference.Reference`. If ``q_r(t) = q_r(Td)`` for some ``t ≠ Td``
    in the window (e.g. ``Ts ≥ Td``, since ``q_r(0) = q_r(Td)``) the value is ``inf``.

    Args:
        reference: The reference.
        samples: Number of phases of the window grid.

    Returns:
        The :class:`ConditionConstant` (Euclidean norm; square it for the paper's
        squared norm).
    """
    td, lo, hi = _window(reference)
    q_t, v_t, a_t = (np.asarray(x, dtype=np.float64) for x in reference.evaluate(td))

    def ratios(t: FloatArray) -> FloatArray:
        q, v, _ = reference.evaluate(t)
        num = np.linalg.norm(v - v_t, axis=-1)
        den = np.linalg.norm(q - q_t, axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(den > 0.0, num / den, np.where(num > 0.0, np.inf, 0.0))
        return np.asarray(r, dtype=np.float64)

    t = np.linspace(lo, hi, int(samples))
    t = t[np.abs(t - td) > 1e-9 * max(td, 1.0)]
    r = ratios(t)
    speed = float(np.linalg.norm(v_t))
    limit = float(np.linalg.norm(a_t)) / speed if speed > 0.0 else math.inf
    k = int(np.argmax(r))
    if r[k] <= limit:
        return ConditionConstant(limit, td, None, t.size + 1)
    if not math.isfinite(r[k]):
        return ConditionConstant(math.inf, float(t[k]), None, t.size + 1)
    a, b = float(t[max(k - 1, 0)]), float(t[min(k + 1, t.size - 1)])
    iters = 60
    t_best, r_best = _golden_max(lambda x: float(ratios(np.array([x]))[0]), a, b, iters)
    if r_best < r[k]:
        t_best, r_best = float(t[k]), float(r[k])
    return ConditionConstant(r_best, t_best, None, t.size + 1 + iters + 2)


# --------------------------------------------------------------------------- c_wmax (13)


def _tangent_bases(g: FloatArray) -> FloatArray:
    """Orthonormal bases ``(M, n−1, n)`` of the planes orthogonal to the rows of ``g``."""
    _, _, vt = np.linalg.svd(g[:, None, :])
    return vt[:, 1:, :]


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
    ``t ∈ (Td − Ts, Td + Ts)`` and configurations ``q_f`` on the joint-space surface
    ``S = {q : f(x(q)) = 0}``.

    Estimator. For each of ``times`` phases of the (closed) window, ``t ≠ Td``:

    1. ``q_p``: the Gauss–Newton projection of ``q_r(t)`` onto ``S``
       (:func:`project_onto_surface`); at fixed ``t`` the ratio is largest where its
       denominator is small, i.e. near ``q_p``.
    2. Candidates on ``S``: ``q_p`` itself; the optimum of the tangent-plane model
       (for a plane through ``a = q_r(Td)`` the ratio peaks at tangential offset
       ``d²/p`` beyond ``q_p``, ``d = ‖q_r(t) − q_p‖``, ``p`` = tangential distance of
       ``q_p`` from ``a``); and ``samples`` random points ``q_p + r u`` (``u`` a random
       unit tangent, ``r`` log-uniform in ``[d/20, 20 max(d, p)]``), each projected
       onto ``S``.
    3. A pattern search on ``S`` from the best candidate (steps ``±h`` along a tangent
       basis, projected, ``h`` halved on failure, ``refine_iters`` rounds), which
       resolves the maximiser to ``~2^-refine_iters`` of the initial step.

    The result is also compared with the ``t → Td`` limit ``‖q̇_r(Td)‖ / |ĝᵀ q̇_r(Td)|``
    (``ĝ`` the unit normal of ``S`` at ``q_r(Td)``: the sup over a tangent plane of the
    first-order motion) and with 1, the limit for ``q_f`` far away on ``S`` (``S`` is
    unbounded: revolute joints are periodic). The estimate is a lower bound of the
    true supremum that is tight up to the phase resolution ``2Ts/(times−1)`` and the
    local search: it does not explore far branches of ``S``.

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
    td, lo, hi = _window(reference)
    rng = np.random.default_rng(seed)
    q_a, v_a, _ = (np.asarray(x, dtype=np.float64) for x in reference.evaluate(td))
    _, g_a = distance_and_gradient(robot, surface, q_a[None, :])
    g_hat = g_a[0] / np.linalg.norm(g_a[0])
    vn = abs(float(g_hat @ v_a))
    limit = float(np.linalg.norm(v_a)) / vn if vn > 0.0 else math.inf

    t = np.linspace(lo, hi, int(times))
    t = t[np.abs(t - td) > 1e-9 * max(td, 1.0)]
    q_t = np.asarray(reference.evaluate(t)[0], dtype=np.float64)
    m, n = q_t.shape

    def ratio(q_f: FloatArray, rows: NDArray[np.intp]) -> FloatArray:
        num = np.linalg.norm(q_a - q_f, axis=-1)
        den = np.linalg.norm(q_t[rows] - q_f, axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(den > 0.0, num / den, np.inf)

    q_p, ok = project_onto_surface(robot, surface, q_t)
    d = np.linalg.norm(q_t - q_p, axis=1)
    _, g_p = distance_and_gradient(robot, surface, q_p)
    g_p /= np.linalg.norm(g_p, axis=1, keepdims=True)
    off = q_p - q_a
    off_t = off - np.einsum("mn,mn->m", off, g_p)[:, None] * g_p
    p = np.linalg.norm(off_t, axis=1)
    evaluations = m

    # candidates (m, c, n): q_p, tangent-plane optimum, random tangent offsets
    cands = [q_p[:, None, :]]
    with np.errstate(divide="ignore", invalid="ignore"):
        shift = np.where(p > 0, np.minimum(d**2 / p, 2 * math.pi), 0.0)
        unit = np.where(p[:, None] > 0, off_t / p[:, None], 0.0)
    cands.append((q_p + shift[:, None] * unit)[:, None, :])
    if samples > 0:
        basis = _tangent_bases(g_p)  # (m, n-1, n)
        xi = rng.normal(size=(m, samples, n - 1)) if n > 1 else np.zeros((m, samples, 0))
        xi /= np.maximum(np.linalg.norm(xi, axis=2, keepdims=True), 1e-300)
        r_lo = np.maximum(d / 20.0, 1e-12)
        r_hi = np.maximum(20.0 * np.maximum(d, p), 2.0 * r_lo)
        radius = np.exp(rng.uniform(np.log(r_lo)[:, None], np.log(r_hi)[:, None],
                                    size=(m, samples)))
        dirs = np.einsum("msk,mkn->msn", xi, basis)
        cands.append(q_p[:, None, :] + radius[..., None] * dirs)
    cand = np.concatenate(cands, axis=1)
    c = cand.shape[1]
    rows = np.repeat(np.arange(m), c)
    proj, conv = project_onto_surface(robot, surface, cand.reshape(-1, n))
    r = np.where(conv, ratio(proj, rows), -np.inf).reshape(m, c)
    evaluations += m * c
    best_k = np.argmax(r, axis=1)
    best_r = r[np.arange(m), best_k]
    best_q = proj.reshape(m, c, n)[np.arange(m), best_k]
    valid = ok | np.isfinite(best_r)

    # pattern search on S from the best candidate of every phase
    h = np.maximum(0.5 * np.maximum(np.linalg.norm(best_q - q_p, axis=1), d), 1e-9)
    all_rows = np.arange(m)
    for _ in range(refine_iters if n > 1 else 0):
        _, g_b = distance_and_gradient(robot, surface, best_q)
        basis = _tangent_bases(g_b)  # (m, n-1, n)
        steps = np.concatenate([basis, -basis], axis=1) * h[:, None, None]
        trial = (best_q[:, None, :] + steps).reshape(-1, n)
        k = steps.shape[1]
        t_rows = np.repeat(all_rows, k)
        proj_t, conv_t = project_onto_surface(robot, surface, trial)
        r_t = np.where(conv_t, ratio(proj_t, t_rows), -np.inf).reshape(m, k)
        evaluations += m * k
        j = np.argmax(r_t, axis=1)
        gain = r_t[all_rows, j] > best_r
        best_q = np.where(gain[:, None], proj_t.reshape(m, k, n)[all_rows, j], best_q)
        best_r = np.where(gain, r_t[all_rows, j], best_r)
        h = np.where(gain, h, 0.5 * h)

    best_r = np.where(valid, best_r, -np.inf)
    i = int(np.argmax(best_r))
    value, phase, q_f = float(best_r[i]), float(t[i]), best_q[i].copy()
    if limit >= value:
        return ConditionConstant(max(limit, 1.0), td, None, evaluations)
    if value < 1.0:
        return ConditionConstant(1.0, phase, None, evaluations)
    q_f.setflags(write=False)
    return ConditionConstant(value, phase, q_f, evaluations)
