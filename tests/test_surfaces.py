"""Tests of impactpb.surfaces: signed distances, normals, normal rates, config round trip."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from impactpb.errors import InputError, SurfaceError
from impactpb.surfaces import (
    Box,
    Cylinder,
    FromFunction,
    Intersection,
    Inverted,
    Plane,
    Sphere,
    Surface,
    SurfaceUnion,
    make_surface,
)


def _rot(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    """Rodrigues rotation matrix."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


R_BOX = _rot((0.3, -0.5, 0.8), 0.7)

# Generic (non-round) parameters, so that the simple values hypothesis likes (0, 1, ...) do
# not land on the measure-zero sets where the gradient is undefined.
EXACT = {
    "plane": Plane(point=(0.11, -0.23, 0.07), normal=(0.3, 0.4, -1.2)),
    "sphere": Sphere(center=(0.13, -0.27, 0.31), radius=0.71),
    "box": Box(center=(0.017, -0.031, 0.023), half_extents=(0.4, 0.6, 0.8)),
    "box_rotated": Box(center=(0.13, -0.27, 0.31), half_extents=(0.43, 0.61, 0.29), rotation=R_BOX),
    "cylinder_infinite": Cylinder(center=(0.07, 0.19, -0.11), axis=(0.2, -0.3, 0.9), radius=0.53),
    "cylinder_capped": Cylinder(
        center=(-0.07, 0.13, 0.05), axis=(0.6, 0.1, -0.4), radius=0.47, half_length=0.37
    ),
    "inverted_sphere": Inverted(Sphere(center=(0.05, 0.02, -0.09), radius=2.3)),
}


def _sdf(x: np.ndarray) -> np.ndarray:
    return np.linalg.norm(x - np.array([0.21, -0.1, 0.3]), axis=-1) - 0.6


def _sdf_grad(x: np.ndarray) -> np.ndarray:
    r = x - np.array([0.21, -0.1, 0.3])
    return r / np.linalg.norm(r, axis=-1, keepdims=True)


def _ellipsoid(x: np.ndarray) -> np.ndarray:
    """Not an SDF: |∇f| ≠ 1."""
    y = x - np.array([0.031, -0.017, 0.043])
    return (y[..., 0] / 0.9) ** 2 + (y[..., 1] / 0.6) ** 2 + (y[..., 2] / 0.4) ** 2 - 1.0


BOUNDS = {
    "union": SurfaceUnion(
        Sphere(center=(0.33, 0.1, -0.05), radius=0.41),
        Box(center=(-0.29, 0.07, 0.12), half_extents=(0.31, 0.23, 0.37), rotation=R_BOX),
        Plane(point=(0.0, -1.13, 0.0), normal=(0.1, 1.0, 0.05)),
    ),
    "intersection": Intersection(
        Sphere(center=(0.13, 0.0, 0.0), radius=0.83),
        Cylinder(center=(-0.11, 0.05, 0.0), axis=(0.1, 0.2, 1.0), radius=0.57),
    ),
    "inverted_union": Inverted(
        SurfaceUnion(
            Sphere((0.3, 0.1, 0.0), 0.5), Cylinder((-0.2, 0.0, 0.1), (0, 1, 0.2), 0.3, 0.4)
        )
    ),
}

FUNCTIONS = {
    "function_fd": FromFunction(_sdf),
    "function_grad": FromFunction(_sdf, grad=_sdf_grad),
    "function_ellipsoid": FromFunction(_ellipsoid),
}

ANALYTIC = {**EXACT, **BOUNDS}
FD_NAMES = {"function_fd", "function_ellipsoid"}  # normals by central differences
ALL = {**ANALYTIC, **FUNCTIONS}

coord = st.floats(min_value=-2.5, max_value=2.5, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord, coord).map(np.array)
vel = st.tuples(coord, coord, coord).map(np.array)


