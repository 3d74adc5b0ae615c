"""The ``impactpb`` command line (also ``python -m impactpb``).

Commands::

    impactpb run CONFIG [--out DIR] [--set key=value ...] [--html] [--no-figures]
                        [--quiet] [--viz] [--debug]
    impactpb check CONFIG [--set key=value ...]
    impactpb configs
    impactpb robots
    impactpb view RUN_DIR [--speed X]

CONFIG is a YAML file, or the name of a config shipped with the package (``paper_2link``;
``impactpb configs`` lists them) when no file of that name exists.

Exit codes (``docs/architecture.md``): 0 success; 2 bad input (any
:class:`~impactpb.errors.InputError`: config, file, YAML, URDF, infeasible reference,
initial state inside the surface, bad arguments), reported as one line
``error: <message>`` on stderr naming the field or file, without a traceback unless
``--debug``; 1 a simulation failure (its cause is printed, the partial trajectory and the
metrics are saved) or an internal error.

Only the standard library, numpy, pydantic and PyYAML are imported at start-up; Pinocchio and
matplotlib are imported by the commands that need them.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np

from impactpb.errors import (
    ImpactPBError,
    InputError,
    SimulationError,
    SimulationInterrupted,
    Terminated,
)

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.config import BuiltExperiment, Experiment

__all__ = ["build_parser", "main"]

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2

_CONFIG_HELP = ("experiment config: a YAML file, or the name of a shipped config "
                "(see `impactpb configs`)")


# ================================================================================ parser


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one ``error:`` line and exit code 2."""

    def error(self, message: str) -> Any:
        """Report a usage error as an InputError (argparse's contract: does not return)."""
        raise InputError(f"{self.prog}: {message} (see {self.prog} --help)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``impactpb`` command."""
    from impactpb import __version__

    common = _Parser(add_help=False)
    common.add_argument(
        "--debug", action="store_true", help="show the traceback of an error"
    )

    parser = _Parser(
        prog="impactpb",
        description="Periodic robot motions with impacts: hybrid simulation and "
        "passivity-based control (Uemura & Kawamura).",
        parents=[common],
    )
    parser.add_argument("--version", action="version", version=f"impactpb {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    run = sub.add_parser(
        "run", parents=[common], help="run an experiment and write its outputs",
        description="Simulate CONFIG and write DIR/config.yaml, trajectory.npz, "
        "metrics.json, figures/*.png (and scene.html with --html).",
    )
    run.add_argument("config", metavar="CONFIG", help=_CONFIG_HELP)
    run.add_argument("--out", metavar="DIR", type=Path, default=None,
                     help="output directory (default: runs/<config name>)")
    run.add_argument("--set", dest="overrides", metavar="KEY=VALUE", action="append",
                     default=[], help="override a config value, e.g. --set sim.duration=5 "
                     "or --set controller.kv=[5,2] (repeatable)")
    run.add_argument("--html", action="store_true",
                     help="also write DIR/scene.html (self-contained 3D animation)")
    run.add_argument("--no-figures", action="store_true", help="do not write DIR/figures")
    run.add_argument("--overwrite", action="store_true",
                     help="write DIR even while another run holds its lock (the last to "
                          "finish wins; each result stays whole)")
    run.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    run.add_argument("--viz", action="store_true",
                     help="watch the run live in a meshcat viewer")
    run.set_defaults(func=_cmd_run)

    check = sub.add_parser(
        "check", parents=[common], help="validate a config and design its reference",
        description="Validate CONFIG, load the robot and design the reference without "
        "simulating; print the reference conditions and the initial state's feasibility.",
    )
    check.add_argument("config", metavar="CONFIG", help=_CONFIG_HELP)
    check.add_argument("--set", dest="overrides", metavar="KEY=VALUE", action="append",
                       default=[], help="override a config value (repeatable)")
    check.set_defaults(func=_cmd_check)

    configs = sub.add_parser(
        "configs", parents=[common], help="list the configs shipped with impactpb",
        description="List the experiment configs shipped with the package; `impactpb run "
        "NAME` runs one by name.",
    )
    configs.set_defaults(func=_cmd_configs)

    robots = sub.add_parser(
        "robots", parents=[common], help="list the loadable example-robot-data arms",
        description="List the example-robot-data arms impactpb can load, with their "
        "number of joints and tip frames.",
    )
    robots.set_defaults(func=_cmd_robots)

    view = sub.add_parser(
        "view", parents=[common], help="replay a saved run in a live meshcat viewer",
        description="Replay RUN_DIR (written by `impactpb run`) in a meshcat viewer in "
        "the browser; prints the URL.",
    )
    view.add_argument("run_dir", metavar="RUN_DIR", type=Path, help="a run directory")
    view.add_argument("--speed", type=float, default=1.0,
                      help="playback speed relative to real time (default 1)")
    view.add_argument("--delay", type=float, default=3.0,
                      help="seconds to wait after printing the URL before the replay starts "
                      "(default 3)")
    view.add_argument("--loop", action="store_true", help="replay until interrupted")
    view.set_defaults(func=_cmd_view)
    return parser


# ================================================================================ helpers


def _err(message: str, stream: TextIO | None = None) -> None:
    """Print one ``error:`` line (newlines folded)."""
    text = " ".join(str(message).split())
    print(f"error: {text}", file=stream or sys.stderr)


def _fmt(values: Any, digits: int = 4) -> str:
    """A short numeric vector: ``[0.1234, -2.5]``."""
    a = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
    scale = float(np.max(np.abs(a))) if a.size and np.all(np.isfinite(a)) else 0.0
    a = np.where(np.abs(a) <= 1e-12 * scale, 0.0, a)  # round-off zeros print as 0
    return "[" + ", ".join(f"{x:.{digits}g}" for x in a) + "]"


def _describe_surface(spec: dict[str, Any]) -> str:
    kind = spec.get("type")
    if kind in ("union", "intersection"):
        return f"{kind} of " + ", ".join(_describe_surface(p) for p in spec["parts"])
    if kind == "inverted":
        return f"inverted {_describe_surface(spec['surface'])}"
    fields = ", ".join(f"{k} {_fmt(v) if isinstance(v, list) else v}"
                       for k, v in spec.items() if k != "type" and v is not None)
    return f"{kind} ({fields})"


class _Progress:
    """tqdm progress bar over simulated time, with the impacts so far."""

    def __init__(self, duration: float) -> None:
        from tqdm import tqdm

        self._bar = tqdm(
            total=duration, unit="s", file=sys.stderr, dynamic_ncols=True, leave=False,
            bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} s sim [{elapsed}<{remaining}"
                       "{postfix}]",
        )
        self._impacts = -1

    def __call__(self, t: float, impacts: Any = None, *args: Any, **kwargs: Any) -> None:
        """Advance to simulated time ``t`` [s]; ``impacts`` so far (int or per robot)."""
        if impacts is not None:
            k = int(np.sum(impacts))
            if k != self._impacts:
                self._impacts = k
                self._bar.set_postfix_str(f"{k} impacts", refresh=False)
        target = min(float(t), float(self._bar.total))
        self._bar.update(target - float(self._bar.n))  # redraws at most every 0.1 s

    def close(self) -> None:
        """Draw the final state and remove the bar."""
        self._bar.refresh()
        self._bar.close()


# ============================================================================== commands


def _load(args: argparse.Namespace) -> Experiment:
    from impactpb.config import load_experiment

    return load_experiment(args.config, overrides=args.overrides)


def _cmd_check(args: argparse.Namespace) -> int:
    exp = _load(args)
    built = exp.build()
    cfg = exp.config
    robot = built.robot
    shipped = "" if Path(args.config).exists() else f", shipped: {exp.source}"
    print(f"config: {args.config} (name {exp.name}{shipped})")
    print(f"robot: {robot.name}, n = {robot.n}, tip frame {robot.tip_frame!r}, "
          f"gravity {_fmt(robot.gravity)} m/s^2")
    print(f"joints: damping D = {_fmt(robot.damping)} N·m·s/rad, armature "
          f"{_fmt(robot.armature)} kg·m^2")
    for line in _ignored_dynamics(robot):
        print(line)
    print(f"surface: {_describe_surface(built.surface.describe())}")
    print(f"impact: restitution e = {cfg.impact.restitution:g}")
    design = built.design
    if design is not None and cfg.reference is not None:
        ref = cfg.reference
        print(f"reference: cubic, Td = {ref.period:g} s, Ts = {ref.overrun:g} s, "
              f"phi_hat {ref.phi_hat if isinstance(ref.phi_hat, str) else 'given'}")
        print(f"  impact point {_fmt(design.impact_point)} m at q_r(0) = q_r(Td) = "
              f"{_fmt(design.q_impact)} rad")
        print(f"  impact velocity: tip {_fmt(design.impact_velocity)} m/s, normal speed "
              f"{design.normal_impact_speed:.4g} m/s into the surface, "
              f"{design.normal_exit_speed:.4g} m/s out after it (eq. 12)")
        print(f"  q_r'(Td) = {_fmt(design.v_pre)} rad/s, q_r'(0) = {_fmt(design.v_post)} rad/s")
        print(f"  stroke: the tip travels {design.max_travel:.4g} m from the surface "
              f"(at s = {design.max_travel_phase:.4g} s), min f on (0, Td) "
              f"{design.min_distance_free:.3g} m")
        print(f"  conditions: c_wmax = {design.c_wmax:.4g} (eq. 13), "
              f"c_v = {design.c_v:.4g} 1/s (eq. 14)")
    else:
        print("reference: none (passive run)")
    print(f"controller: {_describe_controller(cfg.controller.model_dump())}")
    q0 = np.asarray(built.initial.q)
    v0 = np.asarray(built.initial.v)
    dist = np.asarray(built.initial_distance)
    if dist.size == 1:
        print(f"initial: q(0) = {_fmt(q0.reshape(-1))} rad, v(0) = {_fmt(v0.reshape(-1))} rad/s")
        print(f"  tip signed distance f = {float(dist[0]):.6g} m: feasible (free side)")
    else:
        print(f"initial: batch of {dist.size} robots, tip signed distance f in "
              f"[{dist.min():.4g}, {dist.max():.4g}] m: all feasible (free side)")
    s = cfg.sim
    print(f"sim: duration {s.duration:g} s, control rate {s.control_rate:g} Hz, "
          f"{s.substeps} RK4 substep(s) per tick")
    print("ok: the config is valid")
    return EXIT_OK


def _ignored_dynamics(robot: Any) -> list[str]:
    """``ignored: ...`` lines for what the robot description carries but impactpb ignores."""
    lines = []
    for joint_id, (name, value) in enumerate(zip(robot.joint_names, robot.urdf_friction), 1):
        if value != 0.0:
            # JointModelPX/PY/PZ/PrismaticUnaligned (planar joints are rejected at load)
            prismatic = robot.model.joints[joint_id].shortname().startswith("JointModelP")
            unit = "N" if prismatic else "N·m"
            lines.append(f"ignored: {name} friction {float(value)} {unit} "
                         "(Coulomb friction is not modelled)")
    return lines


def _describe_controller(c: dict[str, Any]) -> str:
    kind = c.get("type")
    if kind == "none":
        return "none (tau = 0)"
    text = f"{kind}, kv = {c['kv']} N·m·s/rad, kp = {c['kp']} N·m/rad"
    if kind == "repetitive":
        text += f", alpha = {c['alpha']:g} 1/s, beta = {c['beta']:g} N·m·s/rad"
    return text


def _cmd_run(args: argparse.Namespace) -> int:
    from impactpb.run_dir import RunDirectory

    exp = _load(args)
    out_dir = Path(args.out) if args.out is not None else Path("runs") / exp.name
    built = exp.build()
    show_bar = not args.quiet and sys.stderr.isatty()
    progress: _Progress | None = _Progress(exp.config.sim.duration) if show_bar else None
    watch: _LiveWatch | None = None
    if args.viz:
        watch = _LiveWatch(built)
        built = watch.built
    callback: Any = progress
    if watch is not None:
        callback = watch if progress is None else _chain(progress, watch)

    # the run is written into a staging sibling and swapped into place whole (run_dir);
    # SIGTERM stops the simulation like Ctrl-C, and the partial run is saved
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        with RunDirectory(out_dir, overwrite=args.overwrite) as run_dir:
            metrics, written = _run_into(args, exp, built, callback, progress, watch,
                                         run_dir.staging)
            failure: SimulationError | None = metrics.pop("_failure", None)
            run_dir.commit()
    finally:
        signal.signal(signal.SIGTERM, previous)
    if isinstance(failure, SimulationInterrupted):
        _err(f"{failure}; partial trajectory and metrics saved in {out_dir}")
        return 143 if failure.signal_name == "SIGTERM" else 130
    if failure is not None:
        _err(f"{failure}; partial trajectory and metrics saved in {out_dir}")
        if args.debug:
            traceback.print_exception(failure)
        return EXIT_FAILURE
    if not args.quiet:
        _summary(exp, metrics, out_dir, written)
    return EXIT_OK


def _terminate(signum: int, frame: Any) -> None:
    raise Terminated()


def _run_into(
    args: argparse.Namespace,
    exp: Any,
    built: Any,
    callback: Any,
    progress: Any,
    watch: Any,
    out_dir: Path,
) -> tuple[dict[str, Any], list[str]]:
    """Simulate and write the run files into ``out_dir``; metrics (with ``_failure``)."""
    from impactpb import outputs

    failure: SimulationError | None = None
    trajectory: Any = None
    try:
        start = time.perf_counter()
        try:
            trajectory = built.run(callback)
        except SimulationError as err:
            failure = err
            trajectory = err.trajectory
        finally:
            if progress is not None:
                progress.close()
        wall = time.perf_counter() - start

        design = None if built.design is None else built.design.summary()
        metrics = outputs.write_run(out_dir, exp, trajectory, built.robot, wall, failure,
                                    design=design)
        written = [outputs.CONFIG_FILE, outputs.METRICS_FILE]
        if trajectory is not None:
            written.insert(1, outputs.TRAJECTORY_FILE)
            if not args.no_figures:
                written += _write_figures(built, trajectory, out_dir)
            if args.html:
                written += _write_html(built, trajectory, out_dir)
    finally:
        if watch is not None:
            watch.finish(trajectory)
    metrics["_failure"] = failure
    return metrics, written


def _chain(*callbacks: Any) -> Any:
    active = [c for c in callbacks if c is not None]

    def call(*a: Any, **k: Any) -> None:
        for c in active:
            c(*a, **k)

    return call


class _Watched:
    """A controller proxy that keeps a copy of the last measured q (for ``--viz``).

    Model-free like the controller it wraps: it only sees what the controller sees.
    """

    def __init__(self, inner: Any) -> None:
        self._inner = inner
        self.n = inner.n
        self.latest: np.ndarray[Any, Any] | None = None

    def reset(self, batch_size: int) -> None:
        """Forwarded."""
        self._inner.reset(batch_size)

    def torque(self, s: Any, q: Any, v: Any, q_d: Any, v_d: Any) -> Any:
        """Forwarded, keeping a copy of ``q`` (B, n) [rad]."""
        self.latest = np.array(q, dtype=float)
        return self._inner.torque(s, q, v, q_d, v_d)

    def end_cycle(self, robots: Any, cycle_time: Any) -> None:
        """Forwarded."""
        self._inner.end_cycle(robots, cycle_time)


def _watched_zero_torque(n: int) -> Any:
    """A ZeroTorque (the simulator requires one for passive runs) that remembers q."""
    from impactpb.control import ZeroTorque

    class WatchedZeroTorque(ZeroTorque):
        latest: np.ndarray[Any, Any] | None = None

        def torque(self, s: Any, q: Any, v: Any, q_d: Any, v_d: Any) -> Any:
            self.latest = np.array(q, dtype=float)
            return super().torque(s, q, v, q_d, v_d)

    return WatchedZeroTorque(n)


class _LiveWatch:
    """``impactpb run --viz``: show the running simulation in a meshcat viewer.

    The simulator's progress callback reports only the time and the impact count, so the
    controller is wrapped (:class:`_Watched`) and each progress call displays the latest
    measured q. The run is paced to real time (a fast simulation would flash past) and
    displayed at about :attr:`FPS` frames per second.
    """

    FPS = 30.0

    def __init__(self, built: BuiltExperiment) -> None:
        import dataclasses

        from impactpb.control import ZeroTorque
        from impactpb.sim import SimSettings
        from impactpb.viz import LiveViewer

        inner = built.controller
        self._watched: Any = (
            _watched_zero_torque(inner.n) if isinstance(inner, ZeroTorque) else _Watched(inner)
        )
        settings = SimSettings(**{**built.settings.as_dict(), "progress_interval": 1 / self.FPS})
        self.built = dataclasses.replace(built, controller=self._watched, settings=settings)
        self.viewer = LiveViewer(built.robot, built.surface, n_robots=built.batch_size)
        print(f"meshcat viewer: {self.viewer.url}", file=sys.stderr, flush=True)
        self._start: float | None = None

    def __call__(self, t: float, impacts: Any = None, *args: Any, **kwargs: Any) -> None:
        """Display the latest configuration; wait until wall time catches up with ``t``."""
        now = time.perf_counter()
        if self._start is None:
            self._start = now - float(t)
        q = self._watched.latest
        if q is not None:
            self.viewer.display(q if q.shape[0] > 1 else q[0])
        ahead = self._start + float(t) - time.perf_counter()
        if ahead > 0:
            time.sleep(ahead)

    def finish(self, trajectory: Any) -> None:
        """Keep the viewer until Enter on a terminal, then stop its server."""
        try:
            if trajectory is not None and sys.stdin.isatty():
                input("run done; press Enter to stop the viewer ")
        except (KeyboardInterrupt, EOFError):
            pass
        finally:
            self.viewer.close()


def _impact_lyapunov(built: BuiltExperiment, trajectory: Any) -> Any:
    """V(t_si⁺) of eq. (21) per impact for the figures (repetitive controller, single run)."""
    cfg = built.experiment.config.controller
    if built.reference is None or cfg.type != "repetitive" or np.ndim(trajectory.q) != 2:
        return None
    from impactpb.analysis import lyapunov_at_impacts

    return lyapunov_at_impacts(built.robot, trajectory, built.reference,
                               cfg.kp, cfg.kv, cfg.alpha)


def _write_figures(built: BuiltExperiment, trajectory: Any, out_dir: Path) -> list[str]:
    from impactpb.outputs import FIGURES_DIR
    from impactpb.viz import write_figures

    try:
        paths = write_figures(
            trajectory, built.robot, built.surface, out_dir,
            reference=built.reference, lyapunov=_impact_lyapunov(built, trajectory),
        )
    except (ImportError, OSError, ValueError, RuntimeError, ImpactPBError) as err:
        print(f"warning: figures not written: {type(err).__name__}: {err}", file=sys.stderr)
        return []
    return [f"{FIGURES_DIR}/ ({len(paths)} png)"]


def _write_html(built: BuiltExperiment, trajectory: Any, out_dir: Path) -> list[str]:
    from impactpb.outputs import SCENE_FILE
    from impactpb.viz import write_scene_html

    path = out_dir / SCENE_FILE
    q_d = np.asarray(trajectory.q_d)
    write_scene_html(
        path, built.robot, built.surface, np.asarray(trajectory.t), np.asarray(trajectory.q),
        q_d=q_d if np.all(np.isfinite(q_d)) else None,
        impact_t=np.asarray(trajectory.impact_t),
    )
    size = path.stat().st_size / 1e6
    return [f"{SCENE_FILE} ({size:.1f} MB)"]


def _summary(exp: Experiment, metrics: dict[str, Any], out_dir: Path, written: list[str]) -> None:
    def num(x: Any, unit: str, spec: str = ".3g") -> str:
        return "n/a" if x is None else f"{x:{spec}} {unit}"

    print(f"{exp.name}: {metrics.get('simulated_time', 0.0):.3g} s simulated in "
          f"{num(metrics.get('wall_time'), 's')} wall time ({metrics.get('steps')} steps)")
    if metrics.get("batch_size", 1) == 1:
        final = metrics.get("final_error")
        print(f"  impacts: {metrics.get('impacts')}, final |dq| max "
              f"{num(final and final.get('max_abs_dq'), 'rad')}, max |dq| over the last 5 s "
              f"{num(metrics.get('max_abs_dq_last_5s'), 'rad')}, min f "
              f"{num(metrics.get('min_signed_distance'), 'm')}")
    else:
        w = metrics.get("worst", {})
        print(f"  batch of {metrics['batch_size']}: impacts per robot {w.get('impacts_min')} to "
              f"{w.get('impacts_max')}, worst max |dq| over the last 5 s "
              f"{num(w.get('max_abs_dq_last_5s'), 'rad')}, min f "
              f"{num(w.get('min_signed_distance'), 'm')}")
    print(f"  outputs: {out_dir}/ ({', '.join(written)})")


def _cmd_configs(args: argparse.Namespace) -> int:
    from impactpb import shipped
    from impactpb.config import read_config_file

    rows = []
    for name in shipped.shipped_configs():
        path = shipped.config_path(name)
        try:
            raw, _ = read_config_file(path)
        except InputError as err:  # a shipped file should never fail; say so, keep listing
            rows.append((name, f"(unreadable: {err})", "", ""))
            continue
        robot, surface, controller = (_section(raw, key)
                                      for key in ("robot", "surface", "controller"))
        urdf = robot.get("urdf")
        arm = Path(str(urdf)).stem if urdf else str(robot.get("example_robot_data", "?"))
        rows.append((name, arm, str(surface.get("type", "?")), str(controller.get("type", "?"))))
    width = max((len(r[0]) for r in rows), default=4)
    arm_width = max((len(r[1]) for r in rows), default=5)
    print(f"{'name':<{width}}  {'robot':<{arm_width}}  {'surface':<12}  controller")
    for name, arm, surface_type, controller_type in rows:
        print(f"{name:<{width}}  {arm:<{arm_width}}  {surface_type:<12}  {controller_type}")
    print()
    print(f"in {shipped.config_path(rows[0][0]).parent}" if rows else "no shipped configs")
    print("run one by name: impactpb run NAME (a file of that name, if any, wins)")
    return EXIT_OK


def _section(raw: dict[str, Any], key: str) -> dict[str, Any]:
    """``raw[key]`` when it is a mapping, else an empty one (a listing never fails on it)."""
    value = raw.get(key)
    return value if isinstance(value, dict) else {}


def _cmd_robots(args: argparse.Namespace) -> int:
    from impactpb.robot import Robot

    infos = Robot.available_example_robots()
    width = max((len(i.name) for i in infos), default=4)
    print(f"{'name':<{width}}   n  default tip frame        description")
    for info in infos:
        print(f"{info.name:<{width}}  {info.n:>2}  {info.tip_frame:<23}  {info.description}")
    print()
    print("tip frames usable with robot.tip_frame (frames that move with the arm):")
    for info in infos:
        print(f"  {info.name}: {', '.join(info.frames)}")
    return EXIT_OK


def _cmd_view(args: argparse.Namespace) -> int:
    from impactpb.outputs import load_run
    from impactpb.viz import LiveViewer

    if not args.speed > 0 or not np.isfinite(args.speed):
        raise InputError(f"--speed: expected a positive number, got {args.speed}")
    if not args.delay >= 0:
        raise InputError(f"--delay: expected a number >= 0, got {args.delay}")
    record = load_run(args.run_dir)
    robot = record.experiment.build_robot()
    surface = record.experiment.build_surface()
    traj = record.trajectory
    q = np.asarray(traj.q)
    q_d = np.asarray(traj.q_d)
    batch = q.shape[0] if q.ndim == 3 else 1
    interactive = sys.stdin.isatty()
    # SIGTERM ends the replay like Ctrl-C, so that the viewer stops its meshcat server
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return _view(args, robot, surface, traj, q, q_d, batch, interactive, LiveViewer)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _view(args: argparse.Namespace, robot: Any, surface: Any, traj: Any, q: Any, q_d: Any,
          batch: int, interactive: bool, viewer_type: Any) -> int:
    terminated = False
    with viewer_type(robot, surface, n_robots=batch) as viewer:
        print(f"meshcat viewer: {viewer.url}", flush=True)
        time.sleep(args.delay)  # time to open the page before the replay starts
        try:
            while True:
                viewer.replay(
                    np.asarray(traj.t), q, speed=args.speed,
                    q_d=q_d if np.all(np.isfinite(q_d)) else None,
                    impacts=np.asarray(traj.impact_q),
                )
                if not args.loop:
                    break
            if interactive:
                input("replay done; press Enter to stop the viewer ")
        except (KeyboardInterrupt, EOFError) as err:
            terminated = isinstance(err, Terminated)
    return 143 if terminated else EXIT_OK


# ================================================================================= main


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``impactpb`` command line.

    Args:
        argv: Arguments without the program name; default ``sys.argv[1:]``.

    Returns:
        The exit code: 0 ok, 1 simulation failure or internal error, 2 bad input.
    """
    args_list = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args_list
    parser = build_parser()
    try:
        args = parser.parse_args(args_list)
    except InputError as err:
        _err(str(err))
        return EXIT_BAD_INPUT
    except SystemExit as exc:  # --help, --version
        return int(exc.code) if isinstance(exc.code, int) else EXIT_OK
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        _err("a command is required (run, check, configs, robots, view)")
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args))
    except InputError as err:
        if debug:
            traceback.print_exc()
        _err(str(err))
        return EXIT_BAD_INPUT
    except ImpactPBError as err:
        if debug:
            traceback.print_exc()
        _err(str(err))
        return EXIT_FAILURE
    except KeyboardInterrupt as err:
        _err("interrupted")
        return 143 if isinstance(err, Terminated) else 130
    except BrokenPipeError:  # the reader went away (``impactpb configs | head``): not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - Python flushes stdout at exit
        return 0
    except Exception as err:  # a bug: say so in one line, full traceback with --debug
        if debug:
            traceback.print_exc()
        _err(f"internal error: {type(err).__name__}: {err} (rerun with --debug for the "
             "traceback, and please report it)")
        return EXIT_FAILURE
