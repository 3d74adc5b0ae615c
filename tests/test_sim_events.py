"""Event math (impactpb.sim.events) and event times against closed forms.

Oracles: numpy polynomials for the Hermite interpolant, known roots for Brent, and the
closed-form impact times of a 1-joint pendulum spinning at constant speed (no gravity) in
front of planes at known angles, including a grazing plane that the tip dips into for less
than one RK4 step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from impactpb.control import ZeroTorque
from impactpb.robot import Robot
from impactpb.sim import InitialState, Plant, SimSettings, simulate
from impactpb.sim.events import Crossing, find_first_crossing
from impactpb.sim.hermite import (
    DIP_SAFETY,
    dip_margin,
    hermite_coefficients,
    hermite_critical_points,
    hermite_lower_bound,
    hermite_third,
)
from impactpb.sim.roots import brent_root, grid_spacing, snap_root
from impactpb.surfaces import Plane

finite = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False)


# ------------------------------------------------------------------------------ Hermite


@given(f0=finite, fd0=finite, f1=finite, fd1=finite, h=st.floats(1e-4, 1.0))
@settings(max_examples=200, deadline=None)
def test_hermite_interpolates_end_values_and_slopes(
    f0: float, fd0: float, f1: float, fd1: float, h: float
) -> None:
    a, b, c, d = hermite_coefficients(f0, fd0, f1, fd1, h)
    p = np.polynomial.Polynomial([d, c / h, b / h**2, a / h**3])  # in tau
    dp = p.deriv()
    scale = 1.0 + abs(f0) + abs(f1) + h * (abs(fd0) + abs(fd1))
    assert p(0.0) == pytest.approx(f0, abs=1e-12 * scale)
    assert p(h) == pytest.approx(f1, abs=1e-12 * scale)
    assert dp(0.0) == pytest.approx(fd0, abs=1e-12 * scale / h)
    assert dp(h) == pytest.approx(fd1, abs=1e-12 * scale / h)


@given(f0=finite, fd0=finite, f1=finite, fd1=finite, h=st.floats(1e-4, 1.0))
@settings(max_examples=200, deadline=None)
def test_hermite_critical_points_and_lower_bound(
    f0: float, fd0: float, f1: float, fd1: float, h: float
) -> None:
    a, b, c, d = hermite_coefficients(f0, fd0, f1, fd1, h)
    p = np.polynomial.Polynomial([d, c / h, b / h**2, a / h**3])
    crit = hermite_critical_points(f0, fd0, f1, fd1, h)
    scale = 1.0 + abs(f0) + abs(f1) + h * (abs(fd0) + abs(fd1))
    for tau, value, is_min in crit:
        assert 0.0 < tau < h
        assert value == pytest.approx(p(tau), abs=1e-9 * scale)
        assert abs(p.deriv()(tau)) <= 1e-7 * scale / h
        curvature = p.deriv(2)(tau)
        if abs(curvature) > 1e-9 * scale / h**2:  # a double root has no definite type
            assert is_min == (curvature > 0.0)
    # the true minimum on a dense grid is never below the cheap bound
    grid = np.linspace(0.0, h, 2001)
    assert p(grid).min() >= hermite_lower_bound(f0, fd0, f1, fd1, h) - 1e-9 * scale
    # and the exact minimum is an end point or one of the critical points
    candidates = [f0, f1] + [v for _, v, _ in crit]
    assert p(grid).min() >= min(candidates) - 1e-9 * scale


def test_hermite_lower_bound_of_a_batch_matches_scalar() -> None:
    rng = np.random.default_rng(0)
    f0, fd0, f1, fd1 = rng.normal(size=(4, 50))
    out = hermite_lower_bound(f0, fd0, f1, fd1, 0.01)
    ref = [hermite_lower_bound(*args, 0.01) for args in zip(f0, fd0, f1, fd1)]
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-15)


# ------------------------------------------------------------------------------ Brent


@pytest.mark.parametrize(
    ("fun", "a", "b", "root"),
    [
        (lambda x: x**3 - 2.0, 0.0, 2.0, 2.0 ** (1 / 3)),
        (lambda x: math.cos(x) - x, 0.0, 1.0, 0.7390851332151607),
        (lambda x: math.exp(x) - 1e-3, -10.0, 1.0, math.log(1e-3)),
        (lambda x: (x - 0.3) ** 3, 0.0, 1.0, 0.3),  # triple root: slow, still bracketed
        (lambda x: 1.0 if x < 0.123456 else -1.0, 0.0, 1.0, 0.123456),  # discontinuous
    ],
)
def test_brent_root_brackets_the_root(
    fun: Callable[[float], float], a: float, b: float, root: float
) -> None:
    fa, fb = fun(a), fun(b)
    x_pos, f_pos, x_neg, f_neg = brent_root(fun, a, b, fa, fb, 1e-12)
    assert f_pos > 0.0 >= f_neg
    assert fun(x_pos) == f_pos and fun(x_neg) == f_neg
    assert abs(x_pos - x_neg) <= 1e-12
    assert min(x_pos, x_neg) - 1e-15 <= root <= max(x_pos, x_neg) + 1e-15


def test_brent_root_rejects_a_non_bracket() -> None:
    with pytest.raises(ValueError, match="no sign change"):
        brent_root(lambda x: x * x + 1.0, -1.0, 1.0, 2.0, 2.0, 1e-12)
    with pytest.raises(ValueError, match="xtol"):
        brent_root(lambda x: x, -1.0, 1.0, -1.0, 1.0, 0.0)


# ------------------------------------------------------------------------------ first crossing


def _gap(f: Callable[[Any], Any]) -> Callable[[float], tuple[float, float]]:
    """Callback from an analytic f(tau), with the derivative by complex step."""

    def g(tau: float) -> tuple[float, float]:
        return f(tau), (f(complex(tau, 1e-30)).imag / 1e-30)

    return g


def _search(f: Callable[[Any], Any], h: float, armed: bool = True) -> Crossing:
    g = _gap(f)
    f0, fd0 = g(0.0)
    f1, fd1 = g(h)
    return find_first_crossing(
        g, h, f0, fd0, f1, fd1, armed, margin=1e-10, f_arm=1e-12, xtol=1e-13
    )


def test_first_crossing_of_a_monotone_approach() -> None:
    res = _search(lambda t: 0.3e-3 - 0.5 * t, 1e-3)
    assert res.kind == "impact"
    assert res.tau == pytest.approx(0.6e-3, abs=1e-13)


def test_first_crossing_of_a_dip_with_both_ends_outside() -> None:
    # f(t) = (t - 5e-4)^2 - 1e-8: inside for |t - 5e-4| < 1e-4, outside at both ends
    res = _search(lambda t: (t - 5e-4) ** 2 - 1e-8, 1e-3)
    assert res.kind == "impact"
    assert res.tau == pytest.approx(4e-4, abs=1e-12)


def test_first_crossing_is_the_first_of_two_roots() -> None:
    # path dips in, comes out, and is inside again at the end: the first root is wanted
    res = _search(lambda t: -(t - 2e-4) * (t - 5e-4) * (t - 9e-4) * 1e6, 1e-3)
    assert res.kind == "impact"
    assert res.tau == pytest.approx(2e-4, abs=1e-12)


def test_hermite_false_alarm_is_no_event() -> None:
    # minimum at +5e-11 (below the margin, above the surface): the search must say none
    res = _search(lambda t: (t - 5e-4) ** 2 * 1e-3 + 5e-11, 1e-3)
    assert res.kind == "none"
    assert res.evaluations > 0


def test_unarmed_start_is_not_an_impact() -> None:
    # the robot leaves the surface (f0 = 0, fdot0 > 0): no event although f0 <= 0
    res = _search(lambda t: 0.2 * t - 50.0 * t * t, 1e-3, armed=False)
    assert res.kind == "none"


def test_unarmed_start_then_return_is_an_impact() -> None:
    # leaves at 0.01 m/s, comes back at t = 2e-3 * 0.5 = 1e-3 ... inside the step of 2e-3
    res = _search(lambda t: 0.01 * t - 10.0 * t * t, 2e-3, armed=False)
    assert res.kind == "impact"
    assert res.tau == pytest.approx(1e-3, abs=1e-12)


def test_unarmed_robot_that_never_leaves_is_a_landing() -> None:
    res = _search(lambda t: -1e-3 * t * t, 1e-3, armed=False)
    assert res.kind == "landing"
    assert res.tau == 0.0


# ------------------------------------------------------------------------------ pendulum


L = 0.5  # tip radius of robots/pendulum_1link.urdf [m]


@pytest.fixture(scope="module")
def spinning_pendulum(robots_dir: Path) -> Robot:
    """The 1-link pendulum without gravity: q̈ = 0, so q = q0 + ω t exactly."""
    return Robot.from_urdf(
        robots_dir / "pendulum_1link.urdf", tip_frame="tip", gravity=(0, 0, 0), damping=(0.0,)
    )


def _wall(alpha: float, d: float) -> Plane:
    """The line u·x = d, u = (cos α, sin α), free on the side of the origin (f = d − u·x)."""
    u = np.array([math.cos(alpha), math.sin(alpha), 0.0])
    return Plane(point=d * u, normal=-u)


@pytest.mark.parametrize(
    ("alpha", "d", "omega", "theta0"),
    [
        (0.3, 0.3, 2.0 * math.pi, 0.3 + math.pi - 1.0),
        (1.7, 0.1, -2.5 * math.pi, 1.7 + math.pi + 0.5),
        (-2.5, -0.2, 3.0 * math.pi, -2.5 + math.pi + 0.3),
    ],
)
def test_pendulum_impact_times_match_closed_form(
    spinning_pendulum: Robot, alpha: float, d: float, omega: float, theta0: float
) -> None:
    """Constant ω, e = 1: the tip bounces between the two contact angles α ± β."""
    beta = math.acos(d / L)
    lo, hi = alpha + beta, alpha + 2.0 * math.pi - beta  # the free arc
    assert lo < theta0 < hi
    arc = hi - lo
    first = (hi - theta0) / omega if omega > 0 else (lo - theta0) / omega
    expected = first + arc / abs(omega) * np.arange(20)
    plant = Plant(spinning_pendulum, _wall(alpha, d), 1.0)
    traj = simulate(
        plant,
        ZeroTorque(1),
        None,
        InitialState([theta0], [omega]),
        SimSettings(duration=float(expected[-1] + 0.5 * arc / abs(omega))),
    )
    assert traj.n_impacts == 20
    err = np.abs(traj.impact_t - expected).max()
    assert err <= 1e-9, err
    # the tip is on the wall at every impact and the speed flips exactly
    np.testing.assert_allclose(np.abs(traj.impact_v_pre[:, 0]), abs(omega), rtol=1e-12)
    np.testing.assert_allclose(traj.impact_v_post[:, 0], -traj.impact_v_pre[:, 0], rtol=1e-12)
    np.testing.assert_allclose(traj.cycle_times[1:], arc / abs(omega), atol=1e-10)
    assert traj.sdf.min() >= -1e-9


def test_grazing_dip_inside_one_step_is_not_missed(spinning_pendulum: Robot) -> None:
    """The tip circle enters the wall by 1e-7 m for 0.63 ms, centred inside a 1 ms step."""
    delta = 1e-7
    alpha = 0.4
    d = L - delta
    omega = 2.0
    beta = math.acos(d / L)  # half-angle of the arc inside the wall
    h = 1e-3
    # put the dip centre (θ = α) in the middle of step 100
    t_centre = 100.5 * h
    theta0 = alpha - omega * t_centre
    t_in = t_centre - beta / omega
    assert beta / omega < 0.5 * h  # both step ends outside: only the dip test can see it

    def f_exact(t: float) -> float:
        return d - L * math.cos(theta0 + omega * t - alpha)

    assert f_exact(100 * h) > 0.0 and f_exact(101 * h) > 0.0

    plant = Plant(spinning_pendulum, _wall(alpha, d), 1.0)
    traj = simulate(
        plant, ZeroTorque(1), None, InitialState([theta0], [omega]), SimSettings(duration=0.2)
    )
    assert traj.n_impacts == 1
    assert abs(traj.impact_t[0] - t_in) <= 1e-9
    assert traj.impact_v_post[0, 0] == pytest.approx(-omega, rel=1e-12)
    assert traj.sdf.min() >= -1e-9


def test_near_miss_within_the_dip_margin_is_no_impact(spinning_pendulum: Robot) -> None:
    """The circle passes 2e-11 m outside the wall: flagged by the Hermite test, no impact."""
    alpha, omega, h = 0.4, 2.0, 1e-3
    d = L + 2e-11
    theta0 = alpha - omega * 100.5 * h
    plant = Plant(spinning_pendulum, _wall(alpha, d), 1.0)
    traj = simulate(
        plant, ZeroTorque(1), None, InitialState([theta0], [omega]), SimSettings(duration=0.2)
    )
    assert traj.n_impacts == 0
    assert traj.sdf.min() > 0.0
    assert traj.meta["event_evaluations"] > 0  # the search ran and found the path outside


def test_snap_root_is_canonical_and_unbiased() -> None:
    spacing = grid_spacing(1e-12)
    assert spacing <= 0.5e-12 and math.log2(spacing).is_integer()
    for offset in (0.1, 0.4, 0.6, 0.9):  # root at a fraction of a grid cell
        root = (math.floor(0.3e-3 / spacing) + offset) * spacing

        def g(t: float, root: float = root) -> float:  # a smooth, curved crossing
            return (root - t) * (1.0 + 3.0e3 * (t - root)) + 1e-17 * math.sin(1e15 * t)

        # two brackets from different iteration paths snap to the same grid point
        a = snap_root(root - 3e-13, g(root - 3e-13), root + 2e-13, g(root + 2e-13), spacing)
        b = snap_root(root - 1e-13, g(root - 1e-13), root + 4e-13, g(root + 4e-13), spacing)
        assert a == b and (a / spacing).is_integer()
        assert abs(a - root) <= 0.5 * spacing * (1 + 1e-9)  # the nearest grid point
        # the bracket brent_root returns for the same root snaps there too
        bracket = brent_root(g, root - 1e-4, root + 2e-4, g(root - 1e-4), g(root + 2e-4), 5e-13)
        assert snap_root(*bracket, spacing) == a
    # a limit below the grid point, a reversed bracket or no sign change keep the bracket end
    root = 0.3e-3 + 1.234e-13
    assert snap_root(root - 1e-13, 1e-13, root + 1e-14, -1e-14, spacing,
                     limit=root + 1e-14) == root + 1e-14
    assert snap_root(root + 1e-13, 1e-13, root, -1e-14, spacing) == root
    assert snap_root(root - 1e-13, 1e-13, root, 1e-14, spacing) == root


GRAZE_OMEGA = 5.0  # [rad/s]: the Hermite error L (ω h)⁴ / 384 is 5e-6 m at 20 Hz


def _graze(
    spinning_pendulum: Robot, rate: float, delta: float, frac: float
) -> tuple[Any, float]:
    """The tip circle enters a wall by ``delta`` [m] (< 0: passes outside), the dip centred
    at ``frac`` of a step.

    Returns the trajectory of the run up to just after the dip and the closed-form entry time.
    """
    alpha, omega, h = 0.4, GRAZE_OMEGA, 1.0 / rate
    d = L - delta
    beta = math.acos(min(d / L, 1.0))  # half-angle of the arc inside the wall
    t_centre = (max(10, math.ceil(beta / omega / h) + 5) + frac) * h
    theta0 = alpha - omega * t_centre
    plant = Plant(spinning_pendulum, _wall(alpha, d), 1.0)
    settings = SimSettings(duration=t_centre + 0.5 * h, control_rate=rate)
    traj = simulate(plant, ZeroTorque(1), None, InitialState([theta0], [omega]), settings)
    return traj, t_centre - beta / omega


@pytest.mark.parametrize("frac", [0.5, 0.13, 0.91])
@pytest.mark.parametrize("delta", [1e-11, 1e-9, 1e-7, 1e-5, 1e-3])
@pytest.mark.parametrize("rate", [20.0, 100.0, 1000.0])
def test_grazing_dips_are_found_at_any_step(
    spinning_pendulum: Robot, rate: float, delta: float, frac: float
) -> None:
    """Dips far shallower than the Hermite interpolant's own error are still found."""
    traj, t_in = _graze(spinning_pendulum, rate, delta, frac)
    assert traj.n_impacts == 1
    assert abs(traj.impact_t[0] - t_in) <= 1e-9