def _assume_smooth_near(name: str, x: np.ndarray, radius: float) -> None:
    """Skip points within ``radius`` of a kink (box medial planes, union/intersection ridges).

    There the gradient jumps and a finite-difference stencil of that size is meaningless. The
    check uses the normal itself: across a kink it jumps by O(1), elsewhere it changes by
    radius × curvature ≪ 1e-3. (A normal that jumped everywhere would make hypothesis report
    an unsatisfiable test rather than pass.)
    """
    if name not in ANALYTIC:
        # the FromFunction test surfaces are smooth, but the ellipsoid function has a
        # critical point at its centre, where its level sets (and their normals) turn
        # arbitrarily fast: stay where the scaled radius is >= 0.3 (f >= 0.09 - 1)
        if name == "function_ellipsoid":
            assume(float(_ellipsoid(x)) >= -0.91)
        return
    s = ALL[name]
    stencil = x + radius * np.concatenate([np.eye(3), -np.eye(3)])
    assume(float(np.max(np.linalg.norm(s.normal(stencil) - s.normal(x), axis=-1))) < 1e-3)


def _fd_gradient(s: Surface, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    e = np.eye(3) * h
    return np.array([(s.distance(x + e[i]) - s.distance(x - e[i])) / (2 * h) for i in range(3)])


# ------------------------------------------------------------------------------------------
# gradients, normals


@pytest.mark.parametrize("name", list(ALL))
@settings(max_examples=60, deadline=None)
@given(x=point)
def test_normal_is_normalised_gradient(name: str, x: np.ndarray) -> None:
    s = ALL[name]
    _assume_smooth_near(name, x, 2e-6)
    g = _fd_gradient(s, x)
    n = s.normal(x)
    assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-12)
    tol = 1e-4 if name in FD_NAMES else 1e-6  # nested differences are noisier
    np.testing.assert_allclose(n, g / np.linalg.norm(g), atol=tol)
    if name in ANALYTIC or name == "function_grad":
        # unit gradient (a.e.): exact SDFs, and the active part of a union / intersection
        assert np.linalg.norm(g) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("name", list(ALL))
@settings(max_examples=60, deadline=None)
@given(x=point)
def test_normal_points_into_free_space(name: str, x: np.ndarray) -> None:
    s = ALL[name]
    delta = 1e-5
    _assume_smooth_near(name, x, 2 * delta)
    f, n = s.distance_and_normal(x)
    assert s.distance(x + delta * n) > f
    assert s.distance(x - delta * n) < f
    if name in EXACT:  # exact SDF: f grows at unit rate along the normal
        assert s.distance(x + delta * n) - f == pytest.approx(delta, rel=1e-4)


@pytest.mark.parametrize("name", list(EXACT))
@settings(max_examples=60, deadline=None)
@given(x=point)
def test_exact_sdf_projection_lands_on_surface(name: str, x: np.ndarray) -> None:
    """For an exact SDF, y = x − f(x) n(x) is the closest surface point: f(y) = 0."""
    s = EXACT[name]
    assert s.exact_sdf
    f, n = s.distance_and_normal(x)
    y = x - f * n
    assert abs(s.distance(y)) <= 1e-9 * max(1.0, abs(f))
    # the segment to the closest point is straight: f falls at unit rate along it
    assert s.distance(x - 0.5 * f * n) == pytest.approx(0.5 * f, abs=1e-9 * max(1.0, abs(f)))


@pytest.mark.parametrize("name", list(ALL))
def test_distance_and_normal_agree_with_single_queries(name: str) -> None:
    s = ALL[name]
    x = np.random.default_rng(1).uniform(-2, 2, size=(7, 3))
    f, n = s.distance_and_normal(x)
    np.testing.assert_array_equal(f, s.distance(x))
    np.testing.assert_array_equal(n, s.normal(x))


# ------------------------------------------------------------------------------------------
# normal rate


@pytest.mark.parametrize("name", list(ALL))
@settings(max_examples=60, deadline=None)
@given(x=point, xdot=vel)
def test_normal_rate_matches_finite_differences(name: str, x: np.ndarray, xdot: np.ndarray) -> None:
    s = ALL[name]
    h = 1e-3 if name in FD_NAMES else 1e-6
    _assume_smooth_near(name, x, 2 * h * max(1.0, float(np.linalg.norm(xdot))))
    fd = (s.normal(x + h * xdot) - s.normal(x - h * xdot)) / (2 * h)
    rate = s.normal_rate(x, xdot)
    assert rate.shape == (3,)
    tol = 2e-3 if name in FD_NAMES else 1e-5
    scale = max(1.0, float(np.linalg.norm(xdot)))
    np.testing.assert_allclose(rate, fd, atol=tol * scale * (1 + np.max(np.abs(fd))))
    # the normal stays unit: ṅ ⟂ n
    orth_tol = 1e-4 if name in FUNCTIONS else 1e-9  # O(rate_step²) for FromFunction
    assert abs(rate @ s.normal(x)) <= orth_tol * scale * (1 + np.max(np.abs(rate)))


