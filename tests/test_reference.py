"""Tests of impactpb.reference: the cubic reference (10)-(12) and its design (Section V)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

from impactpb.errors import ConfigError, ReferenceDesignError
from impactpb.impact import impact_map
from impactpb.reference import (
    CubicImpactReference,
    DesignedReference,
    Reference,
    design_cubic_reference,
)
from impactpb.robot import Robot
from impactpb.surfaces import Inverted, Plane, Sphere

WALL = Plane(point=(-0.2, 0.0, 0.0), normal=(1.0, 0.0, 0.0))  # f = x + 0.2 (Section V)
# The paper design used by configs/paper_2link.yaml (module docstring of reference/design.py)
PAPER = {
    "impact_point": (-0.2, -0.3, 0.0),
    "impact_velocity": (-0.7, 0.0, 0.0),
    "period": 1.0,
    "overrun": 0.3,
    "q_seed": (-1.4, -1.9),
    "restitution": 0.5,
}
DQ0 = np.array([0.2 * math.pi, 0.2 * math.pi])  # the paper's initial error Δq(0)


@pytest.fixture(scope="module")
def paper_design(paper_robot: Robot) -> DesignedReference:
    return design_cubic_reference(paper_robot, WALL, **PAPER)  # type: ignore[arg-type]


def _random_cubic(seed: int, n: int = 3) -> CubicImpactReference:
    rng = np.random.default_rng(seed)
    return CubicImpactReference(
        q_impact=rng.normal(size=n),
        v_post=rng.normal(size=n),
        v_pre=rng.normal(size=n),
        period=float(rng.uniform(0.5, 2.0)),
        overrun=float(rng.uniform(0.1, 0.5)),
    )


# ----------------------------------------------------------------------------- the cubic


@pytest.mark.parametrize("seed", range(5))
def test_cubic_end_conditions(seed: int) -> None:
    ref = _random_cubic(seed)
    td = ref.period
    q0, v0, _ = ref.evaluate(0.0)
    qt, vt, _ = ref.evaluate(td)
    np.testing.assert_allclose(q0, ref.q_impact, rtol=0, atol=1e-12)  # eq. (10)
    np.testing.assert_allclose(qt, ref.q_impact, rtol=0, atol=1e-12)  # eq. (10)
    np.testing.assert_allclose(v0, ref.v_post, rtol=0, atol=1e-12)  # eq. (12): Φ̂ v_pre
    np.testing.assert_allclose(vt, ref.v_pre, rtol=0, atol=1e-12)
    assert isinstance(ref, Reference)


@pytest.mark.parametrize("seed", range(3))
def test_cubic_matches_hermite_oracle_through_overrun(seed: int) -> None:
    ref = _random_cubic(seed)
    td, end = ref.period, ref.duration
    oracle = CubicHermiteSpline(
        [0.0, td], np.stack([ref.q_impact, ref.q_impact]), np.stack([ref.v_post, ref.v_pre])
    )
    s = np.linspace(0.0, end, 301)  # includes (Td, Td + Ts]: the same cubic continued
    q, v, a = ref.evaluate(s)
    np.testing.assert_allclose(q, oracle(s, extrapolate=True), rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, oracle(s, 1, extrapolate=True), rtol=0, atol=1e-11)
    np.testing.assert_allclose(a, oracle(s, 2, extrapolate=True), rtol=0, atol=1e-10)


def test_cubic_is_c1_at_td_and_accel_consistent() -> None:
    ref = _random_cubic(7)
    td = ref.period
    h = 1e-6
    q_m, v_m, a_m = ref.evaluate(td - h)
    q_p, v_p, a_p = ref.evaluate(td + h)
    np.testing.assert_allclose(q_p - q_m, 2 * h * ref.v_pre, rtol=0, atol=1e-10)
    np.testing.assert_allclose(v_p - v_m, 2 * h * ref.evaluate(td)[2], rtol=0, atol=1e-10)
    np.testing.assert_allclose(a_p, a_m, rtol=0, atol=1e-4)
    # q̈ is the derivative of q̇ (central difference at an interior point)
    s = 0.37 * td
    dv = (ref.evaluate(s + h)[1] - ref.evaluate(s - h)[1]) / (2 * h)
    np.testing.assert_allclose(dv, ref.evaluate(s)[2], rtol=1e-7, atol=1e-7)


def test_vectorised_equals_scalar_and_hold_beyond_overrun() -> None:
    ref = _random_cubic(3, n=2)
    end = ref.duration
    s = np.array([0.0, 0.1, ref.period, end - 1e-9, end, end + 1e-9, end + 5.0])
    q, v, a = ref.evaluate(s)
    assert q.shape == v.shape == a.shape == (s.size, 2)
    for i, si in enumerate(s):
        qs, vs, as_ = ref.evaluate(float(si))
        assert qs.shape == (2,)
        np.testing.assert_allclose(q[i], qs, rtol=0, atol=1e-14)
        np.testing.assert_allclose(v[i], vs, rtol=0, atol=1e-13)
        np.testing.assert_allclose(a[i], as_, rtol=0, atol=1e-13)
        q1, v1, a1 = ref.evaluate(np.array([si]))  # the (1,) fast path
        assert q1.shape == (1, 2)
        np.testing.assert_allclose(q1[0], qs, rtol=0, atol=1e-14)
        np.testing.assert_allclose(v1[0], vs, rtol=0, atol=1e-13)
    # beyond Td + Ts: hold q_r(Td + Ts) with zero velocity and acceleration
    q_end = ref.evaluate(end)[0]
    for si in (end + 1e-9, end + 5.0):
        qh, vh, ah = ref.evaluate(si)
        np.testing.assert_allclose(qh, q_end, rtol=0, atol=1e-12)
        assert not vh.any() and not ah.any()
    assert not v[-2:].any() and not a[-2:].any()
    assert ref.evaluate(np.zeros(0))[0].shape == (0, 2)


def test_outputs_are_fresh_and_attributes_frozen() -> None:
    ref = _random_cubic(4)
    q, v, _ = ref.evaluate(0.3)
    q[:] = 99.0
    v[:] = 99.0
    assert not np.any(ref.evaluate(0.3)[0] == 99.0)
    qh, _, _ = ref.evaluate(10.0)
    qh[:] = 99.0
    assert not np.any(ref.evaluate(10.0)[0] == 99.0)
    for arr in (ref.coefficients, ref.q_impact, ref.v_pre, ref.v_post):
        with pytest.raises(ValueError):
            arr[0] = 1.0
    assert ref.coefficients.shape == (4, 3)


def test_cubic_input_errors() -> None:
    ref = _random_cubic(5)
    ref.evaluate(-1e-12)  # round-off below 0 is accepted
    with pytest.raises(ConfigError, match="s: expected a phase >= 0"):
        ref.evaluate(-0.1)
    with pytest.raises(ConfigError, match="s: expected a phase >= 0"):
        ref.evaluate(float("nan"))
    with pytest.raises(ConfigError, match="s: expected phases >= 0"):
        ref.evaluate(np.array([0.1, float("nan")]))
    with pytest.raises(ConfigError, match="shape"):
        ref.evaluate(np.zeros((2, 2)))
    with pytest.raises(ConfigError, match="reference.v_pre: expected 2 values"):
        CubicImpactReference([0.0, 0.0], [1.0, 1.0], [1.0], 1.0, 0.3)
    with pytest.raises(ConfigError, match="reference.period: expected a positive"):
        CubicImpactReference([0.0], [1.0], [1.0], 0.0, 0.3)
    with pytest.raises(ConfigError, match="reference.overrun"):
        CubicImpactReference([0.0], [1.0], [1.0], 1.0, -0.3)
    with pytest.raises(ConfigError, match="reference.q_impact: expected finite"):
        CubicImpactReference([float("inf")], [1.0], [1.0], 1.0, 0.3)


# ----------------------------------------------------------------------------- the design


def test_paper_design_geometry(paper_robot: Robot, paper_design: DesignedReference) -> None:
    d = paper_design
    ref = d.reference
    td, ts = ref.period, ref.overrun
    q0 = ref.evaluate(0.0)[0]
    # q_r(0) on the wall (11) to 1e-9 m, and q_r(0) = q_r(Td) (10)
    assert abs(float(WALL.distance(paper_robot.tip_position(q0)))) <= 1e-9
    np.testing.assert_allclose(ref.evaluate(td)[0], q0, rtol=0, atol=1e-12)
    # the requested tip velocity is reached at Td
    x_dot = paper_robot.tip_velocity(ref.evaluate(td)[0], ref.evaluate(td)[1])
    np.testing.assert_allclose(x_dot, np.array(PAPER["impact_velocity"]), rtol=0, atol=1e-9)
    # tip in free space on (0, Td), inside after Td (independent dense grid)
    s_free = np.linspace(0.0, td, 5001)[1:-1]
    f_free = WALL.distance(paper_robot.tip_position(ref.evaluate(s_free)[0]))
    assert np.all(f_free > 0)
    s_in = np.linspace(td, td + ts, 2001)[1:]
    assert np.all(WALL.distance(paper_robot.tip_position(ref.evaluate(s_in)[0])) < 0)
    assert d.min_distance_free > 0 > d.max_distance_inside
    assert d.max_travel == pytest.approx(f_free.max(), abs=1e-6)
    assert d.max_travel >= f_free.max() - 1e-12
    # Section V requirements: >= 0.1 m travel, >= 0.5 m/s normal speed, initial state free
    assert d.max_travel >= 0.1
    assert d.normal_impact_speed == pytest.approx(0.7, abs=1e-12)
    assert float(WALL.distance(paper_robot.tip_position(q0 + DQ0))) > 0.0


def test_paper_design_phi_hat_exact(paper_robot: Robot, paper_design: DesignedReference) -> None:
    d = paper_design
    phi = impact_map(paper_robot, d.q_impact, WALL, 0.5)
    np.testing.assert_array_equal(d.phi_hat, phi)  # Φ̂ = Φ(q_r(Td)) exactly
    np.testing.assert_array_equal(d.phi, phi)
    np.testing.assert_allclose(d.v_post, phi @ d.v_pre, rtol=0, atol=1e-15)  # eq. (12)
    # physics of (12) with the exact map: the normal tip speed is reversed and scaled by e
    jn = WALL.normal(paper_robot.tip_position(d.q_impact)) @ paper_robot.tip_jacobian(d.q_impact)
    assert jn @ d.v_post == pytest.approx(-0.5 * (jn @ d.v_pre), abs=1e-12)
    assert d.normal_exit_speed == pytest.approx(0.5 * d.normal_impact_speed, abs=1e-12)
    assert d.restitution == 0.5


def test_paper_design_constants_and_frozen(paper_design: DesignedReference) -> None:
    d = paper_design
    assert 1.0 <= d.c_wmax < 10.0 and math.isfinite(d.c_wmax)
    assert 0.0 < d.c_v < 20.0
    assert d.c_wmax_squared == pytest.approx(d.c_wmax**2)
    assert d.c_v_squared == pytest.approx(d.c_v**2)
    assert d.min_singular_value > 0.1
    for arr in (d.q_impact, d.v_pre, d.v_post, d.phi_hat, d.phi, d.impact_point):
        with pytest.raises(ValueError):
            arr.flat[0] = 1.0
    summary = d.summary()
    assert summary["c_wmax"] == d.c_wmax and summary["q_impact"] == d.q_impact.tolist()


def test_design_does_not_depend_on_gravity(paper_robot: Robot, robots_dir: object) -> None:
    flat = Robot.from_urdf(
        f"{robots_dir}/uemura_2link.urdf", tip_frame="tip", gravity=(0.0, 0.0, 0.0)
    )
    a = design_cubic_reference(paper_robot, WALL, **PAPER)  # type: ignore[arg-type]
    b = design_cubic_reference(flat, WALL, **PAPER)  # type: ignore[arg-type]
    np.testing.assert_allclose(a.v_post, b.v_post, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.phi_hat, b.phi_hat, rtol=0, atol=1e-12)


def test_phi_hat_variants(paper_robot: Robot, paper_design: DesignedReference) -> None:
    kwargs = dict(PAPER)
    d = design_cubic_reference(
        paper_robot, WALL, phi_hat={"restitution": 0.3}, **kwargs  # type: ignore[arg-type]
    )
    jn = WALL.normal(paper_robot.tip_position(d.q_impact)) @ paper_robot.tip_jacobian(d.q_impact)
    assert jn @ d.v_post == pytest.approx(-0.3 * (jn @ d.v_pre), abs=1e-12)
    np.testing.assert_array_equal(d.phi, paper_design.phi)  # the true Φ keeps e = 0.5
    given = np.array(paper_design.phi_hat) * 1.1
    d2 = design_cubic_reference(paper_robot, WALL, phi_hat=given, **kwargs)  # type: ignore[arg-type]
    np.testing.assert_array_equal(d2.phi_hat, given)
    np.testing.assert_allclose(d2.v_post, given @ d2.v_pre, rtol=0, atol=1e-15)
    with pytest.raises(ConfigError, match=r"reference.phi_hat: expected a 2x2 matrix"):
        design_cubic_reference(paper_robot, WALL, phi_hat=np.eye(3), **kwargs)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="reference.phi_hat"):
        design_cubic_reference(paper_robot, WALL, phi_hat="estimated", **kwargs)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="reference.phi_hat.restitution"):
        design_cubic_reference(
            paper_robot, WALL, phi_hat={"restitution": 1.5}, **kwargs  # type: ignore[arg-type]
        )


def _design(robot: Robot, **changes: object) -> DesignedReference:
    kwargs: dict[str, object] = dict(PAPER)
    surface = changes.pop("surface", WALL)
    kwargs.update(changes)
    return design_cubic_reference(robot, surface, **kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"impact_point": (-0.19, -0.3, 0.0)},
         r"impact point \[-0.19, -0.3, 0.0\] m is not on the surface: signed distance "
         r"f = 0.01 m"),
        ({"impact_point": (-0.2, -0.6, 0.0)}, r"impact point .* cannot be reached"),
        ({"impact_velocity": (0.7, 0.0, 0.0)},
         r"does not enter the surface: its normal component n·v = \+0.7 m/s must be < 0"),
        ({"impact_velocity": (0.0, 0.7, 0.0)},
         r"does not enter the surface: its normal component n·v = [+-]\d.*e-1\d m/s must be < 0"),
        ({"impact_velocity": (-0.7, 0.0, 0.1)},
         r"impact velocity \[-0.7, 0.0, 0.1\] m/s is not achievable at the impact posture"),
        ({"phi_hat": np.eye(2)}, r"enters the surface right after the impact: df/dt\(0\+\)"),
        ({"overrun": 0.8},
         r"does not stay inside the surface after Td: f = \+0.25\d* m at s = 1.8 s "
         r"\(first at s = 1.66\d* s\)"),
        ({"surface": Inverted(Sphere(center=(-0.14, -0.3, 0.0), radius=0.06))},
         r"reaches the surface during the free flight: f = -0.0\d+ m at s = 0.\d+ s"),
        ({"min_singular_value": 0.25},
         r"near a singularity: smallest singular value of J is 1.868e-01 m/rad < 0.25"),
    ],
)
def test_design_errors(paper_robot: Robot, changes: dict[str, object], message: str) -> None:
    with pytest.raises(ReferenceDesignError, match=message):
        _design(paper_robot, **changes)


def test_design_near_full_reach_is_singular(paper_robot: Robot) -> None:
    y = -math.sqrt((0.55 - 1e-6) ** 2 - 0.2**2)
    with pytest.raises(ReferenceDesignError, match="singular"):
        _design(paper_robot, impact_point=(-0.2, y, 0.0), q_seed=(-1.9, -0.05))


def test_design_argument_errors(paper_robot: Robot) -> None:
    with pytest.raises(ConfigError, match="reference.impact_point: expected 3 values"):
        _design(paper_robot, impact_point=(-0.2, -0.25))
    with pytest.raises(ConfigError, match="reference.q_seed: expected 2 values"):
        _design(paper_robot, q_seed=(0.0, 0.0, 0.0))
    with pytest.raises(ConfigError, match="reference.period"):
        _design(paper_robot, period=-1.0)
    with pytest.raises(ConfigError, match="impact.restitution"):
        _design(paper_robot, restitution=2.0)
    with pytest.raises(ConfigError, match="samples"):
        _design(paper_robot, samples=100)


def test_design_on_a_sphere(paper_robot: Robot) -> None:
    """A curved obstacle: the design only needs distance and normal."""
    ball = Sphere(center=(-0.35, -0.3, 0.0), radius=0.15)  # touches x = -0.2 at y = -0.3
    with pytest.raises(ReferenceDesignError, match="does not stay inside"):  # exits the far side
        _design(paper_robot, surface=ball)
    d = _design(paper_robot, surface=ball, overrun=0.15)
    assert abs(float(ball.distance(paper_robot.tip_position(d.q_impact)))) <= 1e-9
    np.testing.assert_allclose(d.phi_hat, impact_map(paper_robot, d.q_impact, ball, 0.5),
                               rtol=0, atol=0)
    assert d.max_travel > 0.1 and math.isfinite(d.c_wmax) and d.c_wmax >= 1.0


def test_design_on_ur5_table_tap(ur5: Robot) -> None:
    """A redundant 6-DOF arm (3x6 J): least-norm joint velocity, (11) and (12) hold."""
    q_seed = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
    above = ur5.tip_position(q_seed)
    point = above - np.array([0.0, 0.0, 0.05])
    table = Plane(point=point, normal=(0.0, 0.0, 1.0))
    d = design_cubic_reference(ur5, table, point, (0.0, 0.0, -0.5), 1.0, 0.3, q_seed, 0.5)
    assert abs(float(table.distance(ur5.tip_position(d.q_impact)))) <= 1e-9
    jac = ur5.tip_jacobian(d.q_impact)
    np.testing.assert_allclose(jac @ d.v_pre, [0.0, 0.0, -0.5], rtol=0, atol=1e-9)
    least_norm = jac.T @ np.linalg.solve(jac @ jac.T, np.array([0.0, 0.0, -0.5]))
    np.testing.assert_allclose(d.v_pre, least_norm, rtol=0, atol=1e-9)
    jn = table.normal(ur5.tip_position(d.q_impact)) @ jac
    assert jn @ d.v_post == pytest.approx(0.5 * 0.5, abs=1e-9)
    assert d.max_travel > 0.05 and math.isfinite(d.c_wmax) and math.isfinite(d.c_v)


def test_reference_batch_rows_are_bitwise_single_evaluations() -> None:
    ref = CubicImpactReference([-1.2, -1.7], [0.4, -0.9], [-1.1, 2.3], 1.0, 0.3)
    phases = np.array([-1e-10, 0.0, 1e-3, 0.3337, 0.5, 0.999, 1.0, 1.2, 1.3, 1.31, 5.0])
    q, v, a = ref.evaluate(phases)
    for i, s in enumerate(phases):
        q1, v1, a1 = ref.evaluate(float(s))
        np.testing.assert_array_equal(q[i], q1)
        np.testing.assert_array_equal(v[i], v1)
        np.testing.assert_array_equal(a[i], a1)
        qs, vs, as_ = ref.evaluate(phases[i : i + 1])  # the (1,) path
        np.testing.assert_array_equal(qs[0], q1)
        np.testing.assert_array_equal(vs[0], v1)
        np.testing.assert_array_equal(as_[0], a1)
    # held beyond Td + Ts with zero velocity and acceleration
    np.testing.assert_array_equal(q[-1], q[-3])
    assert not v[-1].any() and not a[-1].any()


def test_reference_scalar_paths_agree_for_small_and_large_arms() -> None:
    """Python-float Horner (few joints) and numpy Horner give the same numbers."""
    rng = np.random.default_rng(5)
    for n in (1, 4, 5, 7):
        ref = CubicImpactReference(rng.normal(0, 1, n), rng.normal(0, 1, n),
                                   rng.normal(0, 1, n), 0.9, 0.4)
        phases = rng.uniform(0, 1.5, 50)
        q, v, a = ref.evaluate(phases)
        for i, s in enumerate(phases):
            q1, v1, a1 = ref.evaluate(float(s))
            np.testing.assert_allclose(np.concatenate((q1, v1, a1)),
                                       np.concatenate((q[i], v[i], a[i])), rtol=1e-15, atol=0)


def test_impact_point_tolerance_scales_with_the_arm(paper_robot: Robot) -> None:
    """Issue 12: a point 1.9e-6 m off a sphere was refused at a fixed 1e-6 m tolerance."""
    from impactpb.reference.design import contact_tolerance

    assert paper_robot.reach == pytest.approx(0.3 + 0.25, abs=1e-12)  # the two link lengths
    assert contact_tolerance(paper_robot) == pytest.approx(5.5e-6, rel=1e-12)
    ball = Sphere(center=(-0.35, -0.3, 0.0), radius=0.15 + 1.9e-6)  # the point is 1.9 µm inside
    d = _design(paper_robot, surface=ball, overrun=0.15)
    tip = paper_robot.tip_position(d.q_impact)
    assert abs(float(ball.distance(tip))) <= 1e-12  # projected onto the surface
    np.testing.assert_allclose(d.impact_point, [-0.2 + 1.9e-6, -0.3, 0.0], rtol=0, atol=1e-9)
    with pytest.raises(ReferenceDesignError, match=r"f = -8e-06 m \(\|f\| must be <= 5.5e-06 m"):
        _design(paper_robot, surface=Sphere(center=(-0.35, -0.3, 0.0), radius=0.150008),
                overrun=0.15)
