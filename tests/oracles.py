"""Slow, independent numpy references of the compiled step (``impactpb.sim.kernel``).

- :func:`rk4_step`: one classical RK4 step of ``q̈ = ABA(q, q̇, τ − D q̇)``, the kernel's step
  when D = 0.
- :func:`etdrk4_step`: the kernel's step when D ≠ 0, ETDRK4 (Cox & Matthews 2002) on the
  full state y = (q, q̇) with ``A = [[0, I], [0, −M(q0)⁻¹ D]]`` as a dense 2n × 2n matrix:
  no modal decomposition, the φ-functions of ``hA`` and ``hA/2`` from ``scipy.linalg.expm``
  of an augmented block matrix (:func:`phi_functions`), the nonlinearity from ``pin.aba``.
- :func:`fine_rk4`: plain explicit RK4 with the damping inside the acceleration
  ``q̈ = ABA(q, q̇, τ − D q̇)``, the accuracy reference at tiny steps.

All work on one state, (n,) arrays, with a private ``pin.Data``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.linalg import expm

from impactpb.robot import Robot


def mass_matrix(robot: Robot, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
    """M(q) by CRBA, both triangles."""
    data = robot.model.createData() if data is None else data
    m = np.array(pin.crba(robot.model, data, np.asarray(q, dtype=float)))
    return np.triu(m) + np.triu(m, 1).T


def phi_functions(z: np.ndarray) -> list[np.ndarray]:
    """[φ0(Z), φ1(Z), φ2(Z), φ3(Z)] of a square matrix Z.

    The exponential of ``[[Z, I, 0, 0], [0, 0, I, 0], [0, 0, 0, I], [0, 0, 0, 0]]`` has the
    first block row ``[e^Z, φ1(Z), φ2(Z), φ3(Z)]``, φ(k+1)(Z) = ∫₀¹ e^((1−s)Z) s^k/k! ds.
    """
    m = z.shape[0]
    big = np.zeros((4 * m, 4 * m))
    big[:m, :m] = z
    for k in range(3):
        big[k * m:(k + 1) * m, (k + 1) * m:(k + 2) * m] = np.eye(m)
    top = expm(big)[:m]
    return [top[:, k * m:(k + 1) * m] for k in range(4)]


def rk4_step(
    robot: Robot, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """One classical RK4 step of q̇ = v, q̈ = ABA(q, v, τ − D v)."""
    return fine_rk4(robot, q, v, tau, duration=h, h=h)


def etdrk4_step(
    robot: Robot, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """One ETDRK4 step (Cox–Matthews) of y' = A y + N(y), A frozen at the start state.

    ``A = [[0, I], [0, L0]]``, ``L0 = −M(q0)⁻¹ D``, ``N(y) = (0, ABA(q, v, τ − D v) − L0 v)``.
    """
    model = robot.model
    data = model.createData()
    n = robot.n
    d = np.asarray(robot.damping, dtype=float)
    tau = np.asarray(tau, dtype=float)
    q = np.asarray(q, dtype=float)
    y = np.concatenate([q, np.asarray(v, dtype=float)])
    l0 = -np.linalg.solve(mass_matrix(robot, q), np.diag(d))
    a = np.block([[np.zeros((n, n)), np.eye(n)], [np.zeros((n, n)), l0]])

    def nonlinear(yy: np.ndarray) -> np.ndarray:
        qq, vv = yy[:n], yy[n:]
        acc = np.array(pin.aba(model, data, qq, vv, tau - d * vv))
        return np.concatenate([np.zeros(n), acc - l0 @ vv])

    e2, p1_2, _, _ = phi_functions(0.5 * h * a)
    e, p1, p2, p3 = phi_functions(h * a)
    nn = nonlinear(y)
    ya = e2 @ y + 0.5 * h * p1_2 @ nn
    na = nonlinear(ya)
    yb = e2 @ y + 0.5 * h * p1_2 @ na
    nb = nonlinear(yb)
    yc = e2 @ ya + 0.5 * h * p1_2 @ (2.0 * nb - nn)
    nc = nonlinear(yc)
    y1 = e @ y + h * ((p1 - 3.0 * p2 + 4.0 * p3) @ nn + 2.0 * (p2 - 2.0 * p3) @ (na + nb)
                      + (4.0 * p3 - p2) @ nc)
    return y1[:n], y1[n:]


def fine_rk4(
    robot: Robot, q: np.ndarray, v: np.ndarray, tau: np.ndarray, duration: float, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """Plain explicit RK4 of q̈ = ABA(q, q̇, τ − D q̇) over ``duration`` in steps of ``h``."""
    model = robot.model
    data = model.createData()
    aba = pin.aba
    d = np.asarray(robot.damping, dtype=float)
    tau = np.asarray(tau, dtype=float)
    q = np.array(q, dtype=float)
    v = np.array(v, dtype=float)
    h2, h6 = 0.5 * h, h / 6.0
    for _ in range(int(round(duration / h))):
        a1 = aba(model, data, q, v, tau - d * v)
        v2 = v + h2 * a1
        a2 = aba(model, data, q + h2 * v, v2, tau - d * v2)
        v3 = v + h2 * a2
        a3 = aba(model, data, q + h2 * v2, v3, tau - d * v3)
        v4 = v + h * a3
        a4 = aba(model, data, q + h * v3, v4, tau - d * v4)
        q = q + h6 * (v + 2.0 * v2 + 2.0 * v3 + v4)
        v = v + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q, v