def test_normal_rate_analytic_values() -> None:
    plane = EXACT["plane"]
    x = np.random.default_rng(2).normal(size=(5, 3))
    np.testing.assert_array_equal(plane.normal_rate(x, 3 * x), np.zeros((5, 3)))
    # sphere: ṅ = (I − nnᵀ) ẋ / |x − c|
    s = Sphere((0, 0, 0), 1.0)
    np.testing.assert_allclose(s.normal_rate([2.0, 0, 0], [0, 3.0, 1.0]), [0, 1.5, 0.5])
    np.testing.assert_allclose(s.normal_rate([2.0, 0, 0], [5.0, 0, 0]), [0, 0, 0])
    # infinite cylinder along z: radial tangential speed / ρ, axial speed ignored
    c = Cylinder((0, 0, 0), (0, 0, 1), 0.5)
    np.testing.assert_allclose(c.normal_rate([0, 2.0, 7.0], [1.0, 4.0, 9.0]), [0.5, 0, 0])
    # flat parts have a constant normal
    b = Box((0, 0, 0), (1, 1, 1))
    np.testing.assert_array_equal(b.normal_rate([3.0, 0.2, -0.1], [1.0, 2.0, 3.0]), [0, 0, 0])
    np.testing.assert_array_equal(b.normal_rate([0.1, 0.2, 0.5], [1.0, 2.0, 3.0]), [0, 0, 0])
    cap = Cylinder((0, 0, 0), (0, 0, 1), 1.0, half_length=1.0)
    np.testing.assert_array_equal(cap.normal_rate([0.3, 0.2, 4.0], [1.0, 2.0, 3.0]), [0, 0, 0])
    # degenerate points return 0, not NaN
    np.testing.assert_array_equal(s.normal_rate([0, 0, 0], [1.0, 0, 0]), [0, 0, 0])
    np.testing.assert_array_equal(c.normal_rate([0, 0, 1.0], [1.0, 0, 0]), [0, 0, 0])


# ------------------------------------------------------------------------------------------
# known distances


def test_plane_distances() -> None:
    p = Plane(point=(-0.2, 0, 0), normal=(2.0, 0, 0))  # the paper's wall f = x + 0.2
    np.testing.assert_allclose(p.normal_vector, [1, 0, 0])
    assert p.distance([0.3, 5.0, -1.0]) == pytest.approx(0.5)
    assert p.distance([-0.5, 0.0, 0.0]) == pytest.approx(-0.3)
    np.testing.assert_array_equal(p.normal([[1.0, 2, 3], [4.0, 5, 6]]), [[1, 0, 0], [1, 0, 0]])


def test_sphere_distances() -> None:
    s = Sphere(center=(1.0, 2.0, 3.0), radius=0.5)
    assert s.distance([1.0, 2.0, 5.0]) == pytest.approx(1.5)
    assert s.distance([1.2, 2.0, 3.0]) == pytest.approx(-0.3)
    assert s.distance([1.0, 2.0, 3.0]) == pytest.approx(-0.5)
    np.testing.assert_allclose(s.normal([1.0, 0.0, 3.0]), [0, -1, 0])
    n_center = s.normal([1.0, 2.0, 3.0])  # undefined gradient: a valid unit vector
    assert np.linalg.norm(n_center) == pytest.approx(1.0)


