"""Tests of impactpb.impact: the impact map Φ(q) of eq. (6) against independent oracles.

Oracles: Pinocchio's ``impulseDynamics``, the analytic 2-link model of the paper
(Section V), the 1-link pendulum in closed form, and the identities of a frictionless Newton
impact (restitution of the normal speed, M-orthogonal tangential part unchanged, impulse
balance, energy inequality (7)).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from impactpb.errors import ConfigError, ImpactError, InputError, SurfaceError
from impactpb.impact import (
    SINGULAR_TOL,
    ImpactLaw,
    ImpactResult,
    impact_energy_loss,
    impact_map,
    post_impact_velocity,
    validate_restitution,
)
from impactpb.robot import Robot
from impactpb.surfaces import Box, Cylinder, Inverted, Plane, Sphere

ROBOTS = ["paper_robot", "ur5", "panda"]
RESTITUTIONS = [0.0, 0.5, 1.0]
N_ORACLE = 200


def _random_q(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    lo = np.maximum(np.where(np.isfinite(robot.lower_limits), robot.lower_limits, -np.pi), -np.pi)
    hi = np.minimum(np.where(np.isfinite(robot.upper_limits), robot.upper_limits, np.pi), np.pi)
    return rng.uniform(lo, hi)


def _unit(rng: np.random.Generator) -> np.ndarray:
    u = rng.normal(size=3)
    return u / np.linalg.norm(u)


def _surface_through_tip(robot: Robot, q: np.ndarray, rng: np.random.Generator, kind: int) -> Any:
    """A surface whose zero set passes through the tip x(q), of one of several types."""
    x = robot.tip_position(q)
    u = _unit(rng)
    if kind == 0:
        return Plane(point=x, normal=u)
    if kind == 1:  # a ball touching the tip from direction −u (normal at the tip = u)
        r = rng.uniform(0.05, 0.5)
        return Sphere(center=x - r * u, radius=r)
    if kind == 2:  # inside a spherical cavity
        r = rng.uniform(0.5, 2.0)
        return Inverted(Sphere(center=x - r * u, radius=r))
    # a box whose +z face (rotated) contains the tip
    rot = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    rot = rot * np.sign(np.linalg.det(rot))
    h = rng.uniform(0.05, 0.3, size=3)
    offset = np.array([rng.uniform(-0.5, 0.5) * h[0], rng.uniform(-0.5, 0.5) * h[1], h[2]])
    return Box(center=x - rot @ offset, half_extents=h, rotation=rot)


def _oracle(robot: Robot, q: np.ndarray, v: np.ndarray, jn: np.ndarray, e: float) -> np.ndarray:
    data = robot.model.createData()
    out = pin.impulseDynamics(robot.model, data, q, v, jn.reshape(1, -1), e, 0.0)
    return np.array(out), np.array(data.impulse_c), np.array(data.dq_after)


# ------------------------------------------------------------------------------------------
# Pinocchio oracle


@pytest.mark.parametrize("name", ROBOTS)
def test_phi_matches_pinocchio_impulse_dynamics(name: str, request: pytest.FixtureRequest) -> None:
    robot: Robot = request.getfixturevalue(name)
    rng = np.random.default_rng(20240611)
    worst_abs = worst_rel = worst_apply = 0.0
    for i in range(N_ORACLE):
        q = _random_q(robot, rng)
        v = rng.normal(scale=1.5, size=robot.n)
        surface = _surface_through_tip(robot, q, rng, kind=i % 4)
        for e in RESTITUTIONS:
            law = ImpactLaw(robot, surface, e)
            jn = law.normal_jacobian(q)
            phi = impact_map(robot, q, surface, e)
            dq_after, impulse_c, stored = _oracle(robot, q, v, jn, e)
            np.testing.assert_array_equal(dq_after, stored)
            err = float(np.max(np.abs(phi @ v - dq_after)))
            scale = max(1.0, float(np.max(np.abs(dq_after))), float(np.max(np.abs(v))))
            worst_abs = max(worst_abs, err)
            worst_rel = max(worst_rel, err / scale)
            # the unilateral law equals the map for an approaching velocity
            v_in = -v if jn @ v > 0 else v
            res = law.apply(q, v_in)
            dq_in, imp_in, _ = _oracle(robot, q, v_in, jn, e)
            worst_apply = max(worst_apply, float(np.max(np.abs(res.v_post - dq_in))) / scale)
            assert res.impulse == pytest.approx(float(imp_in[0]), rel=1e-9, abs=1e-12)
    print(f"{name}: max |Φq̇ − impulseDynamics| = {worst_abs:.3e} (relative {worst_rel:.3e})")
    assert worst_abs <= 1e-10 and worst_rel <= 1e-10, (worst_abs, worst_rel)
    assert worst_apply <= 1e-10


def test_phi_matches_analytic_two_link_model(paper_robot: Robot) -> None:
    """Independent closed-form M(q), J(q) of the paper's arm (Section V, Fig. 4)."""
    m1, m2, l1, l2, lg1, lg2, i1, i2 = 3.0, 2.0, 0.3, 0.25, 0.13, 0.1, 0.01, 0.005
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, size=2)
        c2 = np.cos(q[1])
        m11 = m1 * lg1**2 + i1 + m2 * (l1**2 + lg2**2 + 2 * l1 * lg2 * c2) + i2
        m12 = m2 * (lg2**2 + l1 * lg2 * c2) + i2
        mass = np.array([[m11, m12], [m12, m2 * lg2**2 + i2]])
        s1, s12, c1, c12 = np.sin(q[0]), np.sin(q.sum()), np.cos(q[0]), np.cos(q.sum())
        jac = np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])
        x = np.array([l1 * c1 + l2 * c12, l1 * s1 + l2 * s12, 0.0])
        theta = rng.uniform(0, 2 * np.pi)
        n2 = np.array([np.cos(theta), np.sin(theta)])
        e = rng.uniform(0, 1)
        jn = n2 @ jac
        minv = np.linalg.inv(mass)
        expected = np.eye(2) - (1 + e) * np.outer(minv @ jn, jn) / (jn @ minv @ jn)  # eq. (6)
        surface = Plane(point=x, normal=(n2[0], n2[1], 0.0))
        np.testing.assert_allclose(impact_map(paper_robot, q, surface, e), expected, atol=1e-11)


