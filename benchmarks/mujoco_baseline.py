"""MuJoCo Python-loop baseline: the paper's 2-link arm, a wall, the PD of eq. (20) at 1 kHz.

How the MuJoCo model is made to match the URDF (checked by :func:`check_model`):

- The shipped URDF ``robots/uemura_2link.urdf`` is loaded by MuJoCo's own URDF importer
  (``mujoco.MjSpec.from_string``) after inserting a ``<mujoco><compiler .../></mujoco>``
  extension element: ``fusestatic="false"`` (keep the massless ``tip`` body),
  ``inertiafromgeom="false"`` and ``balanceinertia="false"`` (use the URDF ``<inertial>``
  exactly), ``discardvisual="true"`` (the URDF has visuals only; they must not collide).
- The spec is then edited: a collision sphere of radius ``TIP_RADIUS`` (massless: inertia
  from geoms is off) on the ``tip`` body, and a plane in the world at
  ``x = -0.2 - TIP_RADIUS`` with normal ``+x``, so the contact starts when the tip point
  reaches ``f_wall = x + 0.2 = 0``. Joint limits are disabled (the paper's model and
  impactpb have none in the dynamics); joint damping and armature are 0 (as in the URDF).
  Gravity ``(0, -9.81, 0)``, timestep 1 ms, integrator RK4 or Euler.
- The check compares body masses, COM positions and principal inertias with the URDF, and
  ``M(q)`` (``mj_fullM``) and the bias forces (``qfrc_bias``) with Pinocchio's
  ``crba`` / ``rnea(q, v, 0)`` at random states.

MuJoCo's contact is soft (``solref``), not Newton's restitution, so the motion differs
from ours after the first impact; this is a cost baseline, not an accuracy oracle.

The control loop is what a user would write: every 1 ms, read ``qpos``/``qvel``, evaluate
the cubic reference at the phase ``s`` (restarted when the tip touches the wall, eq. (8)),
write ``qfrc_applied = −Kv(q̇ − q̇_d) − Kp(q − q_d)`` and call ``mj_step`` once.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import paper_setup as paper
import pinocchio as pin
from timing import SEGMENT_STEPS

TIP_RADIUS = 0.01  # [m]
_COMPILER = (
    '<mujoco><compiler angle="radian" fusestatic="false" inertiafromgeom="false" '
    'balanceinertia="false" discardvisual="true" autolimits="true"/></mujoco>'
)
INTEGRATORS = {"rk4": mujoco.mjtIntegrator.mjINT_RK4, "euler": mujoco.mjtIntegrator.mjINT_EULER}


def urdf_with_extension(urdf_path: Path) -> str:
    """The URDF text with MuJoCo's ``<mujoco><compiler/></mujoco>`` element inserted."""
    text = urdf_path.read_text()
    head, sep, tail = text.partition("<robot")
    close = tail.index(">") + 1
    return head + sep + tail[:close] + _COMPILER + tail[close:]


def build_model(
    urdf_path: Path = paper.URDF_2LINK,
    integrator: str = "rk4",
    timestep: float = paper.DT,
    wall_x: float = paper.WALL_POINT[0],
) -> mujoco.MjModel:
    """The 2-link arm from its URDF with a tip sphere and a wall plane (see module doc)."""
    spec = mujoco.MjSpec.from_string(urdf_with_extension(urdf_path))
    spec.option.gravity = np.array(paper.GRAVITY)
    spec.option.timestep = timestep
    spec.option.integrator = INTEGRATORS[integrator]
    for joint in spec.joints:
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        joint.damping = np.zeros(3)
        joint.armature = 0.0
    tip = spec.body(paper.TIP_FRAME)
    tip.add_geom(
        name="tip_sphere",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[TIP_RADIUS, 0.0, 0.0],
        contype=1,
        conaffinity=1,
    )
    # plane normal = its local z axis, turned onto +x; shifted so the tip *point* touches x=wall_x
    spec.worldbody.add_geom(
        name="wall",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[1.0, 1.0, 0.01],
        pos=[wall_x - TIP_RADIUS, 0.0, 0.0],
        quat=[np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0],
        contype=1,
        conaffinity=1,
    )
    return spec.compile()


def _principal(inertia: np.ndarray) -> np.ndarray:
    return np.sort(np.linalg.eigvalsh(inertia))


def check_model(model: mujoco.MjModel, samples: int = 20, seed: int = 0) -> dict[str, Any]:
    """Compare the MuJoCo model with Pinocchio's model of the same URDF.

    Returns max absolute differences: body masses [kg], COM offsets [m], principal
    inertias [kg·m²], ``M(q)`` and bias forces ``C(q, q̇)q̇ + g(q)`` [N·m], plus the wall
    plane's normal and the tip sphere's body.
    """
    pm = paper.load_2link()
    pd = pm.createData()
    out: dict[str, Any] = {"mass": 0.0, "com": 0.0, "inertia": 0.0}
    for name in ("link1", "link2"):
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        joint = pm.frames[pm.getFrameId(name)].parentJoint
        inert = pm.inertias[joint]
        out["mass"] = max(out["mass"], abs(model.body_mass[body] - inert.mass))
        out["com"] = max(out["com"], float(np.max(np.abs(model.body_ipos[body] - inert.lever))))
        out["inertia"] = max(
            out["inertia"],
            float(np.max(np.abs(np.sort(model.body_inertia[body]) - _principal(inert.inertia)))),
        )
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    err_m = err_b = 0.0
    full = np.zeros((model.nv, model.nv))
    for _ in range(samples):
        q = rng.uniform(-np.pi, np.pi, model.nq)
        v = rng.uniform(-3.0, 3.0, model.nv)
        data.qpos[:] = q
        data.qvel[:] = v
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        err_m = max(err_m, float(np.max(np.abs(full - pin.crba(pm, pd, q)))))
        bias = pin.rnea(pm, pd, q, v, np.zeros(pm.nv))
        err_b = max(err_b, float(np.max(np.abs(data.qfrc_bias - bias))))
    out["mass_matrix"] = err_m
    out["bias_forces"] = err_b
    wall = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wall")
    data.qpos[:] = 0.0
    mujoco.mj_forward(model, data)
    out["wall_normal"] = data.geom_xmat[wall].reshape(3, 3)[:, 2].round(12).tolist()
    out["gravity"] = model.opt.gravity.tolist()
    out["nq"] = int(model.nq)
    return out