def test_box_distances_faces_edges_corners_inside() -> None:
    b = Box(center=(1.0, 0.0, 0.0), half_extents=(1.0, 2.0, 3.0))
    cases = [
        ((2.5, 0.3, -1.0), 0.5, (1, 0, 0)),  # face
        ((3.0, 3.0, 0.0), np.sqrt(2.0), (np.sqrt(0.5), np.sqrt(0.5), 0)),  # edge
        ((-1.0, -4.0, 5.0), 3.0, (-1 / 3, -2 / 3, 2 / 3)),  # corner (1, 2, 2)/3
        ((1.2, 0.1, 0.2), -0.8, (1, 0, 0)),  # inside, nearest face +x
        ((1.0, 1.7, 0.0), -0.3, (0, 1, 0)),  # inside, nearest face +y
        ((1.0, 0.0, -2.9), -0.1, (0, 0, -1)),  # inside, nearest face −z
        ((1.0, 0.0, 0.0), -1.0, None),  # centre: −min(h)
        ((2.0, 1.0, 3.0), 0.0, None),  # on a corner
    ]
    for x, d, n in cases:
        assert b.distance(x) == pytest.approx(d, abs=1e-14), x
        if n is not None:
            np.testing.assert_allclose(b.normal(x), n, atol=1e-14)


def test_rotated_box_matches_axis_aligned_in_local_frame() -> None:
    c = np.array([0.3, -0.2, 0.5])
    h = np.array([0.4, 0.2, 0.7])
    local = Box((0, 0, 0), h)
    rotated = Box(c, h, rotation=R_BOX)
    p = np.random.default_rng(3).uniform(-1.5, 1.5, size=(50, 3))
    x = c + p @ R_BOX.T
    np.testing.assert_allclose(rotated.distance(x), local.distance(p), atol=1e-14)
    np.testing.assert_allclose(rotated.normal(x), local.normal(p) @ R_BOX.T, atol=1e-14)


def _box_surface_samples(h: np.ndarray, k: int = 41) -> np.ndarray:
    """Dense grid on the six faces of an axis-aligned box."""
    g = np.linspace(-1, 1, k)
    u, v = np.meshgrid(g, g)
    pts = []
    for axis in range(3):
        others = [i for i in range(3) if i != axis]
        for sign in (-1, 1):
            face = np.zeros((k * k, 3))
            face[:, axis] = sign * h[axis]
            face[:, others[0]] = u.ravel() * h[others[0]]
            face[:, others[1]] = v.ravel() * h[others[1]]
            pts.append(face)
    return np.concatenate(pts)


def test_box_distance_matches_brute_force() -> None:
    h = np.array([0.4, 0.6, 0.8])
    box = Box((0, 0, 0), h)
    samples = _box_surface_samples(h)
    spacing = 2 * h.max() / 40
    rng = np.random.default_rng(4)
    for x in rng.uniform(-1.5, 1.5, size=(40, 3)):
        brute = np.min(np.linalg.norm(samples - x, axis=1))
        f = box.distance(x)
        assert abs(abs(f) - brute) <= spacing  # grid resolution
        assert (f < 0) == bool(np.all(np.abs(x) < h))


def test_cylinder_distances() -> None:
    inf = Cylinder(center=(0, 0, 0), axis=(0, 0, 3.0), radius=1.0)
    np.testing.assert_allclose(inf.axis, [0, 0, 1])
    assert inf.distance([3.0, 0.0, 100.0]) == pytest.approx(2.0)
    assert inf.distance([0.0, 0.4, -7.0]) == pytest.approx(-0.6)
    np.testing.assert_allclose(inf.normal([0.0, -2.0, 5.0]), [0, -1, 0])

    cap = Cylinder(center=(0, 0, 1.0), axis=(0, 0, 1), radius=1.0, half_length=2.0)
    cases = [
        ((3.0, 0.0, 1.5), 2.0, (1, 0, 0)),  # side
        ((0.2, 0.3, 4.0), 1.0, (0, 0, 1)),  # top cap
        ((0.0, -0.5, -2.0), 1.0, (0, 0, -1)),  # bottom cap
        ((4.0, 0.0, 7.0), 5.0, (0.6, 0, 0.8)),  # rim, (3, 4) away
        ((0.9, 0.0, 1.0), -0.1, (1, 0, 0)),  # inside, nearest side
        ((0.0, 0.2, 2.8), -0.2, (0, 0, 1)),  # inside, nearest top cap
        ((0.0, 0.0, -0.9), -0.1, (0, 0, -1)),  # inside, nearest bottom cap
        ((1.0, 0.0, 3.0), 0.0, None),  # on the rim
    ]
    for x, d, n in cases:
        assert cap.distance(x) == pytest.approx(d, abs=1e-14), x
        if n is not None:
            np.testing.assert_allclose(cap.normal(x), n, atol=1e-14)