@pytest.mark.parametrize("rate", [20.0, 100.0])
def test_grazing_near_miss_at_a_coarse_step_is_no_impact(
    spinning_pendulum: Robot, rate: float
) -> None:
    """The circle passes 1e-11 m outside the wall: searched (the margin), no impact."""
    traj, _ = _graze(spinning_pendulum, rate, -1e-11, 0.13)
    assert traj.n_impacts == 0
    assert traj.meta["event_evaluations"] > 0


def test_dip_margin_grows_with_the_step_error() -> None:
    """The margin estimates h⁴ max|f⁗| / 384 of f = −L cos(ω t) (safety DIP_SAFETY)."""
    omega = GRAZE_OMEGA
    for h in (0.05, 0.01, 0.001):
        t = np.array([-h, 0.0, h])
        f, fd = -L * np.cos(omega * t), L * omega * np.sin(omega * t)
        prev = hermite_third(f[0], fd[0], f[1], fd[1], h)
        this = hermite_third(f[1], fd[1], f[2], fd[2], h)
        margin = float(dip_margin(this, prev, h, 0.0))
        bound = L * omega**4 * h**4 / 384.0
        assert DIP_SAFETY * bound * 0.9 <= margin <= DIP_SAFETY * bound * 1.1
        assert float(dip_margin(this, math.nan, h, 1e-10)) > 1e-10  # no history: own scale