@dataclass
class LoopResult:
    """One timed MuJoCo run.

    Attributes:
        wall_s: Wall time of the loop [s].
        steps: ``mj_step`` calls.
        impacts: Contact onsets (0 → ≥ 1 contacts) during the run.
        final_q: Final joint positions [rad] (a sanity check that the run is sane).
        segments: Wall time of every ``SEGMENT_STEPS`` steps [s] (they sum to ``wall_s``).
    """

    wall_s: float
    steps: int
    impacts: int
    final_q: list[float]
    segments: list[float]


def run_pd_loop(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    params: paper.CubicParams,
    steps: int,
    kv: np.ndarray,
    kp: np.ndarray,
) -> LoopResult:
    """The paper experiment with the PD (20) in a Python loop at the model timestep."""
    q0, v0 = paper.initial_state(params)
    mujoco.mj_resetData(model, data)
    data.qpos[:] = q0
    data.qvel[:] = v0
    c0, c1, c2, c3 = params.coefficients()
    d1, d2, d3 = c1, 2.0 * c2, 3.0 * c3
    s_end = params.period + params.overrun
    q_end = ((c3 * s_end + c2) * s_end + c1) * s_end + c0
    zero = np.zeros_like(c0)
    dt = model.opt.timestep
    qpos, qvel, qfrc = data.qpos, data.qvel, data.qfrc_applied
    step = mujoco.mj_step
    s = 0.0
    impacts = 0
    touching = False
    clock = time.perf_counter
    stamps = [clock()]
    for k in range(1, steps + 1):
        if s <= s_end:
            q_d = ((c3 * s + c2) * s + c1) * s + c0
            v_d = (d3 * s + d2) * s + d1
        else:
            q_d, v_d = q_end, zero
        qfrc[:] = -kv * (qvel - v_d) - kp * (qpos - q_d)
        step(model, data)
        s += dt
        now = data.ncon > 0
        if now and not touching:  # eq. (8): a new cycle starts at the impact
            impacts += 1
            s = 0.0
        touching = now
        if k % SEGMENT_STEPS == 0:
            stamps.append(clock())
    if steps % SEGMENT_STEPS:
        stamps.append(clock())
    segments = [b - a for a, b in zip(stamps[:-1], stamps[1:])]
    return LoopResult(stamps[-1] - stamps[0], steps, impacts, data.qpos.tolist(), segments)


class MujocoJob:
    """The PD loop as a timing job (:mod:`timing`): one call = one timed run's windows.

    Attributes:
        integrator: ``"rk4"`` or ``"euler"``.
        steps: ``mj_step`` calls per run.
        last: The latest :class:`LoopResult`.
    """

    def __init__(self, integrator: str, duration: float) -> None:
        """Build the model and run an untimed warm-up of ``min(duration, 1 s)``."""
        self.integrator = integrator
        self.model = build_model(integrator=integrator)
        self.data = mujoco.MjData(self.model)
        self.params = paper.paper_reference(paper.load_2link())
        self.kv, self.kp = np.array(paper.KV), np.array(paper.KP)
        self.steps = int(round(duration * paper.CONTROL_RATE))
        self.last = self._run(min(self.steps, 1000))

    def _run(self, steps: int) -> LoopResult:
        return run_pd_loop(self.model, self.data, self.params, steps, self.kv, self.kp)

    def __call__(self) -> list[list[float]]:
        """One timed run; its windows [s]."""
        self.last = self._run(self.steps)
        return [self.last.segments]


def bench_mujoco(
    duration: float = paper.DURATION,
    repeats: int = 5,
    integrators: tuple[str, ...] = ("rk4", "euler"),
) -> dict[str, Any]:
    """µs per ``mj_step`` of the Python PD loop, per integrator.

    Each integrator: one warm-up run of ``min(duration, 1 s)``, then ``repeats`` full runs;
    ``us_per_step`` is the minimum, ``us_per_step_median`` the median.
    """
    params = paper.paper_reference(paper.load_2link())
    kv, kp = np.array(paper.KV), np.array(paper.KP)
    steps = int(round(duration * paper.CONTROL_RATE))
    out: dict[str, Any] = {"mujoco_version": mujoco.__version__, "duration_s": duration}
    for name in integrators:
        model = build_model(integrator=name)
        data = mujoco.MjData(model)
        run_pd_loop(model, data, params, min(steps, 1000), kv, kp)  # warm-up
        runs = [run_pd_loop(model, data, params, steps, kv, kp) for _ in range(repeats)]
        per_step = [r.wall_s / r.steps * 1e6 for r in runs]
        out[name] = {
            "us_per_step": min(per_step),
            "us_per_step_median": statistics.median(per_step),
            "repeats": repeats,
            "steps": steps,
            "impacts": runs[0].impacts,
            "final_q": runs[0].final_q,
        }
    out["model_check"] = check_model(build_model())
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(bench_mujoco(repeats=3), indent=2))