def test_capped_cylinder_matches_brute_force() -> None:
    r, hl = 0.5, 0.7
    cyl = Cylinder((0, 0, 0), (0, 0, 1), r, half_length=hl)
    th = np.linspace(0, 2 * np.pi, 181)
    zs = np.linspace(-hl, hl, 61)
    side = np.stack(np.broadcast_arrays(r * np.cos(th)[:, None], r * np.sin(th)[:, None], zs), -1)
    rr = np.linspace(0, r, 31)
    disk = np.stack(
        np.broadcast_arrays(rr[:, None] * np.cos(th), rr[:, None] * np.sin(th), 0.0 * th), -1
    ).reshape(-1, 3)
    samples = np.concatenate([side.reshape(-1, 3), disk + [0, 0, hl], disk + [0, 0, -hl]], axis=0)
    rng = np.random.default_rng(5)
    for x in rng.uniform(-1.2, 1.2, size=(40, 3)):
        brute = np.min(np.linalg.norm(samples - x, axis=1))
        assert abs(abs(cyl.distance(x)) - brute) <= 0.025


def test_inverted_sphere_inside_is_free() -> None:
    cavity = Inverted(Sphere(center=(0, 0, 0), radius=2.0))
    assert cavity.distance([0, 0, 0]) == pytest.approx(2.0)
    assert cavity.distance([0, 0, 3.0]) == pytest.approx(-1.0)
    np.testing.assert_allclose(cavity.normal([0, 1.0, 0]), [0, -1, 0])
    assert cavity.exact_sdf
    assert not Inverted(BOUNDS["union"]).exact_sdf


def test_union_intersection_min_max_and_bounds() -> None:
    a = Sphere((0, 0, 0), 1.0)
    b = Sphere((1.5, 0, 0), 1.0)
    u, i = SurfaceUnion(a, b), Intersection(a, b)
    assert not u.exact_sdf and not i.exact_sdf
    x = np.random.default_rng(6).uniform(-2, 3, size=(100, 3))
    np.testing.assert_array_equal(u.distance(x), np.minimum(a.distance(x), b.distance(x)))
    np.testing.assert_array_equal(i.distance(x), np.maximum(a.distance(x), b.distance(x)))
    # the normal belongs to the active part
    assert np.allclose(u.normal([-3.0, 0, 0]), [-1, 0, 0])
    assert np.allclose(i.normal([-3.0, 0, 0]), [-1, 0, 0])  # farther part b is active
    # intersection (a lens) outside: max(f) under-estimates the true distance. Lens rim is
    # the circle x = 0.75, ρ = sqrt(1 − 0.75²); the true distance from (0.75, 3, 0) is to the rim
    y = np.array([0.75, 3.0, 0.0])
    true = 3.0 - np.sqrt(1 - 0.75**2)
    assert i.distance(y) < true
    # union inside: min(f) is −(depth in one part) ≥ the true signed distance
    mid = np.array([0.75, 0.0, 0.0])  # in the overlap, 0.25 deep in each sphere
    assert u.distance(mid) == pytest.approx(-0.25)
    assert u.distance(mid) > -np.sqrt(1 - 0.75**2)  # true depth: distance to the waist circle


# ------------------------------------------------------------------------------------------
# vectorisation


@pytest.mark.parametrize("name", list(ALL))
@pytest.mark.parametrize("shape", [(3,), (5, 3), (2, 4, 3)])
def test_vectorisation_shapes_and_batch_equals_loop(name: str, shape: tuple[int, ...]) -> None:
    s = ALL[name]
    rng = np.random.default_rng(7)
    x = rng.uniform(-2, 2, size=shape)
    v = rng.normal(size=shape)
    f, n = s.distance_and_normal(x)
    rate = s.normal_rate(x, v)
    assert np.shape(f) == shape[:-1]
    assert np.shape(s.distance(x)) == shape[:-1]
    assert n.shape == shape and s.normal(x).shape == shape and rate.shape == shape
    flat_x, flat_v = x.reshape(-1, 3), v.reshape(-1, 3)
    loop_f = np.array([s.distance(p) for p in flat_x]).reshape(shape[:-1])
    loop_n = np.array([s.normal(p) for p in flat_x]).reshape(shape)
    loop_r = np.array([s.normal_rate(p, w) for p, w in zip(flat_x, flat_v)]).reshape(shape)
    np.testing.assert_allclose(f, loop_f, rtol=0, atol=1e-15)
    np.testing.assert_allclose(n, loop_n, rtol=0, atol=1e-15)
    np.testing.assert_allclose(rate, loop_r, rtol=0, atol=1e-9 if name in FD_NAMES else 1e-15)