def test_pendulum_closed_form(pendulum: Robot) -> None:
    """1 joint: Φ = −e exactly, λ = (1 + e) I |q̇| / |Jn|, I = m l²/3 = 1/12 kg·m²."""
    inertia, length = 1.0 / 12.0, 0.5
    for q0, alpha, e in [(0.3, 0.0, 0.5), (-1.1, 0.6, 0.0), (2.0, -1.2, 1.0)]:
        q = np.array([q0])
        x = pendulum.tip_position(q)
        tangent = np.array([-np.sin(q0), np.cos(q0), 0.0])
        radial = np.array([np.cos(q0), np.sin(q0), 0.0])
        n = -(np.cos(alpha) * tangent + np.sin(alpha) * radial)  # wall faces the motion
        law = ImpactLaw(pendulum, Plane(x, n), e)
        np.testing.assert_allclose(law.impact_map(q), [[-e]], atol=1e-15)
        res = law.apply(q, [2.0])
        jn = length * np.cos(alpha)
        assert res.v_post[0] == pytest.approx(-2.0 * e, abs=1e-14)
        assert res.normal_speed_pre == pytest.approx(-2.0 * jn, rel=1e-13)
        assert res.effective_mass == pytest.approx(inertia / jn**2, rel=1e-12)
        assert res.impulse == pytest.approx((1 + e) * inertia * 2.0 / jn, rel=1e-12)
        assert res.energy_lost == pytest.approx(0.5 * inertia * 4.0 * (1 - e**2), abs=1e-14)


# ------------------------------------------------------------------------------------------
# identities of the impact law


