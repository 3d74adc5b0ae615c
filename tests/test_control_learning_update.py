"""The learning update of eq. (33) at each commit: causal vs literal, Q-filter, leakage.

Mirrors :mod:`impactpb.control.learning_update` and :mod:`impactpb.control.qfilter`
(issue 13: the literal sampled law diverges on long runs; the mechanism is tested on a
1-DOF mass under a zero-order hold).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from impactpb.control import CycleMemory, RepetitiveController
from impactpb.control.qfilter import GaussianQFilter, shift_rows
from impactpb.errors import ConfigError

#: The literal law (33): the error of the same tick, no robustness filter, no leakage.
LITERAL: dict[str, Any] = {"update": "literal", "filter": "none", "leakage": 0.0}



def _nyquist(u: np.ndarray) -> float:
    """Amplitude of the tick-to-tick alternation of ``u`` (K, n): max_j |mean_k (−1)^k u_kj|."""
    sign = (-1.0) ** np.arange(u.shape[0])
    return float(np.max(np.abs(sign @ u))) / u.shape[0]


def test_gaussian_q_filter_is_zero_phase_with_its_documented_gain() -> None:
    dt, cutoff = 1e-3, 50.0
    qf = GaussianQFilter(cutoff, dt)
    assert qf.kernel.sum() == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_array_equal(qf.kernel, qf.kernel[::-1])  # symmetric: zero phase
    assert qf.gain(0.0) == pytest.approx(1.0, abs=1e-15)
    assert qf.gain(cutoff) == pytest.approx(2**-0.5, rel=1e-3)  # -3 dB at the cutoff
    assert qf.gain(2 * cutoff) == pytest.approx(0.25, rel=1e-2)
    assert abs(qf.gain(0.5 / dt)) < 1e-12  # Nyquist
    s = np.arange(3000) * dt
    h = qf.half_width
    for f in (3.0, 20.0, 50.0, 120.0):
        for phase in (0.0, 1.1):
            x = np.cos(2 * np.pi * f * s + phase)[:, None].copy()
            expected = qf.gain(f) * x
            qf.apply(x)
            # in the interior the output is the input times the real gain: no phase shift
            np.testing.assert_allclose(x[h:-h], expected[h:-h], rtol=0, atol=1e-12)
    s = np.arange(3001) * dt
    bump = np.exp(-0.5 * ((s - 1.5) / 0.01) ** 2)[:, None].copy()
    qf.apply(bump)
    np.testing.assert_allclose(bump[:, 0], bump[::-1, 0], rtol=0, atol=1e-12)
    assert int(np.argmax(bump)) == 1500  # the peak stays where it was


def test_gaussian_q_filter_removes_the_nyquist_alternation_and_keeps_the_rest() -> None:
    dt = 1e-3
    qf = GaussianQFilter(50.0, dt)
    s = np.arange(1000) * dt
    smooth = np.stack([np.sin(2 * np.pi * s), 0.3 + s**2], axis=1)
    alternating = np.repeat(0.05 * (-1.0) ** np.arange(1000)[:, None], 2, axis=1)
    h = qf.half_width
    x = smooth + alternating
    qf.apply(x)
    y = smooth.copy()
    qf.apply(y)
    np.testing.assert_allclose(x[h:-h], y[h:-h], rtol=0, atol=1e-12)  # alternation: gone
    np.testing.assert_allclose(y[h:-h], smooth[h:-h], rtol=0, atol=2e-3)  # the rest: kept
    # both ends are padded by even reflection: a constant is kept everywhere, a straight
    # line in the interior only; at either end point a slope is smoothed
    line = np.stack([2.0 - 3.0 * s, s], axis=1)
    y = line.copy()
    qf.apply(y)
    np.testing.assert_allclose(y[h:-h], line[h:-h], rtol=0, atol=1e-12)
    assert np.all(np.abs(y[0] - line[0]) > 1e-4) and np.all(np.abs(y[-1] - line[-1]) > 1e-4)
    const = np.full((1000, 2), 0.7)
    qf.apply(const)
    np.testing.assert_allclose(const, 0.7, rtol=0, atol=1e-14)


def test_gaussian_q_filter_pads_both_ends_by_even_reflection() -> None:
    # oracle: the kernel summed by hand over the mirrored indices x(-1-k) = x(k),
    # x(L+k) = x(L-1-k), on a stretch longer than the kernel
    qf = GaussianQFilter(50.0, 1e-3)
    h, length = qf.half_width, 100
    x = np.random.default_rng(0).normal(size=(length, 2))

    def mirror(j: int) -> int:
        return -1 - j if j < 0 else (2 * length - 1 - j if j >= length else j)

    expected = np.array([sum(qf.kernel[k + h] * x[mirror(i + k)] for k in range(-h, h + 1))
                         for i in range(length)])
    y = x.copy()
    qf.apply(y)
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("length", [3, 40, 1500])
def test_gaussian_q_filter_never_amplifies(length: int) -> None:
    """Its matrix is symmetric, with weights >= 0 summing to 1 by rows and columns: norm 1.

    On the Panda's grid (20 Hz, 5 kHz), odd reflection at the start had a norm of 4: a 2 ms
    pulse at the start of the stretch came out with its value kept and its area tripled.
    """
    qf = GaussianQFilter(20.0, 2e-4)
    matrix = np.eye(length)
    qf.apply(matrix)  # column j: the filtered unit pulse at j
    np.testing.assert_allclose(matrix, matrix.T, rtol=0, atol=1e-15)
    assert matrix.min() >= 0.0
    np.testing.assert_allclose(matrix.sum(axis=0), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(matrix.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    assert np.linalg.norm(matrix, 2) <= 1.0 + 1e-12
    pulse = np.zeros((length, 1))
    pulse[: min(10, length - 1)] = 1.0  # up to 2 ms at the start, as a soft contact's
    area, peak = pulse.sum(), 1.0
    for _ in range(3):  # at every commit: the area kept, the peak no higher
        qf.apply(pulse)
        assert pulse.sum() == pytest.approx(area, rel=1e-12)
        assert pulse.max() <= peak + 1e-15
        peak = pulse.max()
    assert peak < 1.0


def test_shift_rows_interpolates() -> None:
    x = np.arange(10, dtype=float)[:, None] ** 2
    for d in (0.0, 0.25, -0.4, 1.0, -1.0):
        y = x.copy()
        shift_rows(y, d)
        k = np.clip(np.arange(10) + d, 0, 9)
        np.testing.assert_allclose(y[:, 0], np.interp(k, np.arange(10), x[:, 0]), atol=1e-12)


def _commit_cycle(mem: CycleMemory, phases: np.ndarray, increments: np.ndarray,
                  length: float) -> None:
    """Record ``increments`` (len(phases), n) at ``phases`` of robot 0, then end the cycle."""
    for s, inc in zip(phases, increments, strict=True):
        k, valid = mem.locate(np.array([s]))
        mem.record(np.array([s]), k, valid, inc[None, :])
    mem.end_cycle(np.array([0]), np.array([length]))


@pytest.mark.parametrize("update", ["literal", "causal"])
def test_cycle_memory_q_filter_removes_the_nyquist_alternation_at_commit(update: str) -> None:
    dt, length = 1e-3, 1.0
    phases = np.arange(1000) * dt
    smooth = np.sin(2 * np.pi * phases)
    inc = (smooth + 0.1 * (-1.0) ** np.arange(1000))[:, None]
    mems = {}
    for flt in ("none", "gaussian"):
        for part, x in (("all", inc), ("smooth", smooth[:, None])):
            mems[flt, part] = CycleMemory(1, dt, 1.3, update=update, filter=flt,
                                          filter_cutoff=50.0)
            _commit_cycle(mems[flt, part], phases, x, length)
    qf = mems["gaussian", "all"].rule.q_filter
    assert qf is not None
    inner = slice(qf.half_width + 2, 1000 - qf.half_width - 2)
    raw = mems["none", "all"].memory[0, inner] - mems["none", "smooth"].memory[0, inner]
    assert _nyquist(raw) == pytest.approx(0.1, rel=1e-9)  # unfiltered: all of it is kept
    filtered = (mems["gaussian", "all"].memory[0, inner]
                - mems["gaussian", "smooth"].memory[0, inner])
    assert np.max(np.abs(filtered)) < 1e-9
    # zero phase: the smooth part is where it was (no shift, only the gain Q(1 Hz) ~ 1)
    np.testing.assert_allclose(mems["gaussian", "smooth"].memory[0, inner],
                               mems["none", "smooth"].memory[0, inner], rtol=0, atol=1e-3)


def test_literal_update_without_filter_is_eq_33() -> None:
    """update: literal, filter: none: memory = u_j + the increment of the same tick (33)."""
    rng = np.random.default_rng(3)
    dt = 0.01
    mem = CycleMemory(2, dt, 1.0, **LITERAL)
    before = np.zeros((101, 2))
    for length, offset in ((0.62, 0.004), (0.81, 0.007), (0.55, 0.0)):
        phases = offset + dt * np.arange(math.floor((length - offset) / dt) + 1)
        phases = phases[phases <= length]
        inc = rng.normal(size=(phases.size, 2))
        _commit_cycle(mem, phases, inc, length)
        k = np.rint((phases - (offset - round(offset / dt) * dt)) / dt).astype(int)
        expected = before.copy()
        for j in range(math.floor(length / dt + 1e-9) + 1):  # nearest sample, ties: lower
            expected[j] += inc[int(np.argmin(np.abs(k - j)))]
        np.testing.assert_array_equal(mem.memory[0], expected)
        assert mem.phase_offset[0] == 0.0
        before = expected


def test_causal_update_learns_from_the_next_tick_and_follows_the_lattice() -> None:
    dt, n_ticks = 2.0**-7, 50  # T = 50 dt exactly: no round-off in the phases
    mem = CycleMemory(1, dt, 1.0, update="causal", filter="none")
    phases = np.arange(n_ticks) * dt
    inc = np.arange(1.0, n_ticks + 1.0)[:, None]
    _commit_cycle(mem, phases, inc, n_ticks * dt)  # the next tick falls on phase 0
    u = mem.memory[0, :, 0]
    np.testing.assert_array_equal(u[: n_ticks - 1], inc[1:, 0])  # u(k) += increment(k + 1)
    assert u[n_ticks - 1] == 0.0  # held across the impact: learns from the next cycle
    assert mem.phase_offset[0] == 0.0
    # next cycle: its first tick's increment goes to the grid point held across the
    # impact; it is 0.3 dt longer, so the next cycle's ticks come 0.3 dt earlier in phase
    _commit_cycle(mem, phases, np.full((n_ticks, 1), 100.0), (n_ticks + 0.3) * dt)
    assert mem.phase_offset[0] == pytest.approx(-0.3 * dt, abs=1e-15)
    w = np.concatenate([inc[1:, 0] + 100.0, [100.0, 0.0]])  # before the shift, k = 0 .. 50
    # shifted by -0.3 grid steps: u'(k) = 0.3 w(k - 1) + 0.7 w(k)
    np.testing.assert_allclose(mem.memory[0, 1:n_ticks + 1, 0], 0.7 * w[1:] + 0.3 * w[:-1],
                               rtol=0, atol=1e-12)


def _learning_on_a_mass(update: str, cycles: int = 20) -> list[float]:
    """Alternation of the memory per cycle: 1-DOF mass, zero-order hold, PD + learning.

    Every cycle starts from rest at the reference (q = q̇ = 0, as after an exact impact)
    and lasts 300 ticks; the memory starts with a pure tick-to-tick alternation.
    """
    mass, dt, ticks = 0.02, 1e-3, 300
    kv, kp, alpha, beta = 2.0, 4.0, 5.0, 1.0
    ctrl = RepetitiveController([kv], [kp], alpha=alpha, beta=beta, dt=dt, horizon=0.4,
                                update=update, filter="none")
    ctrl.reset(1)
    memory = ctrl.cycle_memory.buffers[0][0]
    memory[:, 0] = 1e-3 * (-1.0) ** np.arange(memory.shape[0])
    out = [_nyquist(memory[20:280])]
    zero = np.zeros((1, 1))
    for _ in range(cycles):
        q = v = 0.0
        for k in range(ticks):
            tau = ctrl.torque(np.array([k * dt]), np.array([[q]]), np.array([[v]]), zero,
                              zero)[0, 0]
            a = tau / mass  # exact zero-order hold on the double integrator
            q += v * dt + 0.5 * a * dt * dt
            v += a * dt
        ctrl.end_cycle(np.array([0]), np.array([ticks * dt]))
        out.append(_nyquist(memory[20:280]))
    return out


def test_literal_update_grows_the_nyquist_mode_and_causal_damps_it() -> None:
    """The mechanism of issue 13 on a 1-DOF mass: the literal law's Nyquist gain is
    1 + β dt / (2M − K_v dt) per cycle (here 1.026), the causal update's below 1."""
    gain = 1e-3 / (2 * 0.02 - 2.0 * 1e-3)  # β dt / (2M − K_v dt)
    for update, expected in (("literal", 1.0 + gain), ("causal", 1.0 - gain)):
        alt = _learning_on_a_mass(update)
        per_cycle = (alt[-1] / alt[5]) ** (1.0 / (len(alt) - 6))
        assert per_cycle == pytest.approx(expected, abs=3e-3), update