def test_bad_point_shapes_raise() -> None:
    for s in ALL.values():
        with pytest.raises(SurfaceError, match=r"x: expected points of shape \(\.\.\., 3\)"):
            s.distance(np.zeros((4, 2)))
        with pytest.raises(SurfaceError, match="xdot"):
            s.normal_rate(np.zeros(3), np.zeros(2))
    with pytest.raises(SurfaceError):
        EXACT["sphere"].normal(1.0)


# ------------------------------------------------------------------------------------------
# value objects, config round trip


@pytest.mark.parametrize("name", list(ANALYTIC))
def test_describe_make_surface_round_trip(name: str) -> None:
    s = ANALYTIC[name]
    spec = s.describe()
    rebuilt = make_surface(spec)
    assert type(rebuilt) is type(s)
    assert rebuilt == s and hash(rebuilt) == hash(s)
    assert rebuilt.describe() == spec
    x = np.random.default_rng(8).uniform(-2, 2, size=(20, 3))
    np.testing.assert_array_equal(rebuilt.distance(x), s.distance(x))
    assert pickle.loads(pickle.dumps(s)) == s
    assert copy.deepcopy(s) == s
    # plain data only (YAML / JSON ready)
    import json

    assert json.loads(json.dumps(spec)) == spec


def test_every_type_round_trips() -> None:
    seen = {make_surface(s.describe()).describe()["type"] for s in ANALYTIC.values()}
    assert seen == {"plane", "sphere", "box", "cylinder", "union", "intersection", "inverted"}


def test_config_form_examples() -> None:
    s = make_surface({"type": "plane", "point": [-0.2, 0, 0], "normal": [1, 0, 0]})
    assert s == Plane((-0.2, 0, 0), (1, 0, 0))
    box = make_surface({"type": "box", "center": [0, 0, 0], "half_extents": [1, 1, 1]})
    np.testing.assert_array_equal(box.describe()["rotation"], np.eye(3))
    cyl = make_surface({"type": "cylinder", "center": [0, 0, 0], "axis": [0, 0, 1], "radius": 1})
    assert isinstance(cyl, Cylinder) and cyl.half_length is None
    nested = make_surface(
        {
            "type": "inverted",
            "surface": {
                "type": "union",
                "parts": [{"type": "sphere", "center": [0, 0, 0], "radius": 1.0}],
            },
        }
    )
    assert nested == Inverted(SurfaceUnion(Sphere((0, 0, 0), 1.0)))
    assert Plane((0, 0, 0), (1, 0, 0)) != Plane((0, 0, 0), (0, 1, 0))
    assert Plane((0, 0, 0), (1, 0, 0)) != Sphere((0, 0, 0), 1.0)


