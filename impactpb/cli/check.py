"""``impactpb check CONFIG``: validate a config and design its reference, without simulating.

Prints the robot, the surface, the reference design with its conditions (12)-(14), the
controller, the paper's conditions on the gains ((21) positive definiteness of V, (35) per
joint, each with ``holds`` or ``VIOLATED``) and the feasibility of the initial state, then
``ok: the config is valid`` (a violated condition is reported, not an error: the paper's
own gains violate (35) on joint 2).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from impactpb.cli.exit_codes import EXIT_OK

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.config import BuiltExperiment
    from impactpb.config.controller_gains import ControllerGains
    from impactpb.robot import Robot

__all__ = ["check_command", "format_vector"]


def format_vector(values: Any, digits: int = 4) -> str:
    """A short numeric vector: ``[0.1234, -2.5]`` (round-off zeros print as 0)."""
    a = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
    scale = float(np.max(np.abs(a))) if a.size and np.all(np.isfinite(a)) else 0.0
    a = np.where(np.abs(a) <= 1e-12 * scale, 0.0, a)  # round-off zeros print as 0
    return "[" + ", ".join(f"{x:.{digits}g}" for x in a) + "]"


def _revolute_units(revolute: str, prismatic: str) -> str:
    return revolute


def _describe_surface(spec: dict[str, Any]) -> str:
    """One line for a surface's ``describe()`` spec, composites spelled out."""
    kind = spec.get("type")
    if kind in ("union", "intersection"):
        return f"{kind} of " + ", ".join(_describe_surface(p) for p in spec["parts"])
    if kind == "inverted":
        return f"inverted {_describe_surface(spec['surface'])}"
    fields = ", ".join(f"{k} {format_vector(v) if isinstance(v, list) else v}"
                       for k, v in spec.items() if k != "type" and v is not None)
    return f"{kind} ({fields})"


def _describe_controller(
    c: dict[str, Any], unit: Callable[[str, str], str] = _revolute_units
) -> str:
    """One line for a controller config (its ``model_dump()``), gains in ``unit``s.

    ``unit`` is the arm's :meth:`~impactpb.robot.Robot.joint_unit` (default: every joint
    revolute).
    """
    kind = c.get("type")
    if kind == "none":
        return "none (tau = 0)"
    if c.get("kv") is None:
        return f"{kind}, gains derived from the arm"
    damping = unit("N·m·s/rad", "N·s/m")
    text = f"{kind}, kv = {c['kv']} {damping}, kp = {c['kp']} {unit('N·m/rad', 'N/m')}"
    if kind == "repetitive":
        text += f", alpha = {c['alpha']:g} 1/s, beta = {c['beta']} {damping}"
    return text + _describe_learning(c)


def _describe_learning(c: dict[str, Any]) -> str:
    """``, update causal, filter gaussian (20 Hz), leakage 0.01`` of a repetitive controller."""
    if c.get("type") != "repetitive":
        return ""
    text = f", update {c.get('update', 'causal')}"
    filt = c.get("filter", "none")
    text += f", filter {filt}" + ("" if filt == "none" else f" ({c.get('filter_cutoff'):g} Hz)")
    leak = float(c.get("leakage") or 0.0)
    return text + (f", leakage {leak:g}" if leak else "")


def _print_gains(built: BuiltExperiment) -> ControllerGains | None:
    """Per joint by name: inertia range along the reference, gains and margins (docs/gains.md).

    A margin is bound / value of one inequality (> 1: holds); ``nyq`` is the growth per
    cycle of the update (33)'s Nyquist mode and ``learn`` its contraction of a slow error.

    Returns:
        The gains with their margins (None without a PD or repetitive controller).
    """
    from impactpb.outputs.stability import stability_gains

    g = stability_gains(built)
    if g is None:
        return None
    inr, mg = g.inertia, g.margins
    assert inr is not None and mg is not None
    if g.derived is not None:
        d = g.derived
        print(f"  gains: auto (docs/gains.md), omega = {d.omega:.4g} rad/s (wanted "
              f"{d.omega_wanted:.4g}, sampled-data cap {d.omega_cap:.4g})"
              + ("" if d.scale == 1.0 else f", inertias scaled by {d.scale:.3g} (coupled PD)")
              + ("" if g.alpha is None else f", alpha = {g.alpha:.4g} 1/s"))
    mass_unit = built.robot.joint_unit("kg·m^2", "kg")
    print(f"  joint: R_jj min..max, m = min 1/(R^-1)_jj [{mass_unit}], kv, kp, beta | margins "
          "(bound/value): "
          f"PD Kv·h/m, PD Kp·h/(Kv+d), V(21), Kv-aR, (35) beta<Kv+d, (35) beta·a<Kp | nyq, learn "
          f"(coupled: PD {mg.coupled:.3g}, Kv-aR {mg.vdot_coupled:.3g})")
    kp = g.kp if g.kp.ndim == 1 else np.diag(g.kp)
    kv = g.kv if g.kv.ndim == 1 else np.diag(g.kv)
    b = np.zeros(inr.n) if g.beta is None else np.asarray(g.beta, float)
    beta = np.broadcast_to(np.diag(b) if b.ndim == 2 else b, (inr.n,))
    for j, name in enumerate(inr.joint_names):
        print(f"    {name}: {inr.diag_min[j]:.3g}..{inr.diag_max[j]:.3g}, m "
              f"{inr.effective_min[j]:.3g}, kv {kv[j]:.4g}, "
              f"kp {kp[j]:.4g}, beta {beta[j]:.4g} | {mg.pd_v[j]:.3g}, {mg.pd_p[j]:.3g}, "
              f"{mg.v21[j]:.3g}, {mg.vdot[j]:.3g}, {mg.c35_v[j]:.3g}, {mg.c35_p[j]:.3g} | "
              f"{mg.nyquist[j]:.2g}, {mg.learning[j]:.2g}")
    return g


