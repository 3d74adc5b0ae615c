"""The stability part of metrics.json: the per-cycle table and the paper's conditions.

``cycles`` (one entry per finished cycle, :func:`impactpb.analysis.cycle_table`):
``index``, ``t_start``, ``t_end``, ``cycle_time`` T_i [s], ``max_abs_dq`` [rad],
``max_abs_dv`` and ``max_abs_dv_late`` (phases ≥ ``cycle_summary.window``) [rad/s],
``v_post`` V(t_si⁺) (21) [J], ``v2_post`` V2(t_si⁺) (34) with both integrals [J]
(repetitive controller; null for the last cycle, whose successor is not in the log),
``feedforward_peak`` [N·m] with its ``_phase`` and ``_time`` [s], ``desired_peak`` (u_d)
[N·m]. ``cycle_summary``: V(0), V2(0), the window, in how many cycle starts V and V2 rise
(``v_rises`` of ``v_compared``, ``v2_rises`` of ``v2_compared``), the per-cycle ratios
V(t_si⁺)/V(t_s(i−1)⁺), and ``c12``/``c13`` of (31), estimated only where (31) applies
(the PD controller; null otherwise). V2 needs the feedforward of every control tick (its
integrals are a second-order quadrature over the logged ticks): a log that keeps every
k-th tick (``sim.log_every`` = k > 1) would make its error k² times larger, larger than
V2's decrease per cycle already at k = 2, so V2 is then left null and ``v2_note`` says
why.

``conditions`` (the gains' margins are :func:`impactpb.config.gain_margins.gain_margins`'s,
a margin is bound / value, > 1: holds):

* ``13``, ``14``: c_wmax and c_v of the reference design, ``holds`` when finite;
* ``19``: cycles outside Td − Ts < T_i < Td + Ts;
* ``21``: V positive definite: per joint ``α < α_max`` (margin ``v21``), and for the
  coupled arm ``λ_min(K_p + α K_v − α² R(q_r(s)))`` over the sampled reference postures
  (> 0: V ≻ 0, the Schur complement of V's matrix);
* ``35``: per joint ``K_v + d − β > 0`` and ``α K_p − β α² > 0`` with their values and
  margins (the paper's unknown c13, c14 ≥ 0 left out, so these are necessary conditions;
  repetitive controller only).

A PD has no α; its V (21) uses ``α = ½ min_s λ_min(R⁻¹ K_v)`` (half the bound of
``K_v − α R ≻ 0``), reported as ``conditions.21.alpha``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.config import BuiltExperiment
    from impactpb.config.controller_gains import ControllerGains

__all__ = ["conditions_entry", "cycles_entry", "stability_gains", "v2_unresolved"]


def _finite(x: Any) -> float | None:
    f = float(x)
    return f if math.isfinite(f) else None


def stability_gains(built: BuiltExperiment, strict: bool = True) -> ControllerGains | None:
    """The controller's gains with their margins on the arm, or None (no PD/repetitive).

    Args:
        built: The built experiment.
        strict: Let a numerical failure of the margins raise (``impactpb check``); False
            (metrics.json, after the run) returns None instead, so that the run's files are
            still written (its ``conditions`` (21) and (35) are then null).
    """
    from impactpb.config.controller_gains import controller_gains

    cfg = built.experiment.config
    if cfg.controller.type not in ("pd", "repetitive") or built.reference is None:
        return None
    try:
        return controller_gains(cfg, built.robot, built.reference)
    except (ArithmeticError, ValueError, np.linalg.LinAlgError):
        if strict:
            raise
        return None


def _analysis_alpha(g: ControllerGains) -> float:
    """α of V (21): the controller's, or for a PD ½ min_s λ_min(R⁻¹ K_v) [1/s]."""
    if g.alpha is not None:
        return float(g.alpha)
    from impactpb.analysis.lyapunov import gain_matrix

    assert g.inertia is not None
    kv = gain_matrix(g.kv, g.inertia.n)
    lam = min(float(np.min(np.real(np.linalg.eigvals(np.linalg.solve(r, kv)))))
              for r in g.inertia.matrices)
    return 0.5 * lam


def v2_unresolved(built: BuiltExperiment) -> str | None:
    """Why V2 (34) cannot be evaluated from this run's log (module docstring), else None."""
    every = int(built.settings.log_every)
    if every == 1:
        return None
    return (f"V2 (34) not evaluated: the log keeps one control tick in {every} "
            f"(sim.log_every = {every}) and its integrals need every tick")