def test_surfaces_are_immutable() -> None:
    s = Sphere((0, 0, 0), 1.0)
    with pytest.raises(AttributeError):
        s._radius = 2.0  # type: ignore[misc]
    with pytest.raises(AttributeError):
        s.extra = 1  # type: ignore[attr-defined]
    plane, box = Plane((0, 0, 0), (1, 0, 0)), Box((0, 0, 0), (1, 1, 1))
    for arr in (s.center, plane.normal_vector, box.rotation, box.half_extents):
        with pytest.raises(ValueError):
            arr[0] = 5.0
    # the constructor copied its input
    c = np.array([1.0, 2.0, 3.0])
    s2 = Sphere(c, 1.0)
    c[0] = 100.0
    assert s2.center[0] == 1.0
    # outputs are fresh, writable arrays
    n = Plane((0, 0, 0), (1, 0, 0)).normal(np.zeros((2, 3)))
    n[0, 0] = 3.0
    assert Plane((0, 0, 0), (1, 0, 0)).normal(np.zeros(3))[0] == 1.0


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ([1, 2], r"surface: expected a mapping"),
        ({"point": [0, 0, 0]}, r"surface\.type: missing"),
        ({"type": "torus"}, r"surface\.type: expected one of .*got 'torus'"),
        ({"type": "function"}, r"cannot be built from a config"),
        ({"type": "sphere", "center": [0, 0, 0], "radius": 1, "colour": 1}, r"surface\.colour"),
        ({"type": "sphere", "center": [0, 0, 0]}, r"surface\.radius: missing"),
        ({"type": "sphere", "center": [0, 0, 0], "radius": -1}, r"surface\.radius: .*-1"),
        ({"type": "sphere", "center": [0, 0, 0], "radius": True}, r"surface\.radius"),
        ({"type": "sphere", "center": [0, 0], "radius": 1}, r"surface\.center: expected 3"),
        ({"type": "sphere", "center": "abc", "radius": 1}, r"surface\.center"),
        ({"type": "plane", "point": [0, 0, 0], "normal": [0, 0, 0]}, r"surface\.normal: .*nonzero"),
        ({"type": "plane", "point": [0, 0, float("nan")], "normal": [1, 0, 0]}, r"surface\.point"),
        (
            {"type": "box", "center": [0, 0, 0], "half_extents": [1, 0, 1]},
            r"surface\.half_extents: expected 3 positive",
        ),
        (
            {"type": "box", "center": [0, 0, 0], "half_extents": [1, 1, 1], "rotation": [[1, 2]]},
            r"surface\.rotation: expected a 3x3",
        ),
        (
            {
                "type": "box",
                "center": [0, 0, 0],
                "half_extents": [1, 1, 1],
                "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]],
            },
            r"surface\.rotation: expected a proper rotation",
        ),
        (
            {
                "type": "box",
                "center": [0, 0, 0],
                "half_extents": [1, 1, 1],
                "rotation": [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]],
            },
            r"surface\.rotation: expected an orthonormal",
        ),
        (
            {"type": "cylinder", "center": [0, 0, 0], "axis": [0, 0, 0], "radius": 1},
            r"surface\.axis",
        ),
        (
            {
                "type": "cylinder",
                "center": [0, 0, 0],
                "axis": [0, 0, 1],
                "radius": 1,
                "half_length": 0,
            },
            r"surface\.half_length",
        ),
        ({"type": "union", "parts": []}, r"surface\.parts: expected at least one"),
        ({"type": "union", "parts": {"type": "sphere"}}, r"surface\.parts: expected a list"),
        (
            {
                "type": "intersection",
                "parts": [
                    {"type": "sphere", "center": [0, 0, 0], "radius": 1},
                    {"type": "sphere", "center": [0, 0, 0], "radius": -2.0},
                ],
            },
            r"surface\.parts\[1\]\.radius: expected a positive finite number, got -2\.0",
        ),
        ({"type": "inverted", "surface": {"type": "plane"}}, r"surface\.surface\.point: missing"),
    ],
)
def test_bad_specs_raise_surface_error_naming_the_key(spec: object, match: str) -> None:
    with pytest.raises(SurfaceError, match=match) as info:
        make_surface(spec)  # type: ignore[arg-type]
    assert isinstance(info.value, InputError)


def test_constructor_errors() -> None:
    with pytest.raises(SurfaceError, match=r"Plane\.normal: expected a nonzero vector"):
        Plane((0, 0, 0), (0, 0, 0))
    with pytest.raises(SurfaceError, match=r"Sphere\.radius"):
        Sphere((0, 0, 0), 0.0)
    with pytest.raises(SurfaceError, match=r"Box\.rotation"):
        Box((0, 0, 0), (1, 1, 1), rotation=2 * np.eye(3))
    with pytest.raises(SurfaceError, match=r"Cylinder\.radius"):
        Cylinder((0, 0, 0), (0, 0, 1), float("inf"))
    with pytest.raises(SurfaceError, match=r"SurfaceUnion\.parts: expected at least one"):
        SurfaceUnion()
    with pytest.raises(SurfaceError, match=r"Intersection\.parts\[1\]: expected a Surface"):
        Intersection(Sphere((0, 0, 0), 1.0), "sphere")  # type: ignore[arg-type]
    with pytest.raises(SurfaceError, match=r"Inverted\.surface"):
        Inverted(3.0)  # type: ignore[arg-type]
    with pytest.raises(SurfaceError, match=r"FromFunction\.f: expected a callable"):
        FromFunction(1.0)  # type: ignore[arg-type]
    with pytest.raises(SurfaceError, match=r"FromFunction\.step"):
        FromFunction(_sdf, step=-1e-6)