@pytest.mark.parametrize("name", ROBOTS)
def test_impact_identities(name: str, request: pytest.FixtureRequest) -> None:
    robot: Robot = request.getfixturevalue(name)
    rng = np.random.default_rng(7)
    for i in range(30):
        q = _random_q(robot, rng)
        surface = _surface_through_tip(robot, q, rng, kind=i % 4)
        e = RESTITUTIONS[i % 3]
        law = ImpactLaw(robot, surface, e)
        jn = law.normal_jacobian(q)
        v = rng.normal(size=robot.n)
        v -= (jn @ v > 0) * 2 * (jn @ v) * jn / (jn @ jn)  # make it approach the surface
        assert jn @ v < 0
        res = law.apply(q, v)
        mass = robot.mass_matrix(q)
        vn = jn @ v
        # restitution of the normal speed
        assert res.normal_speed_pre == pytest.approx(vn, rel=1e-12)
        assert res.normal_speed_post == pytest.approx(-e * vn, abs=1e-10 * abs(vn))
        assert jn @ res.v_post == pytest.approx(-e * vn, abs=1e-10 * abs(vn))
        # tangential part unchanged: wᵀ M q̇⁺ = wᵀ M q̇⁻ for Jn w = 0
        null = np.linalg.svd(jn[None, :])[2][1:]  # (n−1, n) basis of the null space of Jn
        np.testing.assert_allclose(null @ mass @ res.v_post, null @ mass @ v, atol=1e-10)
        # impulse balance M (q̇⁺ − q̇⁻) = Jnᵀ λ, λ ≥ 0
        assert res.impulse > 0
        np.testing.assert_allclose(mass @ (res.v_post - v), jn * res.impulse, atol=1e-10)
        # energy (7) and its closed form
        ke_pre, ke_post = 0.5 * v @ mass @ v, 0.5 * res.v_post @ mass @ res.v_post
        assert res.ke_pre == pytest.approx(ke_pre, rel=1e-12)
        assert res.ke_post == pytest.approx(ke_post, rel=1e-10, abs=1e-14)
        assert res.ke_post <= res.ke_pre * (1 + 1e-12)
        expected_loss = impact_energy_loss(vn, res.effective_mass, e)
        assert res.energy_lost == pytest.approx(float(expected_loss), rel=1e-8, abs=1e-13)
        assert res.effective_mass == pytest.approx(1.0 / (jn @ np.linalg.solve(mass, jn)))
        # Φ: projector (e = 0), M-isometric reflection (e = 1)
        phi = law.impact_map(q)
        if e == 0.0:
            np.testing.assert_allclose(phi @ phi, phi, atol=1e-9 * max(1, np.abs(phi).max()))
            np.testing.assert_allclose(jn @ phi, 0.0, atol=1e-10)
        if e == 1.0:
            np.testing.assert_allclose(phi @ phi, np.eye(robot.n), atol=1e-9 * np.abs(phi).max())
            np.testing.assert_allclose(phi.T @ mass @ phi, mass, atol=1e-10 * np.abs(mass).max())


@pytest.mark.parametrize("name", ROBOTS)
def test_elastic_impact_conserves_energy(name: str, request: pytest.FixtureRequest) -> None:
    robot: Robot = request.getfixturevalue(name)
    rng = np.random.default_rng(11)
    worst = 0.0
    for i in range(50):
        q = _random_q(robot, rng)
        law = ImpactLaw(robot, _surface_through_tip(robot, q, rng, kind=i % 4), 1.0)
        v = rng.normal(size=robot.n)
        res = law.apply(q, -v if law.distance_rate(q, v) > 0 else v)
        worst = max(worst, abs(res.ke_post - res.ke_pre) / res.ke_pre)
    assert worst <= 1e-12


angle = st.floats(min_value=-np.pi, max_value=np.pi, allow_nan=False)
speed = st.floats(min_value=-5.0, max_value=5.0, allow_nan=False)
restitution = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)
direction = st.tuples(speed, speed, speed).filter(lambda u: np.linalg.norm(u) > 1e-3)