def cycles_entry(built: BuiltExperiment, trajectory: Any,
                 gains: ControllerGains | None) -> dict[str, Any]:
    """``cycles`` and ``cycle_summary`` of one robot's trajectory (module docstring)."""
    from impactpb import analysis

    if gains is None or built.reference is None:
        return {"cycles": None, "cycle_summary": None}
    kind = built.experiment.config.controller.type
    unresolved = v2_unresolved(built)
    beta = gains.beta if unresolved is None else None
    table = analysis.cycle_table(built.robot, trajectory, built.reference, gains.kp,
                                 gains.kv, _analysis_alpha(gains), beta, kind)
    c = table.contraction
    summary: dict[str, Any] = {
        "v_initial": table.v_initial, "v2_initial": table.v2_initial,
        "window": table.window, "v_rises": table.v_rises, "v_compared": table.v_compared,
        "v2_rises": table.v2_rises if beta is not None else None,
        "v2_compared": table.v2_compared if beta is not None else None,
        "ratios": table.ratios, "c12": None if c is None else c.c12,
        "c13": None if c is None else c.c13,
        "c12_applies": kind == "pd",
    }
    if gains.beta is not None and unresolved is not None:
        summary["v2_note"] = unresolved
    return {"cycles": table.as_dicts(), "cycle_summary": summary}


def _per_joint_35(g: ControllerGains, alpha: float) -> tuple[list[dict[str, Any]], bool]:
    """Condition (35) per joint: values, margins and whether it holds."""
    assert g.inertia is not None and g.margins is not None and g.beta is not None
    n = g.inertia.n
    kv, kp, beta = (np.diag(x) if np.ndim(x) == 2 else np.broadcast_to(x, (n,))
                    for x in (g.kv, g.kp, np.asarray(g.beta, dtype=float)))
    rows, ok = [], True
    for j, name in enumerate(g.inertia.joint_names):
        value_v = float(kv[j] + g.inertia.damping[j] - beta[j])
        value_p = float(alpha * kp[j] - beta[j] * alpha * alpha)
        holds = value_v > 0.0 and value_p > 0.0
        ok = ok and holds
        rows.append({"joint": name, "kv_plus_d_minus_beta": value_v,
                     "margin_v": _finite(g.margins.c35_v[j]),
                     "alpha_kp_minus_beta_alpha2": value_p,
                     "margin_p": _finite(g.margins.c35_p[j]), "holds": holds})
    return rows, ok


def _condition_21(g: ControllerGains, alpha: float) -> dict[str, Any]:
    """V (21) positive definite: per joint α < α_max, coupled λ_min(K_p + αK_v − α²R).

    ``alpha`` is V's α: the controller's, or for a PD the one of :func:`_analysis_alpha`
    (the margins of ``g`` are for the controller's α, none for a PD).
    """
    from impactpb.analysis.lyapunov import gain_matrix
    from impactpb.config.gain_margins import alpha_max

    assert g.inertia is not None
    kv, kp = gain_matrix(g.kv, g.inertia.n), gain_matrix(g.kp, g.inertia.n)
    lam = min(float(np.min(np.linalg.eigvalsh(kp + alpha * kv - alpha * alpha * r)))
              for r in g.inertia.matrices)
    bound = alpha_max(g.inertia, kv, kp)
    per_joint = [{"joint": name, "margin": _finite(bound[j] / alpha) if alpha > 0 else None}
                 for j, name in enumerate(g.inertia.joint_names)]
    return {"alpha": alpha, "per_joint": per_joint, "min_eigenvalue": lam,
            "holds": bool(lam > 0.0)}


def conditions_entry(built: BuiltExperiment, gains: ControllerGains | None,
                     cycles_outside_19: int | None) -> dict[str, Any]:
    """The ``conditions`` block (module docstring)."""
    design = built.design
    out: dict[str, Any] = {"13": None, "14": None, "19": None, "21": None, "35": None}
    if design is not None:
        out["13"] = {"c_wmax": design.c_wmax, "holds": math.isfinite(design.c_wmax)}
        out["14"] = {"c_v": design.c_v, "holds": math.isfinite(design.c_v)}
    if cycles_outside_19 is not None:
        out["19"] = {"cycles_outside": cycles_outside_19, "holds": cycles_outside_19 == 0}
    if gains is None or gains.inertia is None:
        return out
    alpha = _analysis_alpha(gains)
    out["21"] = _condition_21(gains, alpha)
    if gains.beta is not None:
        rows, ok = _per_joint_35(gains, alpha)
        out["35"] = {"alpha": alpha, "per_joint": rows, "holds": ok}
    return out
