"""The paper's 2-link arm (Section V) in closed form: the oracle of the robot tests."""

from __future__ import annotations

import numpy as np

from impactpb.robot import Robot

# Paper, Section V
M1, M2, L1, L2, LG1, LG2, I1, I2 = 3.0, 2.0, 0.3, 0.25, 0.13, 0.1, 0.01, 0.005
G0 = 9.81


def paper_mass_matrix(q: np.ndarray) -> np.ndarray:
    c2 = np.cos(q[1])
    m11 = I1 + I2 + M1 * LG1**2 + M2 * (L1**2 + LG2**2 + 2 * L1 * LG2 * c2)
    m12 = I2 + M2 * (LG2**2 + L1 * LG2 * c2)
    m22 = I2 + M2 * LG2**2
    return np.array([[m11, m12], [m12, m22]])


def paper_tip(q: np.ndarray) -> np.ndarray:
    return np.array(
        [
            L1 * np.cos(q[0]) + L2 * np.cos(q[0] + q[1]),
            L1 * np.sin(q[0]) + L2 * np.sin(q[0] + q[1]),
            0.0,
        ]
    )


def paper_gravity(q: np.ndarray) -> np.ndarray:
    # gravity (0, -g, 0): PE = g (m1 lg1 sin q1 + m2 (l1 sin q1 + lg2 sin(q1 + q2)))
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    return G0 * np.array([(M1 * LG1 + M2 * L1) * c1 + M2 * LG2 * c12, M2 * LG2 * c12])


def paper_coriolis(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    h = M2 * L1 * LG2 * np.sin(q[1])
    return np.array([-h * (2 * v[0] * v[1] + v[1] ** 2), h * v[0] ** 2])


def random_configs(robot: Robot, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.lower_limits), robot.lower_limits, -np.pi)
    hi = np.where(np.isfinite(robot.upper_limits), robot.upper_limits, np.pi)
    return rng.uniform(lo, hi, size=(count, robot.n))