@settings(max_examples=150, deadline=None)
@given(
    q=st.tuples(angle, angle),
    v=st.tuples(speed, speed),
    e=restitution,
    normal=direction,
)
def test_energy_inequality_property_two_link(
    paper_robot: Robot, q: tuple[float, float], v: tuple[float, float], e: float, normal: Any
) -> None:
    """Eq. (7): KE⁺ ≤ KE⁻ for every q, q̇, e (linear map and unilateral law)."""
    qa, va = np.array(q), np.array(v)
    n = np.array([normal[0], normal[1], 0.0])
    if np.linalg.norm(n) < 1e-3:
        n = np.array([1.0, 0.0, 0.0])
    law = ImpactLaw(paper_robot, Plane(paper_robot.tip_position(qa), n), e)
    jn = law.normal_jacobian(qa)
    if np.linalg.norm(jn) <= SINGULAR_TOL * np.linalg.norm(paper_robot.tip_jacobian(qa)):
        with pytest.raises(ImpactError, match="singular contact"):
            law.apply(qa, va)
        return
    mass = paper_robot.mass_matrix(qa)
    ke = 0.5 * va @ mass @ va
    v_phi = law.impact_map(qa) @ va
    assert 0.5 * v_phi @ mass @ v_phi <= ke * (1 + 1e-12) + 1e-15
    res = law.apply(qa, va)
    assert res.ke_post <= res.ke_pre * (1 + 1e-12) + 1e-15
    assert res.energy_lost >= -1e-12 * max(1.0, res.ke_pre)
    assert res.impulse >= 0.0


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(min_value=0, max_value=2**31),
    e=restitution,
)
def test_energy_inequality_property_panda(panda: Robot, seed: int, e: float) -> None:
    rng = np.random.default_rng(seed)
    q = _random_q(panda, rng)
    v = rng.normal(scale=2.0, size=panda.n)
    law = ImpactLaw(panda, _surface_through_tip(panda, q, rng, kind=seed % 4), e)
    res = law.apply(q, v)
    assert res.ke_post <= res.ke_pre * (1 + 1e-12)
    v_phi = law.impact_map(q) @ v
    mass = panda.mass_matrix(q)
    assert 0.5 * v_phi @ mass @ v_phi <= 0.5 * v @ mass @ v * (1 + 1e-12)


def test_unilateral_law_leaves_separating_velocity(paper_robot: Robot) -> None:
    q = np.array([0.4, 1.1])
    law = ImpactLaw(paper_robot, Plane(paper_robot.tip_position(q), (-1.0, 0.2, 0.0)), 0.5)
    jn = law.normal_jacobian(q)
    v = jn / np.linalg.norm(jn)  # moving away from the surface
    res = law.apply(q, v)
    np.testing.assert_array_equal(res.v_post, v)
    assert res.impulse == 0.0 and res.energy_lost == 0.0
    assert res.normal_speed_post == res.normal_speed_pre > 0
    # grazing (Jn q̇ = 0): no impulse either
    w = np.array([-jn[1], jn[0]])
    assert law.apply(q, w).impulse == 0.0
    # the linear map of the paper applies regardless of the sign
    np.testing.assert_allclose(law.impact_map(q) @ v, _oracle(paper_robot, q, v, jn, 0.5)[0])
    np.testing.assert_array_equal(post_impact_velocity(paper_robot, q, v, law.surface, 0.5), v)


def test_curved_surface_uses_the_normal_at_the_tip(ur5: Robot) -> None:
    rng = np.random.default_rng(5)
    q = _random_q(ur5, rng)
    x = ur5.tip_position(q)
    u = _unit(rng)
    plane = Plane(x, u)
    curved = [
        Sphere(x - 0.2 * u, 0.2),
        Inverted(Sphere(x + 0.7 * u, 0.7)),
        Cylinder(x - 0.1 * u, np.cross(u, _unit(rng)), 0.1),
    ]
    for s in curved:
        np.testing.assert_allclose(s.normal(x), u, atol=1e-12)
        np.testing.assert_allclose(
            impact_map(ur5, q, s, 0.3), impact_map(ur5, q, plane, 0.3), atol=1e-12
        )


# ------------------------------------------------------------------------------------------
# distance, rate, batches


@pytest.mark.parametrize("name", ROBOTS)
def test_distance_rate_matches_finite_differences(
    name: str, request: pytest.FixtureRequest
) -> None:
    robot: Robot = request.getfixturevalue(name)
    rng = np.random.default_rng(9)
    for i in range(10):
        q = _random_q(robot, rng)
        v = rng.normal(size=robot.n)
        surface = _surface_through_tip(robot, q, rng, kind=i % 4)
        law = ImpactLaw(robot, Plane(robot.tip_position(q) + 0.01 * _unit(rng), _unit(rng)), 0.5)
        for lw in (law, ImpactLaw(robot, surface, 0.5)):
            h = 1e-6
            fd = (lw.signed_distance(q + h * v) - lw.signed_distance(q - h * v)) / (2 * h)
            f, fdot = lw.distance_and_rate(q, v)
            assert fdot == pytest.approx(fd, abs=1e-7)
            assert lw.distance_rate(q, v) == fdot
            assert lw.normal_jacobian(q) @ v == pytest.approx(fdot, abs=1e-13)
            assert f == lw.signed_distance(q)
            assert isinstance(f, float) and isinstance(fdot, float)
        assert abs(ImpactLaw(robot, surface, 0.5).signed_distance(q)) < 1e-12