def _verdict(holds: bool) -> str:
    return "holds" if holds else "VIOLATED"


def _margin(x: float | None) -> str:
    """A margin of the conditions block: None is a bound / 0 (nothing to bound)."""
    return "inf" if x is None else f"{x:.3g}"


def _print_conditions(built: BuiltExperiment, gains: ControllerGains | None) -> None:
    """The paper's conditions (13), (14), (21), (35), each ``holds`` or ``VIOLATED``.

    The same block as metrics.json's ``conditions`` (:mod:`impactpb.outputs.stability`);
    (19) is a property of the run, reported there.
    """
    from impactpb.outputs.stability import conditions_entry

    c = conditions_entry(built, gains, None)
    print("conditions (a margin is bound/value, > 1: holds):")
    if c["13"] is not None:
        print(f"  (13) c_wmax = {c['13']['c_wmax']:.4g}: {_verdict(c['13']['holds'])}; "
              f"(14) c_v = {c['14']['c_v']:.4g} 1/s: {_verdict(c['14']['holds'])}")
    print("  (19) Td - Ts < T_i < Td + Ts: checked on the run (metrics.json conditions.19)")
    if c["21"] is not None:
        v = c["21"]
        joints = ", ".join(f"{p['joint']} {_margin(p['margin'])}" for p in v["per_joint"])
        print(f"  (21) V positive definite, alpha = {v['alpha']:.4g} 1/s: alpha_max/alpha "
              f"{joints}; min eig(Kp + a Kv - a^2 R) = {v['min_eigenvalue']:.4g}: "
              f"{_verdict(v['holds'])}")
    for p in [] if c["35"] is None else c["35"]["per_joint"]:
        print(f"  (35) {p['joint']}: Kv + d - beta = {p['kv_plus_d_minus_beta']:.4g} (margin "
              f"{_margin(p['margin_v'])}), alpha Kp - beta alpha^2 = "
              f"{p['alpha_kp_minus_beta_alpha2']:.4g} (margin {_margin(p['margin_p'])}): "
              f"{_verdict(p['holds'])}")


def _print_limits(built: BuiltExperiment) -> None:
    """The URDF's velocity / effort limits and the reference's peak |q̇_r| against them.

    The peak is over ``0 ≤ s ≤ Td``, so it includes ``q̇_r(0) = Φ̂ q̇_r(Td)`` (12).
    """
    robot, ref = built.robot, built.reference
    unit = robot.joint_unit
    speed = unit("rad/s", "m/s")
    limits = robot.urdf_limits()  # yourdfpy, cross-checked against the model
    print(f"limits (URDF, {limits.source}): velocity {format_vector(limits.velocity)} {speed}, "
          f"effort {format_vector(limits.effort)} {unit('N·m', 'N')}")
    if ref is None:
        return
    v_r = np.asarray(ref.evaluate(np.linspace(0.0, float(ref.period), 401))[1])
    peak = np.abs(v_r).max(axis=0)
    over = [f"{name} {p:.3g} > {lim:g} {'m/s' if prismatic else 'rad/s'}"
            for name, p, lim, prismatic in zip(robot.joint_names, peak, robot.velocity_limits,
                                               robot.prismatic, strict=True) if p > lim]
    print(f"  reference peak |q_r'| {format_vector(peak)} {speed}"
          + (f"; warning: above the velocity limit: {', '.join(over)}" if over else
             ": within the velocity limits"))


def _ignored_dynamics(robot: Any) -> list[str]:
    """``ignored: ...`` lines for what the robot description carries but impactpb ignores."""
    lines = []
    for name, value, prismatic in zip(robot.joint_names, robot.urdf_friction, robot.prismatic,
                                      strict=True):
        if value != 0.0:
            unit = "N" if prismatic else "N·m"
            lines.append(f"ignored: {name} friction {float(value)} {unit} "
                         "(Coulomb friction is not modelled)")
    return lines