def test_leakage_scales_the_updated_stretch() -> None:
    dt = 0.01
    mem = CycleMemory(1, dt, 1.0, update="literal", filter="none", leakage=0.25)
    mem.buffers[0][:] = 1.0
    phases = np.arange(40) * dt
    _commit_cycle(mem, phases, np.zeros((40, 1)), 0.395)
    np.testing.assert_array_equal(mem.memory[0, :40, 0], 0.75)  # grid points <= T
    np.testing.assert_array_equal(mem.memory[0, 40:, 0], 1.0)  # beyond: untouched


def test_update_filter_and_leakage_are_validated() -> None:
    args = ([1.0], [1.0], 1.0, 1.0, 1e-3, 1.0)
    with pytest.raises(ConfigError, match=r"controller.update: expected one of causal, literal"):
        RepetitiveController(*args, update="exact")
    with pytest.raises(ConfigError, match=r"controller.filter: expected one of none, gaussian"):
        RepetitiveController(*args, filter="butterworth")
    with pytest.raises(ConfigError, match="controller.filter_cutoff"):
        RepetitiveController(*args, filter="gaussian", filter_cutoff=0.0)
    with pytest.raises(ConfigError, match=r"controller.leakage: expected a number in \[0, 1\)"):
        RepetitiveController(*args, leakage=1.0)
    with pytest.raises(ConfigError, match="controller.leakage"):
        RepetitiveController(*args, leakage=-0.1)
    ctrl = RepetitiveController(*args)
    assert (ctrl.update, ctrl.filter, ctrl.leakage) == ("causal", "none", 0.0)
    assert "update=causal" in repr(ctrl)