@pytest.mark.parametrize("name", ROBOTS)
def test_normal_drift_matches_finite_differences(name: str, request: pytest.FixtureRequest) -> None:
    """γ = d/dt (Jn(q(t)) q̇) along q(t) = q + t q̇ (q̈ = 0), curved surfaces included."""
    robot: Robot = request.getfixturevalue(name)
    rng = np.random.default_rng(17)
    for i in range(8):
        q = _random_q(robot, rng)
        v = rng.normal(size=robot.n)
        x = robot.tip_position(q)
        u = _unit(rng)
        surfaces = [
            Plane(x, u),
            Sphere(x - 0.15 * u, 0.15),
            Inverted(Sphere(x - 0.6 * u, 0.6)),
            Cylinder(x - 0.1 * u, np.cross(u, _unit(rng)), 0.1),
        ]
        law = ImpactLaw(robot, surfaces[i % 4], 0.5)
        h = 1e-6
        fd = (law.normal_jacobian(q + h * v) - law.normal_jacobian(q - h * v)) @ v / (2 * h)
        gamma = law.normal_drift(q, v)
        assert isinstance(gamma, float)
        assert gamma == pytest.approx(fd, abs=1e-6 * max(1.0, abs(fd)))
        batch = law.normal_drift(np.stack([q, q]), np.stack([v, 2 * v]))
        np.testing.assert_allclose(batch, [gamma, 4 * gamma], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("name", ROBOTS)
def test_batch_equals_loop(name: str, request: pytest.FixtureRequest) -> None:
    robot: Robot = request.getfixturevalue(name)
    rng = np.random.default_rng(13)
    qb = np.stack([_random_q(robot, rng) for _ in range(6)])
    vb = rng.normal(size=qb.shape)
    law = ImpactLaw(robot, Sphere(center=(0.05, -0.02, 0.1), radius=0.15), 0.4)
    phi = law.impact_map(qb, check_contact=False)
    res = law.apply(qb, vb, check_contact=False)
    f, fdot = law.distance_and_rate(qb, vb)
    assert phi.shape == (6, robot.n, robot.n) and res.v_post.shape == (6, robot.n)
    assert law.normal_jacobian(qb).shape == (6, robot.n)
    for b in range(6):
        np.testing.assert_allclose(phi[b], law.impact_map(qb[b], check_contact=False), atol=1e-14)
        one = law.apply(qb[b], vb[b], check_contact=False)
        np.testing.assert_allclose(res.v_post[b], one.v_post, atol=1e-14)
        for field in (
            "impulse",
            "ke_pre",
            "ke_post",
            "normal_speed_pre",
            "normal_speed_post",
            "effective_mass",
        ):
            assert getattr(res, field)[b] == pytest.approx(
                getattr(one, field), rel=1e-13, abs=1e-15
            )
        assert f[b] == pytest.approx(law.signed_distance(qb[b]), abs=1e-15)
        assert fdot[b] == pytest.approx(law.distance_rate(qb[b], vb[b]), abs=1e-14)
        np.testing.assert_allclose(law.normal_jacobian(qb)[b], law.normal_jacobian(qb[b]))
    np.testing.assert_allclose(
        impact_map(robot, qb, law.surface, 0.4, check_contact=False), phi, atol=0
    )


def test_restitution_per_impact_of_a_batch(paper_robot: Robot) -> None:
    """``apply(..., restitution=e)`` with one e per state is each state's own law; a row of
    the batched result (``ImpactResult.robot``) is that state's single result."""
    rng = np.random.default_rng(5)
    qb = np.stack([_random_q(paper_robot, rng) for _ in range(4)])
    vb = rng.normal(size=qb.shape)
    wall = Plane(point=(-0.2, 0.0, 0.0), normal=(1.0, 0.0, 0.0))
    e = np.array([0.0, 0.3, 0.7, 1.0])
    res = ImpactLaw(paper_robot, wall, 0.5).apply(qb, vb, check_contact=False, restitution=e)
    for b in range(4):
        one = ImpactLaw(paper_robot, wall, float(e[b])).apply(qb[b], vb[b], check_contact=False)
        row = res.robot(b)
        assert row.v_post.shape == (paper_robot.n,) and not row.v_post.flags.writeable
        np.testing.assert_allclose(row.v_post, one.v_post, rtol=0, atol=1e-14)
        for name in ("impulse", "ke_pre", "ke_post", "normal_speed_pre", "normal_speed_post",
                     "effective_mass"):
            assert isinstance(getattr(row, name), float)
            assert getattr(row, name) == getattr(res, name)[b]
            assert getattr(row, name) == pytest.approx(getattr(one, name), rel=1e-13, abs=1e-15)
    law = ImpactLaw(paper_robot, wall, 0.5)
    scalar = law.apply(qb, vb, check_contact=False, restitution=0.3)
    np.testing.assert_array_equal(scalar.v_post, ImpactLaw(paper_robot, wall, 0.3).apply(
        qb, vb, check_contact=False).v_post)
    for bad, message in (([0.5, 0.5], r"one per impact \(4,\)"),
                         ([0.5, 1.5, 0.5, 0.5], r"\[0, 1\], got 1\.5"), ("x", "number")):
        with pytest.raises(ConfigError, match=message) as info:
            law.apply(qb, vb, check_contact=False, restitution=bad)
        assert info.value.field == "restitution"


def test_batch_on_the_surface(paper_robot: Robot) -> None:
    """A batch of configurations all touching the paper's wall x = −0.2 (via IK)."""
    wall = Plane(point=(-0.2, 0.0, 0.0), normal=(1.0, 0.0, 0.0))
    seed = np.array([2.0, 1.0])
    qb = np.stack(
        [paper_robot.inverse_kinematics([-0.2, y, 0.0], seed) for y in (-0.35, -0.3, -0.2)]
    )
    vb = np.tile([-1.0, -0.5], (3, 1))
    vb *= np.where(ImpactLaw(paper_robot, wall, 0.5).distance_rate(qb, vb) > 0, -1.0, 1.0)[:, None]
    res = ImpactLaw(paper_robot, wall, 0.5).apply(qb, vb)
    np.testing.assert_allclose(res.normal_speed_post, -0.5 * res.normal_speed_pre, atol=1e-12)
    assert np.all(res.impulse > 0)
    shifted = qb.copy()
    shifted[1] = paper_robot.inverse_kinematics([-0.1, -0.3, 0.0], seed)
    with pytest.raises(ImpactError, match=r"robot 1 of the batch of 3: the tip is 1\.000e-01 m"):
        impact_map(paper_robot, shifted, wall, 0.5)


# ------------------------------------------------------------------------------------------
# errors


@pytest.mark.parametrize("bad", [1.5, -0.1, float("nan"), float("inf"), "0.5", None, True])
def test_bad_restitution(paper_robot: Robot, bad: Any) -> None:
    wall = Plane(point=(-0.2, 0.0, 0.0), normal=(1.0, 0.0, 0.0))
    with pytest.raises(
        ConfigError,
        match=r"impact\.restitution: expected a (value|number) in "
        r"\[0, 1\]",
    ) as info:
        ImpactLaw(paper_robot, wall, bad)
    assert info.value.field == "impact.restitution"
    assert isinstance(info.value, InputError)
    with pytest.raises(ConfigError):
        impact_map(paper_robot, np.zeros(2), wall, bad, check_contact=False)
    assert validate_restitution(np.float32(0.25)) == 0.25
    assert validate_restitution(1) == 1.0


def test_tip_off_the_surface(paper_robot: Robot) -> None:
    q = np.array([0.5, 0.8])
    x = paper_robot.tip_position(q)
    plane = Plane(point=x + [0.03, 0.0, 0.0], normal=(1.0, 0.0, 0.0))
    with pytest.raises(ImpactError, match=r"the tip is -3\.000e-02 m from the surface"):
        impact_map(paper_robot, q, plane, 0.5)
    with pytest.raises(ImpactError, match="check_contact=False"):
        ImpactLaw(paper_robot, plane, 0.5).apply(q, [1.0, 0.0])
    # design time: Φ̂ off the surface uses the level set's normal (here the same plane normal)
    on = Plane(point=x, normal=(1.0, 0.0, 0.0))
    np.testing.assert_allclose(
        impact_map(paper_robot, q, plane, 0.5, check_contact=False),
        impact_map(paper_robot, q, on, 0.5),
        atol=1e-15,
    )
    # within the tolerance is on the surface
    near = Plane(point=x + [5e-7, 0.0, 0.0], normal=(1.0, 0.0, 0.0))
    impact_map(paper_robot, q, near, 0.5)
    with pytest.raises(ImpactError, match=r"5\.000e-07 m"):
        impact_map(paper_robot, q, near, 0.5, contact_tol=1e-7)
    with pytest.raises(InputError, match="contact_tol"):
        impact_map(paper_robot, q, on, 0.5, contact_tol=0.0)


def test_singular_contact(paper_robot: Robot, ur5: Robot) -> None:
    # the planar arm cannot move its tip along z
    q = np.array([0.3, 1.0])
    flat = Plane(point=paper_robot.tip_position(q), normal=(0.0, 0.0, 1.0))
    with pytest.raises(ImpactError, match="singular contact"):
        impact_map(paper_robot, q, flat, 0.5)
    with pytest.raises(ImpactError, match="orthogonal to every direction"):
        ImpactLaw(paper_robot, flat, 0.5).apply(q, [1.0, 1.0])
    # outstretched arm (q2 = 0): the tip cannot move along the arm
    q = np.array([0.3, 0.0])
    x = paper_robot.tip_position(q)
    radial = Plane(point=x, normal=x / np.linalg.norm(x))
    with pytest.raises(ImpactError, match="singular contact"):
        impact_map(paper_robot, q, radial, 0.0)
    # UR5 at its zero pose still moves its tip in every direction: not singular
    impact_map(ur5, np.zeros(6), Plane(ur5.tip_position(np.zeros(6)), (0, 0, 1)), 0.5)


def test_non_positive_definite_mass_matrix(paper_robot: Robot) -> None:
    class NegatedInertia:
        """Delegates to the paper robot but reports −M(q) (what a corrupt model would)."""

        n = paper_robot.n

        def mass_matrix(self, q: np.ndarray) -> np.ndarray:
            return -paper_robot.mass_matrix(q)

        def __getattr__(self, name: str) -> Any:
            return getattr(paper_robot, name)

    q = np.array([0.3, 1.0])
    wall = Plane(paper_robot.tip_position(q), (1.0, 0.0, 0.0))
    with pytest.raises(ImpactError, match="not positive definite"):
        impact_map(NegatedInertia(), q, wall, 0.5)


def test_bad_arguments(paper_robot: Robot) -> None:
    q = np.array([0.3, 1.0])
    wall = Plane(paper_robot.tip_position(q), (1.0, 0.0, 0.0))
    law = ImpactLaw(paper_robot, wall, 0.5)
    with pytest.raises(InputError, match=r"q: expected shape \(2,\) or \(B, 2\)"):
        law.impact_map(np.zeros(3))
    with pytest.raises(InputError, match=r"q: expected shape"):
        law.normal_jacobian(np.zeros((2, 2, 2)))
    with pytest.raises(InputError, match=r"v_pre: expected shape \(1, 2\)"):
        law.apply(q, np.zeros(3))
    with pytest.raises(InputError, match=r"v: expected shape \(4, 2\)"):
        law.distance_and_rate(np.zeros((4, 2)), np.zeros((3, 2)))
    with pytest.raises(SurfaceError, match="surface: expected a Surface"):
        ImpactLaw(paper_robot, "wall", 0.5)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="robot: expected an impactpb.Robot"):
        ImpactLaw(object(), wall, 0.5)


def test_results_and_law_are_immutable(paper_robot: Robot) -> None:
    q = np.array([0.3, 1.0])
    law = ImpactLaw(paper_robot, Plane(paper_robot.tip_position(q), (1.0, 0.0, 0.0)), 0.5)
    res = law.apply(q, [-1.0, 0.0])
    assert isinstance(res, ImpactResult)
    with pytest.raises(ValueError):
        res.v_post[0] = 0.0
    with pytest.raises(AttributeError):
        res.impulse = 1.0  # type: ignore[misc]
    with pytest.raises(AttributeError):
        law.restitution = 0.2  # type: ignore[misc]
    batch = law.apply(np.tile(q, (2, 1)), np.tile([-1.0, 0.0], (2, 1)))
    for arr in (batch.v_post, batch.impulse, batch.ke_pre):
        with pytest.raises(ValueError):
            arr[0] = 0.0  # type: ignore[index]
    assert law.restitution == 0.5 and law.contact_tol == 1e-6 and law.robot is paper_robot
    assert "ImpactLaw(" in repr(law)
