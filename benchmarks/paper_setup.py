"""The paper experiment of Uemura & Kawamura, Section V, as plain numbers for the benchmark.

Shared by the Pinocchio floor (:mod:`aba_floor`), the MuJoCo baseline
(:mod:`mujoco_baseline`) and our simulator (:mod:`bench_sim`), so the three measure the
same arm, wall, gains, initial errors and reference. Uses Pinocchio only (not impactpb), so
the floor and the MuJoCo baseline run even while impactpb's simulator is being written.

The reference is the paper's cubic (eqs. (8)-(14)): ``q_r(0) = q_r(Td) = q_impact`` on the
wall, ``q̇_r(Td) = v_pre`` (from the desired tip velocity at impact) and
``q̇_r(0) = v_post = Φ(q_impact) v_pre`` (``Φ̂`` exact, eq. (6)). The impact configuration
is the elbow-down solution (seed ``Q_SEED``): with the other elbow, link 1 would pass
through the wall.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

ROOT = Path(__file__).resolve().parents[1]
URDF_2LINK = ROOT / "robots" / "uemura_2link.urdf"
TIP_FRAME = "tip"
GRAVITY = (0.0, -9.81, 0.0)  # [m/s^2], in the arm's plane (the paper's setting)

WALL_POINT = (-0.2, 0.0, 0.0)  # [m]  f_wall(x) = x + 0.2
WALL_NORMAL = (1.0, 0.0, 0.0)
RESTITUTION = 0.5

KV = (5.0, 2.0)  # [N·m·s/rad]  k_v1, k_v2 of the paper
KP = (25.0, 4.0)  # [N·m/rad]    k_p1, k_p2
ALPHA = 5.0  # repetitive controller, eq. (32)
BETA = 1.0
DQ0 = (0.2 * np.pi, 0.2 * np.pi)  # [rad]    Δq(0)
DDQ0 = (np.pi, 2.0 * np.pi)  # [rad/s]  Δq̇(0)

IMPACT_POINT = (-0.2, -0.3, 0.0)  # [m]
IMPACT_VELOCITY = (-0.6, 0.0, 0.0)  # [m/s], into the wall
PERIOD = 1.0  # Td [s]
OVERRUN = 0.3  # Ts [s]
Q_SEED = (-1.4, -1.7)  # [rad], elbow-down

DURATION = 20.0  # [s] simulated, case (a)
CONTROL_RATE = 1000.0  # [Hz]
DT = 1.0 / CONTROL_RATE  # [s]


def load_2link() -> pin.Model:
    """The paper's arm as a Pinocchio model with the paper's gravity."""
    model = pin.buildModelFromUrdf(str(URDF_2LINK))
    model.gravity.linear = np.array(GRAVITY)
    return model


@dataclass(frozen=True)
class CubicParams:
    """Boundary values of the paper's cubic reference (eqs. (8)-(14)).

    Attributes:
        q_impact: ``q_r(0) = q_r(Td)`` on the wall [rad].
        v_post: ``q̇_r(0)`` [rad/s].
        v_pre: ``q̇_r(Td)`` [rad/s].
        period: ``Td`` [s].
        overrun: ``Ts`` [s].
    """

    q_impact: FloatArray
    v_post: FloatArray
    v_pre: FloatArray
    period: float
    overrun: float

    def coefficients(self) -> FloatArray:
        """``(4, n)`` coefficients ``c0..c3`` of ``q_r(s) = Σ c_k s^k`` on ``[0, Td + Ts]``."""
        td = self.period
        # q(Td) = q(0): v0 Td + a2 Td² + a3 Td³ = 0;  q̇(Td) = v_pre: v0 + 2 a2 Td + 3 a3 Td² = v1
        v0, v1 = self.v_post, self.v_pre
        a3 = (v1 + v0) / td**2
        a2 = -(v0 + a3 * td**2) / td
        return np.stack([self.q_impact, v0, a2, a3])


def _tip(model: pin.Model, data: pin.Data, frame: int, q: FloatArray) -> FloatArray:
    pin.forwardKinematics(model, data, q)
    return np.array(pin.updateFramePlacement(model, data, frame).translation)


def _jac(model: pin.Model, data: pin.Data, frame: int, q: FloatArray) -> FloatArray:
    jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
    return np.array(jac[:3])


def paper_reference(model: pin.Model) -> CubicParams:
    """IK of the impact point, ``v_pre`` from the tip velocity, ``v_post = Φ v_pre`` (eq. (6))."""
    data = model.createData()
    frame = model.getFrameId(TIP_FRAME)
    target = np.array(IMPACT_POINT)
    q = np.array(Q_SEED, dtype=float)
    for _ in range(50):  # Newton on the planar (x, y) tip position
        err = _tip(model, data, frame, q) - target
        if np.linalg.norm(err) < 1e-13:
            break
        q -= np.linalg.solve(_jac(model, data, frame, q)[:2], err[:2])
    jac = _jac(model, data, frame, q)
    v_pre = np.linalg.solve(jac[:2], np.array(IMPACT_VELOCITY)[:2])
    jn = np.array(WALL_NORMAL) @ jac  # Jn = nᵀ J
    minv = np.linalg.inv(pin.crba(model, data, q))
    minv_jn = minv @ jn
    phi = np.eye(model.nv) - (1.0 + RESTITUTION) * np.outer(minv_jn, jn) / (jn @ minv_jn)
    return CubicParams(q.copy(), phi @ v_pre, v_pre, PERIOD, OVERRUN)


def initial_state(params: CubicParams) -> tuple[FloatArray, FloatArray]:
    """``q(0) = q_r(0) + Δq(0)``, ``q̇(0) = q̇_r(0) + Δq̇(0)`` with the paper's errors."""
    return params.q_impact + np.array(DQ0), params.v_post + np.array(DDQ0)