def _print_robot(robot: Robot) -> None:
    """The robot, its joint dynamics and what of its description is ignored."""
    print(f"robot: {robot.name}, n = {robot.n}, tip frame {robot.tip_frame!r}, "
          f"gravity {format_vector(robot.gravity)} m/s^2")
    unit = robot.joint_unit
    print(f"joints: damping D = {format_vector(robot.damping)} {unit('N·m·s/rad', 'N·s/m')}, "
          f"armature {format_vector(robot.armature)} {unit('kg·m^2', 'kg')}")
    for line in _ignored_dynamics(robot):
        print(line)


def _print_reference(built: BuiltExperiment) -> None:
    """The reference design: impact point and velocity (12), stroke, c_wmax (13), c_v (14)."""
    design = built.design
    ref = built.experiment.config.reference
    unit = built.robot.joint_unit
    if design is None or ref is None:
        print("reference: none (passive run)")
        return
    print(f"reference: cubic, Td = {ref.period:g} s, Ts = {ref.overrun:g} s, "
          f"phi_hat {ref.phi_hat if isinstance(ref.phi_hat, str) else 'given'}")
    print(f"  impact point {format_vector(design.impact_point)} m at q_r(0) = q_r(Td) = "
          f"{format_vector(design.q_impact)} {unit('rad', 'm')}")
    print(f"  impact velocity: tip {format_vector(design.impact_velocity)} m/s, normal speed "
          f"{design.normal_impact_speed:.4g} m/s into the surface, "
          f"{design.normal_exit_speed:.4g} m/s out after it (eq. 12)")
    speed = unit("rad/s", "m/s")
    print(f"  q_r'(Td) = {format_vector(design.v_pre)} {speed}, "
          f"q_r'(0) = {format_vector(design.v_post)} {speed}")
    print(f"  stroke: the tip travels {design.max_travel:.4g} m from the surface "
          f"(at s = {design.max_travel_phase:.4g} s), min f on (0, Td) "
          f"{design.min_distance_free:.3g} m")
    print(f"  conditions: c_wmax = {design.c_wmax:.4g} (eq. 13), "
          f"c_v = {design.c_v:.4g} 1/s (eq. 14)")


def _print_initial(built: BuiltExperiment) -> None:
    """The initial state and its tip signed distance f [m] (feasible: on the free side)."""
    q0 = np.asarray(built.initial.q)
    v0 = np.asarray(built.initial.v)
    dist = np.asarray(built.initial_distance)
    if dist.size == 1:
        unit = built.robot.joint_unit
        print(f"initial: q(0) = {format_vector(q0.reshape(-1))} {unit('rad', 'm')}, "
              f"v(0) = {format_vector(v0.reshape(-1))} {unit('rad/s', 'm/s')}")
        print(f"  tip signed distance f = {float(dist[0]):.6g} m: feasible (free side)")
    else:
        print(f"initial: batch of {dist.size} robots, tip signed distance f in "
              f"[{dist.min():.4g}, {dist.max():.4g}] m: all feasible (free side)")


def check_command(args: argparse.Namespace) -> int:
    """Run ``impactpb check``: build the experiment and print what it is made of.

    Raises:
        InputError: The config is invalid, its reference infeasible, or its initial state
            inside the surface (exit code 2).
    """
    from impactpb.config import load_experiment
    from impactpb.sim.native_ticks import native_refusal

    exp = load_experiment(args.config, overrides=args.overrides)
    rate_auto = exp.config.sim.control_rate == "auto"
    built = exp.build()
    cfg = exp.config
    shipped = "" if Path(args.config).exists() else f", shipped: {exp.source}"
    print(f"config: {args.config} (name {exp.name}{shipped})")
    _print_robot(built.robot)
    _print_limits(built)
    print(f"surface: {_describe_surface(built.surface.describe())}")
    print(f"impact: restitution e = {cfg.impact.restitution:g}")
    _print_reference(built)
    print(f"controller: "
          f"{_describe_controller(cfg.controller.model_dump(), built.robot.joint_unit)}")
    _print_conditions(built, _print_gains(built))
    _print_initial(built)
    s = cfg.sim
    picked = " (picked by control_rate: auto, docs/gains.md)" if rate_auto else ""
    print(f"sim: duration {s.duration:g} s, control rate {s.rate:g} Hz{picked}, "
          f"{s.substeps} RK4 substep(s) per tick")
    why = native_refusal(built.settings, built.controller, built.reference, built.plant)
    print("  ticks: compiled" if why is None else f"  ticks: in Python ({why})")
    print("ok: the config is valid")
    return EXIT_OK