def test_repetitive_learning_keys_reach_the_controller() -> None:
    """update / filter / filter_cutoff / leakage: defaults as RepetitiveController's, passed on."""
    from impactpb.config import load_experiment
    from impactpb.config.schema_control import RepetitiveControllerConfig
    from impactpb.control import learning_update

    fields = RepetitiveControllerConfig.model_fields
    assert fields["update"].default == learning_update.DEFAULT_UPDATE
    assert fields["filter"].default == learning_update.DEFAULT_FILTER
    assert fields["filter_cutoff"].default == learning_update.DEFAULT_FILTER_CUTOFF
    assert fields["leakage"].default == learning_update.DEFAULT_LEAKAGE
    ctrl = load_experiment("paper_2link").build().controller
    assert isinstance(ctrl, RepetitiveController)
    assert (ctrl.update, ctrl.filter, ctrl.leakage) == ("causal", "none", 0.0)
    ctrl = load_experiment("paper_2link", overrides=[
        "controller.update=literal", "controller.filter=gaussian",
        "controller.filter_cutoff=35", "controller.leakage=0.01"]).build().controller
    assert isinstance(ctrl, RepetitiveController)
    assert (ctrl.update, ctrl.filter, ctrl.filter_cutoff, ctrl.leakage) == (
        "literal", "gaussian", 35.0, 0.01)
    q_filter = ctrl.cycle_memory.rule.q_filter
    assert q_filter is not None and q_filter.cutoff == 35.0
