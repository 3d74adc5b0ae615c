"""Tests of the reference conditions: free-flight checks, c_v (14) and c_wmax (13)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import ArrayLike

from impactpb.errors import ReferenceDesignError
from impactpb.reference import (
    CubicImpactReference,
    DesignedReference,
    check_distance_profile,
    design_cubic_reference,
    distance_and_gradient,
    distance_condition_constant,
    project_onto_surface,
    velocity_condition_constant,
)
from impactpb.robot import Robot
from impactpb.surfaces import Inverted, Plane, Sphere

WALL = Plane(point=(-0.2, 0.0, 0.0), normal=(1.0, 0.0, 0.0))
L1, L2 = 0.3, 0.25  # link lengths of robots/uemura_2link.urdf [m]


def _paper(robot: Robot, **changes: object) -> DesignedReference:
    kwargs: dict[str, object] = {
        "impact_point": (-0.2, -0.3, 0.0), "impact_velocity": (-0.7, 0.0, 0.0),
        "period": 1.0, "overrun": 0.3, "q_seed": (-1.4, -1.9), "restitution": 0.5,
    }
    kwargs.update(changes)
    return design_cubic_reference(robot, WALL, **kwargs)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def designs(paper_robot: Robot) -> list[DesignedReference]:
    return [
        _paper(paper_robot),  # elbow on the free side (the paper config)
        _paper(paper_robot, impact_point=(-0.2, -0.25, 0.0), q_seed=(-2.5, 1.5),
               impact_velocity=(-0.6, 0.1, 0.0)),
    ]


class Quadratic:
    """Constant-acceleration reference q_ri(t) = c_a (t − t0)² + c_s (t − t0) + c_p."""

    def __init__(self, c_a: float, c_s: float, c_p: float, period: float, overrun: float,
                 t0: float = 0.0, n: int = 2) -> None:
        self.n, self.period, self.overrun = n, period, overrun
        self.c_a, self.c_s, self.c_p, self.t0 = c_a, c_s, c_p, t0

    def evaluate(self, s: float | ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(s, dtype=float) - self.t0
        ones = np.ones(self.n)
        q = np.multiply.outer(self.c_a * t**2 + self.c_s * t + self.c_p, ones)
        v = np.multiply.outer(2 * self.c_a * t + self.c_s, ones)
        a = np.multiply.outer(2 * self.c_a + 0 * t, ones)
        return q, v, a


# ----------------------------------------------------------------------------- c_v (14)


def test_c_v_constant_acceleration_matches_paper_example() -> None:
    c_a, c_s, td, ts = 0.8, 1.5, 1.0, 0.3
    # ratio(t) = 2 c_a / (c_a (t + Td) + c_s): sup at t -> Td - Ts
    c_v = velocity_condition_constant(Quadratic(c_a, c_s, 0.2, td, ts))
    assert c_v.value == pytest.approx(2 * c_a / (c_a * (2 * td - ts) + c_s), rel=1e-12)
    assert c_v.phase == pytest.approx(td - ts, abs=1e-12)
    assert c_v.value <= 2 * c_a / c_s  # the paper's c_v = 2 c_a / c_s is a valid constant
    # with the time origin where (t + Td) -> 0 at the window's start, it is attained exactly
    shifted = Quadratic(c_a, c_s, 0.2, td, ts, t0=td - ts / 2)
    assert velocity_condition_constant(shifted).value == pytest.approx(2 * c_a / c_s, rel=1e-12)


def test_c_v_of_cubic_matches_brute_force(designs: list[DesignedReference]) -> None:
    for d in designs:
        ref = d.reference
        td, ts = ref.period, ref.overrun
        t = np.linspace(td - ts, td + ts, 400_001)
        t = t[np.abs(t - td) > 1e-7]
        q, v, _ = ref.evaluate(t)
        q_t, v_t, _ = ref.evaluate(td)
        brute = np.max(np.linalg.norm(v - v_t, axis=1) / np.linalg.norm(q - q_t, axis=1))
        assert d.c_v == pytest.approx(brute, rel=1e-7)
        assert d.c_v >= brute * (1 - 1e-12)


def test_c_v_includes_limit_at_td_and_is_inf_for_long_overrun() -> None:
    ref = CubicImpactReference([0.0], [1.0], [1.0], 1.0, 1.2)  # Ts > Td: t = 0 in window
    assert math.isinf(velocity_condition_constant(ref).value)
    # a short window sees the t -> Td limit |q̈_r(Td)| / |q̇_r(Td)|
    ref = CubicImpactReference([0.0, 1.0], [1.0, -2.0], [-1.0, 0.5], 1.0, 1e-5)
    c_v = velocity_condition_constant(ref)
    _, v_t, a_t = ref.evaluate(1.0)
    assert c_v.value == pytest.approx(np.linalg.norm(a_t) / np.linalg.norm(v_t), rel=1e-4)


# ----------------------------------------------------------------------------- c_wmax (13)


def _surface_configurations(points: int) -> np.ndarray:
    """Every q with x(q) = -0.2 for the 2-link arm (analytic, all branches in [-3π, 3π]²)."""
    q2 = np.linspace(-math.pi, math.pi, points)
    z = L1 + L2 * np.exp(1j * q2)  # x = Re(z e^{i q1}) = |z| cos(q1 + arg z)
    reach = np.abs(z) >= 0.2
    q2, amp, phase = q2[reach], np.abs(z[reach]), np.angle(z[reach])
    out = []
    for sign in (1.0, -1.0):
        q1 = -phase + sign * np.arccos(-0.2 / amp)
        for k1 in (-1, 0, 1):
            for k2 in (-1, 0, 1):
                out.append(np.stack([q1 + 2 * math.pi * k1, q2 + 2 * math.pi * k2], axis=1))
    return np.concatenate(out)


def test_c_wmax_matches_global_brute_force(
    paper_robot: Robot, designs: list[DesignedReference]
) -> None:
    q_f = _surface_configurations(40_001)
    assert np.max(np.abs(WALL.distance(paper_robot.tip_position(q_f[::997])))) < 1e-12
    for d in designs:
        ref = d.reference
        td, ts = ref.period, ref.overrun
        q_a = ref.evaluate(td)[0]
        num = np.linalg.norm(q_f - q_a, axis=1)
        brute = 1.0
        for t in np.linspace(td - ts, td + ts, 61):  # the estimator's phases
            if abs(t - td) < 1e-9:
                continue
            brute = max(brute, float(np.max(num / np.linalg.norm(q_f - ref.evaluate(t)[0],
                                                                  axis=1))))
        assert d.c_wmax == pytest.approx(brute, rel=1e-6)


def test_c_wmax_bounds_and_limit(paper_robot: Robot, designs: list[DesignedReference]) -> None:
    for d in designs:
        ref = d.reference
        q_a, v_a, _ = ref.evaluate(ref.period)
        _, g = distance_and_gradient(paper_robot, WALL, q_a[None, :])
        limit = np.linalg.norm(v_a) / abs(g[0] @ v_a / np.linalg.norm(g[0]))
        assert d.c_wmax >= max(1.0, limit) - 1e-12
        # a short window only sees the t -> Td limit (first-order analysis)
        short = CubicImpactReference(q_a, ref.v_post, ref.v_pre, ref.period, 1e-5)
        c = distance_condition_constant(paper_robot, WALL, short, times=11, samples=8)
        assert c.value == pytest.approx(max(limit, 1.0), rel=1e-4)


def test_project_onto_surface(paper_robot: Robot) -> None:
    rng = np.random.default_rng(1)
    q = rng.uniform(-math.pi, math.pi, size=(50, 2))
    f0 = WALL.distance(paper_robot.tip_position(q))
    q_p, ok = project_onto_surface(paper_robot, WALL, q)
    assert ok.mean() > 0.9  # a few start where the wall is out of reach of the gradient
    f = WALL.distance(paper_robot.tip_position(q_p))
    assert np.all(np.abs(f[ok]) <= 1e-12)
    # the projection is local: no farther than a bounded multiple of the start's distance
    move = np.linalg.norm(q_p - q, axis=1)[ok]
    assert np.all(move <= 10 * np.abs(f0[ok]) / 0.05 + 1e-9)


# ------------------------------------------------------------------------ distance profile


def test_profile_fields(paper_robot: Robot, designs: list[DesignedReference]) -> None:
    d = designs[0]
    p = check_distance_profile(paper_robot, WALL, d.reference, 2000)
    assert p.rate_start == pytest.approx(0.35, abs=1e-12)  # e · 0.7 m/s leaving the wall
    assert p.rate_impact == pytest.approx(-0.7, abs=1e-12)
    assert 0 < p.max_travel_phase < d.reference.period
    assert p.min_free > 0 > p.max_inside


def test_tangent_start_needs_curving_away(
    paper_robot: Robot, designs: list[DesignedReference]
) -> None:
    d = designs[0]
    # e_hat = 0: the reference starts tangent to the wall and curves away (accepted)
    tangent = _paper(paper_robot, phi_hat={"restitution": 0.0})
    assert abs(tangent.normal_exit_speed) < 1e-12 and tangent.max_travel > 0.1
    # on a concave cavity, a tangent start slides into the wall: rejected
    g = paper_robot.tip_jacobian(d.q_impact)[0]
    t_hat = np.array([-g[1], g[0]]) / np.linalg.norm(g)
    ref = CubicImpactReference(d.q_impact, 2.0 * t_hat, d.v_pre, 1.0, 0.3)
    cavity = Inverted(Sphere(center=(-0.1, -0.3, 0.0), radius=0.1))
    with pytest.raises(ReferenceDesignError, match=r"does not leave the surface after the impact"):
        check_distance_profile(paper_robot, cavity, ref, 2000)


def test_reference_must_hit_at_td(paper_robot: Robot, designs: list[DesignedReference]) -> None:
    d = designs[0]
    ref = CubicImpactReference(d.q_impact, d.v_post, -d.v_pre, 1.0, 0.3)  # leaves at Td
    with pytest.raises(ReferenceDesignError, match=r"does not hit the surface at Td = 1 s"):
        check_distance_profile(paper_robot, WALL, ref, 2000)
