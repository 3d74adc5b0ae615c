"""Tests of impactpb.control: gains, PD (20), repetitive controller (32)-(33)."""

from __future__ import annotations

import ast
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import impactpb.control as control
from impactpb.control import (
    Controller,
    CycleMemory,
    PassivityPD,
    RepetitiveController,
    ZeroTorque,
    validate_gain,
)
from impactpb.errors import ConfigError

CONTROL_DIR = Path(control.__file__).parent

#: The literal law (33): the error of the same tick, no robustness filter, no leakage.
LITERAL: dict[str, Any] = {"update": "literal", "filter": "none", "leakage": 0.0}

# ----------------------------------------------------------------------------- model-free


ALLOWED_IMPORTS = {
    "__future__", "abc", "dataclasses", "math", "typing", "numpy", "impactpb.errors",
}


def _imported_modules(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative import: resolve inside impactpb.control
                names.append("impactpb.control" + ("." + node.module if node.module else ""))
            else:
                assert node.module is not None
                names.append(node.module)
    return names


def test_control_is_model_free() -> None:
    files = sorted(CONTROL_DIR.glob("*.py"))
    assert {p.name for p in files} >= {"__init__.py", "base.py", "pd.py", "repetitive.py"}
    for path in files:
        for name in _imported_modules(path):
            ok = (
                name in ALLOWED_IMPORTS
                or name.startswith("numpy.")
                or name == "impactpb.control"
                or name.startswith("impactpb.control.")
            )
            assert ok, f"{path.name} imports {name!r}, which is not model-free"
            assert "pinocchio" not in name and name not in {"pin", "impactpb.robot"}
    code = (
        "import sys, impactpb.control\n"
        "bad = [m for m in ('pinocchio', 'impactpb.robot', 'impactpb.impact', "
        "'impactpb.surfaces') if m in sys.modules]\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert out.stdout.strip() == "", f"importing impactpb.control loaded {out.stdout.strip()}"


def test_controllers_satisfy_protocol() -> None:
    ctrls = [
        ZeroTorque(2),
        PassivityPD([5, 2], [25, 4]),
        RepetitiveController([5, 2], [25, 4], 5.0, 1.0, 1e-3, 1.3),
    ]
    for c in ctrls:
        assert isinstance(c, Controller)
        assert c.n == 2


# ----------------------------------------------------------------------------- gains


def test_gain_forms() -> None:
    g = validate_gain(3.0, "kv", 2)
    assert g.is_diagonal and np.array_equal(g.matrix, 3.0 * np.eye(2))
    g = validate_gain([5, 2], "kv", 2)
    assert g.is_diagonal and g.diagonal is not None
    assert np.array_equal(g.diagonal, [5.0, 2.0])
    full = np.array([[2.0, 0.5], [0.5, 1.0]])
    g = validate_gain(full, "kp", 2)
    assert not g.is_diagonal and np.array_equal(g.matrix, full)
    g = validate_gain(np.diag([1.0, 4.0]), "kp")  # a diagonal matrix becomes diagonal
    assert g.is_diagonal and g.n == 2
    assert not g.matrix.flags.writeable
    assert g.diagonal is not None and not g.diagonal.flags.writeable
    x = np.array([[1.0, 2.0], [3.0, -1.0]])
    np.testing.assert_array_equal(validate_gain(full, "kp").apply(x), x @ full.T)


@pytest.mark.parametrize(
    ("value", "n", "message"),
    [
        ([1, 2, 3], 2, "controller.kv: expected 2 values for a 2-joint robot, got 3"),
        (np.eye(3), 2, "expected a scalar, 2 values or a 2x2 matrix for a 2-joint robot, got "
                       "shape (3, 3)"),
        ([1.0, float("nan")], 2, "expected finite values"),
        ([1.0, float("inf")], 2, "expected finite values"),
        ([1.0, -2.0], 2, "expected non-negative gains, got -2 for joint 1"),
        ([[1.0, 0.3], [0.0, 1.0]], 2, "expected a symmetric matrix"),
        ([[1.0, 2.0], [2.0, 1.0]], 2, "positive (semi)definite matrix, got smallest eigenvalue -1"),
        ([[1.0, float("nan")], [float("nan"), 1.0]], 2, "expected finite values"),
        ("fast", 2, "expected a number"),
        (np.ones((2, 2, 2)), 2, "expected a scalar, a vector or a matrix"),
        (2.0, None, "a scalar gain needs the number of joints n"),
        ([], None, "expected at least one value"),
    ],
)
def test_gain_rejections(value: object, n: int | None, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        validate_gain(value, "kv", n)  # type: ignore[arg-type]
    assert info.value.field == "controller.kv"
    assert message in str(info.value)


def test_gain_prefix_and_controller_messages() -> None:
    with pytest.raises(ConfigError, match=r"^ctl\.kp: expected 2 values"):
        validate_gain([1, 2, 3], "kp", 2, prefix="ctl.")
    with pytest.raises(ConfigError, match="controller.kp: expected 2 values for a 2-joint robot"):
        PassivityPD([5, 2], [25, 4, 1])
    with pytest.raises(ConfigError, match="controller.n"):
        PassivityPD(1.0, 2.0)
    assert PassivityPD(1.0, 2.0, n=3).n == 3
    with pytest.raises(ConfigError, match="controller.alpha: expected a non-negative number"):
        RepetitiveController([5, 2], [25, 4], -1.0, 1.0, 1e-3, 1.3)
    with pytest.raises(ConfigError, match="controller.beta: expected a finite number"):
        RepetitiveController([5, 2], [25, 4], 5.0, float("nan"), 1e-3, 1.3)
    with pytest.raises(ConfigError, match="controller.dt: expected a positive number"):
        RepetitiveController([5, 2], [25, 4], 5.0, 1.0, 0.0, 1.3)
    with pytest.raises(ConfigError, match="controller.horizon: expected at least one"):
        RepetitiveController([5, 2], [25, 4], 5.0, 1.0, 1e-3, 1e-4)
    with pytest.raises(ConfigError, match="controller.dt: .* grid points"):
        RepetitiveController([5, 2], [25, 4], 5.0, 1.0, 1e-9, 100.0)
    with pytest.raises(ConfigError, match="controller.n"):
        ZeroTorque(0)


# ----------------------------------------------------------------------------- PD (20)


def test_pd_sign_and_value() -> None:
    pd = PassivityPD([5.0, 2.0], [25.0, 4.0])
    q = np.array([[0.1, -0.2]])
    q_d = np.array([[0.0, 0.1]])
    v = np.array([[1.0, 0.5]])
    v_d = np.array([[0.5, 1.5]])
    tau = pd.torque(np.zeros(1), q, v, q_d, v_d)
    # eq. (20): tau = -Kv (v - v_d) - Kp (q - q_d)
    expected = np.array([[-5.0 * 0.5 - 25.0 * 0.1, -2.0 * (-1.0) - 4.0 * (-0.3)]])
    np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-14)
    # a positive error gives a restoring (negative) torque
    tau = pd.torque(np.zeros(1), np.array([[0.1, 0.1]]), np.zeros((1, 2)), np.zeros((1, 2)),
                    np.zeros((1, 2)))
    assert np.all(tau < 0)


def test_pd_full_matrix_and_batch_rows_independent() -> None:
    rng = np.random.default_rng(0)
    a = rng.normal(size=(3, 3))
    kv = a @ a.T + 0.1 * np.eye(3)
    kp = np.diag([3.0, 2.0, 1.0]) + 0.2
    pd = PassivityPD(kv, kp)
    assert not pd.kv.is_diagonal
    b = 5
    q, v, q_d, v_d = (rng.normal(size=(b, 3)) for _ in range(4))
    tau = pd.torque(np.zeros(b), q, v, q_d, v_d)
    for i in range(b):
        row = pd.torque(np.zeros(1), q[i : i + 1], v[i : i + 1], q_d[i : i + 1], v_d[i : i + 1])
        np.testing.assert_allclose(tau[i], row[0], rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(tau[i], -kv @ (v[i] - v_d[i]) - kp @ (q[i] - q_d[i]),
                                   rtol=1e-12, atol=1e-12)


def test_pd_shape_errors() -> None:
    pd = PassivityPD([5.0, 2.0], [25.0, 4.0])
    z = np.zeros((2, 2))
    with pytest.raises(ConfigError, match=r"torque.q: expected shape \(B, 2\), got \(2,\)"):
        pd.torque(np.zeros(1), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2))
    with pytest.raises(ConfigError, match=r"torque.v_d: expected shape \(2, 2\)"):
        pd.torque(np.zeros(2), z, z, z, np.zeros((2, 3)))
    with pytest.raises(ConfigError, match=r"torque.s: expected shape \(2,\)"):
        pd.torque(np.zeros(3), z, z, z, z)


def test_zero_torque() -> None:
    c = ZeroTorque(3)
    c.reset(4)
    tau = c.torque(np.zeros(4), np.ones((4, 3)), np.ones((4, 3)), np.zeros((4, 3)),
                   np.zeros((4, 3)))
    assert tau.shape == (4, 3) and not tau.any()
    with pytest.raises(ConfigError, match="reset.batch_size"):
        c.reset(0)


# ----------------------------------------------------------------------------- repetitive


def _run_cycle(
    ctrl: RepetitiveController,
    length: float,
    offset: float,
    dv_of_s: object,
    dq_of_s: object = None,
) -> list[tuple[float, np.ndarray]]:
    """Call the controller at ticks s = offset + k dt < length, then end the cycle."""
    dt = ctrl.dt
    out = []
    k = 0
    while True:
        s = offset + k * dt
        if s >= length:
            break
        n = ctrl.n
        dv = np.full((1, n), dv_of_s(s))  # type: ignore[operator]
        dq = np.zeros((1, n)) if dq_of_s is None else np.full((1, n), dq_of_s(s))  # type: ignore[operator]
        tau = ctrl.torque(np.array([s]), dq, dv, np.zeros((1, n)), np.zeros((1, n)))
        out.append((s, tau[0].copy()))
        k += 1
    ctrl.end_cycle(np.array([0]), np.array([length]))
    return out


def test_fig3_variable_cycle_rule() -> None:
    """Paper Fig. 3: T1 = 0.8, T2 = 1.1, T3 = 0.9 -> in cycle 4, m = 3, 2, none."""
    dt = 0.01
    ctrl = RepetitiveController(0.0, 0.0, alpha=0.0, beta=1.0, dt=dt, horizon=1.3, n=1,
                                **LITERAL)
    ctrl.reset(1)
    lengths = [0.8, 1.1, 0.9]
    errors = [1.0, 10.0, 100.0]  # distinct, identifiable velocity errors per cycle
    offsets = [0.3 * dt, 0.7 * dt, 0.5 * dt]  # impacts between ticks
    for length, err, off in zip(lengths, errors, offsets, strict=True):
        _run_cycle(ctrl, length, off, lambda s, e=err: e)
    np.testing.assert_allclose(ctrl.cycle_history[0], lengths)
    # Independent oracle: eq. (33) written recursively with the paper's m(t) rule.

    def u(i: int, s: float) -> float:
        ms = [m for m in range(1, i) if lengths[m - 1] >= s]
        if not ms:
            return 0.0
        m = max(ms)
        return u(m, s) - 1.0 * errors[m - 1]

    probes = np.concatenate(
        [np.linspace(0.02, 0.78, 9), np.linspace(0.82, 0.88, 4), np.linspace(0.92, 1.08, 5),
         np.linspace(1.12, 1.29, 5)]
    )
    for s in probes:
        expected = u(4, s)
        got = ctrl.feedforward(s, robot=0)[0]
        assert got == pytest.approx(expected, abs=1e-12), f"s = {s}"
        # and the value the controller itself applies in cycle 4 (zero gains: tau = u_4)
    # m = 3 for s <= 0.9 (chain 3 -> 2 -> 1 below 0.8), m = 2 for 0.9 < s <= 1.1, none after
    assert ctrl.feedforward(0.5, robot=0)[0] == pytest.approx(-111.0)
    assert ctrl.feedforward(0.85, robot=0)[0] == pytest.approx(-110.0)
    assert ctrl.feedforward(1.0, robot=0)[0] == pytest.approx(-10.0)
    assert ctrl.feedforward(1.2, robot=0)[0] == 0.0
    # the torque applied during cycle 4 equals u_4 (gains are zero)
    taus = _run_cycle(ctrl, 1.25, 0.2 * dt, lambda s: 0.0)
    for s, tau in taus:
        if min(abs(s - b) for b in (0.8, 0.9, 1.1)) > dt:
            assert tau[0] == pytest.approx(u(4, s), abs=1e-12), f"s = {s}"


def test_record_uses_alpha_and_beta() -> None:
    ctrl = RepetitiveController([2.0], [3.0], alpha=5.0, beta=0.5, dt=0.01, horizon=1.0,
                                **LITERAL)
    _run_cycle(ctrl, 0.5, 0.0, lambda s: 0.2, lambda s: 0.1)
    # w_1 = 0 - beta (dv + alpha dq) = -0.5 (0.2 + 0.5) = -0.35
    assert ctrl.feedforward(0.25, robot=0)[0] == pytest.approx(-0.35, abs=1e-14)
    # cycle 2: tau = -kv dv - kp dq + u_2 with u_2 = -0.35
    tau = ctrl.torque(np.array([0.25]), np.array([[0.1]]), np.array([[0.2]]),
                      np.zeros((1, 1)), np.zeros((1, 1)))
    assert tau[0, 0] == pytest.approx(-2.0 * 0.2 - 3.0 * 0.1 - 0.35, abs=1e-14)


def test_entries_after_cycle_end_not_committed_and_beyond_horizon() -> None:
    ctrl = RepetitiveController([0.0], [0.0], alpha=0.0, beta=1.0, dt=0.01, horizon=0.5,
                                **LITERAL)
    one = np.ones((1, 1))
    zero = np.zeros((1, 1))
    ctrl.torque(np.array([0.2]), zero, one, zero, zero)
    ctrl.torque(np.array([0.31]), zero, one, zero, zero)  # evaluated after the impact at 0.3
    tau = ctrl.torque(np.array([0.6]), zero, one, zero, zero)  # beyond the horizon
    assert ctrl.cycle_memory.last_indices[0] == -1
    assert tau[0, 0] == 0.0
    ctrl.end_cycle(np.array([0]), np.array([0.3]))
    mem = ctrl.memory[0, :, 0]
    # grid points 0 .. 30 (phases <= T = 0.3) take the only sample of the cycle
    np.testing.assert_array_equal(mem[:31], -1.0)
    assert mem[31] == 0.0  # s = 0.31 > T = 0.3: not part of the cycle
    assert np.count_nonzero(mem) == 31
    assert ctrl.feedforward(0.6, robot=0)[0] == 0.0
    assert ctrl.feedforward(np.array([0.2, 0.55]), robot=0)[:, 0].tolist() == [-1.0, 0.0]


def test_batch_rows_independent_and_history() -> None:
    ctrl = RepetitiveController([1.0, 1.0], [1.0, 1.0], alpha=1.0, beta=1.0, dt=0.01,
                                horizon=1.0, **LITERAL)
    ctrl.reset(3)
    q = np.array([[0.1, 0.0], [0.0, 0.2], [0.3, 0.3]])
    z = np.zeros((3, 2))
    tau0 = ctrl.torque(np.array([0.1, 0.2, 0.3]), q, z, z, z)
    ctrl.end_cycle(np.array([1]), np.array([0.5]))
    mem = ctrl.memory
    assert mem.shape == (3, ctrl.cycle_memory.size, 2)
    assert not mem[0].any() and not mem[2].any()
    np.testing.assert_allclose(mem[1, 20], -1.0 * (0.0 + 1.0 * q[1]))
    assert [len(h) for h in ctrl.cycle_history] == [0, 1, 0]
    # the same state now gets a different torque on robot 1 only
    tau1 = ctrl.torque(np.array([0.1, 0.2, 0.3]), q, z, z, z)
    np.testing.assert_array_equal(tau1[[0, 2]], tau0[[0, 2]])
    np.testing.assert_allclose(tau1[1], tau0[1] + mem[1, 20])
    ff = ctrl.feedforward(np.array([0.2, 0.9]))
    assert ff.shape == (3, 2, 2)
    with pytest.raises(ConfigError, match=r"torque.q: expected 3 rows"):
        ctrl.torque(np.zeros(1), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros((1, 2)),
                    np.zeros((1, 2)))


def test_end_cycle_validation() -> None:
    ctrl = RepetitiveController(1.0, 1.0, 1.0, 1.0, 0.01, 1.0, n=2)
    ctrl.reset(2)
    with pytest.raises(ConfigError, match=r"end_cycle.robots: expected indices in \[0, 2\)"):
        ctrl.end_cycle(np.array([2]), np.array([1.0]))
    with pytest.raises(ConfigError, match="repeated"):
        ctrl.end_cycle(np.array([1, 1]), np.array([1.0, 1.0]))
    with pytest.raises(ConfigError, match="end_cycle.cycle_time: expected positive"):
        ctrl.end_cycle(np.array([0]), np.array([-1.0]))
    with pytest.raises(ConfigError, match="end_cycle.cycle_time: expected shape"):
        ctrl.end_cycle(np.array([0, 1]), np.array([1.0]))
    with pytest.raises(ConfigError, match="int indices"):
        ctrl.end_cycle(np.array([0.5]), np.array([1.0]))
    ctrl.end_cycle(np.array([], dtype=int), np.array([]))  # nothing ended: no-op
    assert [len(h) for h in ctrl.cycle_history] == [0, 0]


def test_reset_clears_memory_and_views_are_read_only() -> None:
    ctrl = RepetitiveController(1.0, 1.0, 1.0, 1.0, 0.01, 1.0, n=1)
    _run_cycle(ctrl, 0.5, 0.0, lambda s: 1.0)
    assert ctrl.memory.any() and len(ctrl.cycle_history[0]) == 1
    with pytest.raises(ValueError):
        ctrl.memory[0, 0, 0] = 3.0
    with pytest.raises(ValueError):
        ctrl.phase_grid[0] = 1.0
    with pytest.raises(ValueError):
        ctrl.cycle_history[0][0] = 1.0
    ctrl.reset(2)
    assert ctrl.memory.shape[0] == 2 and not ctrl.memory.any()
    assert [len(h) for h in ctrl.cycle_history] == [0, 0]


def test_grid_covers_horizon() -> None:
    mem = CycleMemory(2, dt=0.003, horizon=1.0)
    assert mem.phase_grid[-1] >= 1.0 and mem.phase_grid[-2] < 1.0
    assert mem.size == math.ceil(1.0 / 0.003) + 1
    assert CycleMemory(1, dt=1e-3, horizon=1.3).size == 1301


@settings(max_examples=60, deadline=None)
@given(
    dt_ms=st.sampled_from([1.0, 0.5, 2.0, 1.0 / 3.0, 0.7]),
    cycle_start_ticks=st.integers(min_value=0, max_value=50_000),
    frac=st.one_of(st.sampled_from([0.0, 0.5, 1e-9, 1 - 1e-9, 0.5 - 1e-13, 0.5 + 1e-13]),
                   st.floats(min_value=0.0, max_value=1.0, exclude_max=True)),
)
def test_consecutive_ticks_never_collide_or_skip(
    dt_ms: float, cycle_start_ticks: int, frac: float
) -> None:
    """Ticks at s = t_k − t_impact (global clock) map to consecutive grid indices."""
    dt = dt_ms * 1e-3
    mem = CycleMemory(1, dt=dt, horizon=45 * dt)
    t_impact = (cycle_start_ticks + frac) * dt
    k0 = math.floor(t_impact / dt) + 1
    indices = []
    for k in range(k0, k0 + 60):
        s = k * dt - t_impact  # as the simulator computes it
        if s <= 0:
            continue
        idx, valid = mem.locate(np.array([s]))
        if not valid[0]:
            break
        indices.append(int(idx[0]))
        # calling twice at the same phase maps to the same index
        assert int(mem.locate(np.array([s]))[0][0]) == indices[-1]
    assert len(indices) >= 40
    assert indices[0] in (0, 1)
    assert np.all(np.diff(indices) == 1)


def test_learning_reduces_error_on_mass_with_periodic_disturbance() -> None:
    """1-DOF mass with an unknown periodic disturbance, 20 cycles of T = 1 s."""
    mass, dt, period, cycles = 1.0, 2e-3, 1.0, 20
    steps = round(period / dt)

    def disturbance(s: float) -> float:
        return 3.0 * math.sin(2 * math.pi * s) + 1.5 * math.cos(6 * math.pi * s) + 2.0

    def q_ref(s: float) -> tuple[float, float]:
        w = 2 * math.pi / period
        return 0.3 * math.sin(w * s), 0.3 * w * math.cos(w * s)

    def run(ctrl: PassivityPD | RepetitiveController) -> list[float]:
        ctrl.reset(1)
        q, v = q_ref(0.0)
        max_err = []
        for _ in range(cycles):
            err = 0.0
            for k in range(steps):
                s = k * dt
                qd, vd = q_ref(s)
                tau = ctrl.torque(np.array([s]), np.array([[q]]), np.array([[v]]),
                                  np.array([[qd]]), np.array([[vd]]))[0, 0]
                v += dt * (tau + disturbance(s)) / mass  # semi-implicit Euler
                q += dt * v
                err = max(err, abs(q - q_ref(s + dt)[0]))
            ctrl.end_cycle(np.array([0]), np.array([period]))
            max_err.append(err)
        return max_err

    pd_err = run(PassivityPD([5.0], [25.0]))
    rc_err = run(RepetitiveController([5.0], [25.0], alpha=2.0, beta=5.0, dt=dt, horizon=1.3))
    assert pd_err[-1] > 0.05  # the PD alone keeps a residual error
    assert rc_err[0] == pytest.approx(pd_err[0], rel=1e-9)  # no memory in cycle 1
    assert rc_err[-1] < 0.05 * pd_err[-1]
    assert rc_err[-1] < rc_err[len(rc_err) // 2] < rc_err[0]


@settings(max_examples=40, deadline=None)
@given(
    lengths=st.lists(st.floats(min_value=0.05, max_value=0.3), min_size=1, max_size=6),
    offsets=st.lists(st.floats(min_value=1e-6, max_value=1.0), min_size=6, max_size=6),
)
def test_memory_holds_latest_cycle_reaching_each_grid_point(
    lengths: list[float], offsets: list[float]
) -> None:
    """After any cycles, grid point k holds w of the latest cycle m with T_m >= k dt (33)."""
    dt = 0.01
    ctrl = RepetitiveController(0.0, 0.0, alpha=0.0, beta=1.0, dt=dt, horizon=0.25, n=1,
                                **LITERAL)
    errors = [2.0**j for j in range(len(lengths))]
    for length, err, off in zip(lengths, errors, offsets, strict=False):
        _run_cycle(ctrl, length, off * dt, lambda s, e=err: e)

    def u(i: int, s: float) -> float:  # eq. (33) with the paper's m rule, 1-based cycles
        ms = [m for m in range(1, i) if lengths[m - 1] >= s]
        return 0.0 if not ms else u(max(ms), s) - errors[max(ms) - 1]

    grid = ctrl.phase_grid
    expected = [u(len(lengths) + 1, s) for s in grid]
    np.testing.assert_allclose(ctrl.memory[0, :, 0], expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("gains", ["diagonal", "matrix"])
def test_pd_torque_is_equation_20(gains: str) -> None:
    kv = [5.0, 2.0] if gains == "diagonal" else [[5.0, 0.5], [0.5, 2.0]]
    pd = PassivityPD(kv, [25.0, 4.0])
    rng = np.random.default_rng(0)
    for b in (1, 7):
        s = rng.uniform(0, 1, b)
        q, v, q_d, v_d = (rng.normal(0, 2, (b, 2)) for _ in range(4))
        # −(K_v Δq̇ + K_p Δq), the formula of eq. (20) as written
        np.testing.assert_allclose(
            pd.torque(s, q, v, q_d, v_d), -(pd.kv.apply(v - v_d) + pd.kp.apply(q - q_d)),
            rtol=1e-15, atol=1e-15,
        )


def test_repetitive_single_path_is_bitwise_the_batched_path() -> None:
    """A batch of one (scalar memory path) equals row 0 of a batch of two."""
    dt = 1e-3
    one = RepetitiveController([5.0, 2.0], [25.0, 4.0], 5.0, 1.0, dt, 1.3)
    two = RepetitiveController([5.0, 2.0], [25.0, 4.0], 5.0, 1.0, dt, 1.3)
    one.reset(1)
    two.reset(2)
    rng = np.random.default_rng(1)
    t_last = 0.0
    for k in range(2600):
        t = k * dt
        s = t - t_last
        q, v, q_d, v_d = (rng.normal(0, 1, (2, 2)) for _ in range(4))
        phases = np.array([s, s + 0.1])
        tau2 = two.torque(phases, q, v, q_d, v_d)
        tau1 = one.torque(phases[:1], q[:1], v[:1], q_d[:1], v_d[:1])
        np.testing.assert_array_equal(tau1[0], tau2[0])
        if k in (900, 2000):  # impacts off the tick grid
            t_last = t + 0.37 * dt
            one.end_cycle(np.array([0]), np.array([t_last - (0.0 if k == 900 else 0.9 + 0.37e-3)]))
            two.end_cycle(np.array([0]), np.array([t_last - (0.0 if k == 900 else 0.9 + 0.37e-3)]))
    np.testing.assert_array_equal(one.memory[0], two.memory[0])
    # beyond the horizon: no feedforward, nothing recorded
    tau = one.torque(np.array([5.0]), q[:1], v[:1], q_d[:1], v_d[:1])
    np.testing.assert_array_equal(tau, PassivityPD([5.0, 2.0], [25.0, 4.0]).torque(
        np.array([5.0]), q[:1], v[:1], q_d[:1], v_d[:1]))