def test_rotation_is_projected_onto_so3() -> None:
    rounded = np.round(R_BOX, 7)  # as typed in a YAML file
    b = Box((0, 0, 0), (1, 1, 1), rotation=rounded)
    np.testing.assert_allclose(b.rotation.T @ b.rotation, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(b.rotation, R_BOX, atol=1e-7)
    assert make_surface(b.describe()) == b


# ------------------------------------------------------------------------------------------
# FromFunction


def test_from_function_matches_sphere_and_options() -> None:
    ref = Sphere((0.21, -0.1, 0.3), 0.6)
    x = np.random.default_rng(9).uniform(-2, 2, size=(30, 3))
    for s in (FUNCTIONS["function_fd"], FUNCTIONS["function_grad"]):
        np.testing.assert_allclose(s.distance(x), ref.distance(x), atol=1e-15)
        np.testing.assert_allclose(s.normal(x), ref.normal(x), atol=1e-8)
        np.testing.assert_allclose(
            s.normal_rate(x, x[::-1]), ref.normal_rate(x, x[::-1]), atol=1e-5
        )
    scalar = FromFunction(
        lambda p: float(np.linalg.norm(p - [0.21, -0.1, 0.3]) - 0.6), vectorized=False
    )
    np.testing.assert_allclose(scalar.distance(x), ref.distance(x), atol=1e-15)
    np.testing.assert_allclose(
        scalar.normal(x.reshape(5, 6, 3)), ref.normal(x).reshape(5, 6, 3), atol=1e-8
    )
    assert not scalar.exact_sdf
    spec = FUNCTIONS["function_grad"].describe()
    assert spec["type"] == "function" and spec["function"] == "_sdf"
    assert spec["gradient"] == "_sdf_grad"
    with pytest.raises(SurfaceError, match="cannot be built"):
        make_surface(spec)
    assert FromFunction(_sdf) == FromFunction(_sdf) and FromFunction(_sdf) != FromFunction(
        _ellipsoid
    )


def test_from_function_errors() -> None:
    flat = FromFunction(lambda p: np.zeros(p.shape[:-1]))
    with pytest.raises(SurfaceError, match="gradient vanishes"):
        flat.normal([0.1, 0.2, 0.3])
    wrong = FromFunction(lambda p: np.zeros(2))
    with pytest.raises(SurfaceError, match=r"returned shape \(2,\)"):
        wrong.distance(np.zeros((4, 3)))


def test_runtime_protocol() -> None:
    for s in ALL.values():
        assert isinstance(s, Surface)
    assert not isinstance(object(), Surface)


def test_union_is_a_deprecated_alias_of_surface_union() -> None:
    import impactpb
    from impactpb import surfaces

    for _ in range(2):  # every access warns (the alias is not cached)
        with pytest.warns(DeprecationWarning, match=r"impactpb\.surfaces\.SurfaceUnion"):
            assert surfaces.Union is SurfaceUnion
        with pytest.warns(DeprecationWarning, match=r"impactpb\.SurfaceUnion"):
            assert impactpb.Union is SurfaceUnion
    with pytest.warns(DeprecationWarning, match="SurfaceUnion"):
        from impactpb.surfaces import Union
    assert Union is SurfaceUnion
    assert impactpb.SurfaceUnion is SurfaceUnion
    assert "Union" not in surfaces.__all__ and "SurfaceUnion" in surfaces.__all__
    spec = {"type": "union", "parts": [{"type": "sphere", "center": [0, 0, 0], "radius": 1.0}]}
    assert type(make_surface(spec)) is SurfaceUnion  # the config keeps `type: union`
    with pytest.raises(AttributeError, match="NoSuchSurface"):
        getattr(surfaces, "NoSuchSurface")
