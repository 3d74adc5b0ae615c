"""How a finished cycle updates the learning memory of eq. (33): the sampled update rules.

:class:`~impactpb.control.cycle_memory.CycleMemory` records, at each control tick ``k``
of a cycle, the learning increment ``−β(Δq̇ + αΔq)(k)`` of eq. (33); when the cycle ends,
a :class:`LearningRule` turns the record into the next cycle's feedforward.

The literal law and why it diverges on long runs
------------------------------------------------
``update="literal"`` is eq. (33) sampled at the ticks: grid point ``k`` takes
``u(k) − β(Δq̇ + αΔq)(k)``, the error measured at the same tick as the feedforward
``u(k)`` it corrects (:func:`commit_literal`). When cycle ``j`` of length ``T_j`` ends,
exactly the grid points ``k·dt ≤ T_j`` are overwritten, and only from the samples
recorded during that cycle at phases ``s ≤ T_j`` (a call made after the impact instant,
before ``end_cycle``, is dropped). A grid point with a sample of its own takes it; a grid
point in ``[0, T_j]`` that the cycle covered but did not sample (at most the first and
last one, when the first tick fell nearer index 1 or the cycle ended just past a grid
point) takes ``u_j`` at its own grid point plus the nearest sample's learning increment
``−β(Δq̇ + αΔq)``, since the cycle did cover that phase. Hence, after any sequence of
cycles, grid point ``k`` holds the ``w`` of the latest cycle ``m`` with ``T_m ≥ k·dt``,
which is the rule of eq. (33) evaluated on the grid; a cycle in which nothing was
recorded leaves the memory unchanged. On long runs it diverges (every shipped config,
after 200-450 s):

* the torque of tick ``k`` is held over ``[t_k, t_k + dt]``, so the error at tick ``k``
  does not depend on ``u(k)`` at all: it is the error ``u(k)`` should have corrected one
  tick earlier. Against the zero-order hold this pairing has a phase lag that makes the
  per-cycle gain of the update ``|1 − β L P(f)|`` exceed 1 above a few tens of Hz, up to
  ``1 + β dt / (2 λ_min(M))`` at the Nyquist frequency (2-5 % per cycle on the shipped
  configs): the high-frequency part of ``u``, excited at every impact, grows geometrically
  in the first ~50 ms of the cycle until the arm exceeds ``sim.max_speed``. The rate is
  proportional to ``dt``;
* the first tick after an impact sees the error that the impact and the torque held
  across it left, which ``u`` at that grid point cannot change: the literal law integrates
  it without bound there;
* the tick lattice slides against the impacts (cycles are not whole numbers of ticks), and
  the nearest-grid-point rule switches which grid point the first tick uses whenever the
  impact crosses half a tick, a jump of ``dt`` in the phase the whole memory is read at.

The causal update (the default)
-------------------------------
``update="causal"`` discretises (33) respecting the hold (:func:`commit_causal`): grid
point ``k`` learns from the first error ``u(k)`` acts on, the one of tick ``k + 1``:
``u(k) ← u(k) − β(Δq̇ + αΔq)(k + 1)``. The last tick of a cycle is held across the impact,
so its grid point learns, at the next commit, from the first tick of the next cycle; grid
points without a tick in the cycle keep their value. At each commit the memory is then
shifted by linear interpolation to the phases at which the next cycle's ticks will fall
(:func:`next_cycle_anchor`: they are ``a' + k·dt`` with ``a' = (a − T_j) mod dt`` mapped
into ``[−dt/2, dt/2]``, from this cycle's anchor ``a`` and length ``T_j``), so the memory
always refers to the phases it is read at (:attr:`CycleMemory.phase_offset`) and nothing
jumps when the impacts slide across a tick. Its Nyquist gain is
``1 − β dt / (2 λ_min(M)) < 1``.

Robustness filter and leakage
-----------------------------
``filter="gaussian"`` (off by default) applies the zero-phase Gaussian Q-filter of
:mod:`impactpb.control.qfilter` (−3 dB at ``filter_cutoff`` [Hz]) to the stretch of the
memory the cycle's ticks cover, after the update: ``u ← Q[u + increment]``, the robustness
filter of iterative learning control. It stops the learning above ``filter_cutoff``, and
with it every mode there, whatever its cause; the price is that the feedforward no longer
cancels the error above the cutoff. It is needed where the gains let a mode grow that the
update does not remove: the shipped Panda's joints 1 and 3 are nearly aligned,
``K_v − αM − β/2`` is indefinite there and a ~5 Hz mode grows 0.7 % per cycle, so its
config sets ``filter: gaussian`` at 20 Hz. ``leakage`` ``γ`` multiplies the updated
stretch by ``1 − γ`` before the increment is added (``u ← (1 − γ)u + …``): it bounds every
mode but leaves a steady error at all frequencies (0 by default).
``update="literal", filter="none", leakage=0`` is the literal law, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from impactpb.control.arguments import FloatArray, validate_scalar
from impactpb.control.qfilter import GaussianQFilter, shift_rows
from impactpb.errors import ConfigError

__all__ = [
    "COMMIT_TOL",
    "DEFAULT_FILTER",
    "DEFAULT_FILTER_CUTOFF",
    "DEFAULT_LEAKAGE",
    "DEFAULT_UPDATE",
    "FILTERS",
    "UPDATES",
    "LearningRule",
    "commit_causal",
    "commit_cycle",
    "commit_literal",
    "learning_rule",
    "next_cycle_anchor",
]

#: Slack on ``s ≤ T_j`` when committing a finished cycle [s] (round-off of phase times).
COMMIT_TOL = 1e-12
#: The learning updates (module docstring): ``causal`` (default) or the ``literal`` law.
UPDATES = ("causal", "literal")
#: The robustness filters of the committed cycle: ``none`` (default) or ``gaussian``.
FILTERS = ("none", "gaussian")
#: Default learning update (stable on long runs; module docstring).
DEFAULT_UPDATE = "causal"
#: Default robustness filter (README, "Long runs": the causal update needs none).
DEFAULT_FILTER = "none"
#: Default −3 dB frequency of the Q-filter [Hz], when ``filter="gaussian"``.
DEFAULT_FILTER_CUTOFF = 20.0
#: Default leakage factor γ of the update ``u ← (1 − γ)u + …``.
DEFAULT_LEAKAGE = 0.0


@dataclass(frozen=True)
class LearningRule:
    """The sampled form of the update (33) applied when a cycle is committed.

    Attributes:
        update: ``"causal"`` or ``"literal"`` (module docstring).
        filter: ``"none"`` or ``"gaussian"``.
        filter_cutoff: −3 dB frequency of the Gaussian Q-filter [Hz] (unused with
            ``filter="none"``).
        leakage: Leakage factor ``γ`` in ``[0, 1)``.
        q_filter: The :class:`~impactpb.control.qfilter.GaussianQFilter`, or None.
    """

    update: str
    filter: str
    filter_cutoff: float
    leakage: float
    q_filter: GaussianQFilter | None


def _choice(value: object, name: str, options: tuple[str, ...], prefix: str) -> str:
    if not isinstance(value, str) or value not in options:
        raise ConfigError(f"{prefix}{name}",
                          f"expected one of {', '.join(options)}, got {value!r}")
    return value


def learning_rule(
    update: str, filter: str, filter_cutoff: float, leakage: float, dt: float, prefix: str
) -> LearningRule:
    """Validate the update's options and build its Q-filter for a grid of spacing ``dt`` [s].

    Raises:
        ConfigError: An option is not one of its choices, ``filter_cutoff`` is not
            positive or ``leakage`` is not in ``[0, 1)`` (field ``<prefix><name>``).
    """
    chosen = _choice(update, "update", UPDATES, prefix)
    kind = _choice(filter, "filter", FILTERS, prefix)
    cutoff = validate_scalar(filter_cutoff, "filter_cutoff", prefix, positive=True)
    gamma = validate_scalar(leakage, "leakage", prefix)
    if gamma >= 1.0:
        raise ConfigError(f"{prefix}leakage", f"expected a number in [0, 1), got {gamma:g}")
    q_filter = (GaussianQFilter(cutoff, dt, field=f"{prefix}filter_cutoff")
                if kind == "gaussian" else None)
    return LearningRule(chosen, kind, cutoff, gamma, q_filter)


def commit_literal(
    memory: FloatArray, record: FloatArray, samples: NDArray[np.intp], length: float,
    dt: float, keep: float,
) -> tuple[int, int]:
    """Eq. (33) sampled at the same tick: overwrite the grid points ``k·dt ≤ T_j``.

    A grid point with a sample of its own takes ``u_j(k) + increment(k)``; one the cycle
    covered without a sample takes the nearest sample's increment (ties: the lower).

    Args:
        memory: One robot's memory ``(K, n)`` [N·m], updated in place.
        record: Its recorded increments ``(K, n)`` [N·m].
        samples: Sorted grid indices recorded in the cycle (non-empty).
        length: The cycle length ``T_j`` [s].
        dt: Grid spacing [s].
        keep: ``1 − γ`` (leakage).

    Returns:
        ``(start, stop)``: the updated stretch ``memory[start:stop]``.
    """
    # grid points k·dt <= T_j (the index rule keeps |k·dt - s| <= dt/2)
    last = min(memory.shape[0] - 1, math.floor((length + COMMIT_TOL) / dt))
    targets = np.arange(last + 1)
    pos = np.searchsorted(samples, targets)
    lo = samples[np.clip(pos - 1, 0, samples.size - 1)]
    hi = samples[np.clip(pos, 0, samples.size - 1)]
    source = np.where(np.abs(hi - targets) < np.abs(targets - lo), hi, lo)
    if keep != 1.0:
        memory[: last + 1] *= keep
    # w_j(k) = u_j(k) + increment, and u_j(k) is the memory at k during the cycle
    memory[targets] += record[source]
    return 0, last + 1


def commit_causal(
    memory: FloatArray, record: FloatArray, samples: NDArray[np.intp], held: float,
    keep: float,
) -> tuple[int, int]:
    """The causal update: ``u(k) ← u(k) − β(Δq̇ + αΔq)(k + 1)`` where tick ``k + 1`` is ours.

    Args:
        memory: One robot's memory ``(K, n)`` [N·m], updated in place.
        record: Its recorded increments ``(K, n)`` [N·m].
        samples: Sorted grid indices recorded in the cycle (non-empty).
        held: Fractional grid index of the previous cycle's last tick (held across its
            impact: it learns from this cycle's first tick), or NaN if none.
        keep: ``1 − γ`` (leakage).

    Returns:
        ``(start, stop)``: the stretch of the memory the cycle's ticks cover.
    """
    first, last = int(samples[0]), int(samples[-1])
    if held == held:  # the previous cycle's held tick, at its fractional index
        k = math.floor(held)
        frac = held - k
        inc = record[first]
        if 0 <= k < memory.shape[0]:
            memory[k] += (1.0 - frac) * inc
        if frac and 0 <= k + 1 < memory.shape[0]:
            memory[k + 1] += frac * inc
    # u(k) acts on the error of tick k + 1: learn from it where that tick is ours
    targets = samples[:-1][np.diff(samples) == 1]
    if targets.size:
        if keep != 1.0:
            memory[targets] *= keep
        memory[targets] += record[targets + 1]
    return first, last + 1  # the last grid point learns at the next commit


def next_cycle_anchor(anchor: float, length: float, dt: float) -> float:
    """The anchor [s] the next cycle's first tick will have, in ``[−dt/2, dt/2]``.

    Args:
        anchor: This cycle's anchor ``a`` [s] (phase of grid point 0 on its ticks).
        length: This cycle's length ``T_j`` [s].
        dt: The control period [s].
    """
    first = (anchor - length) % dt  # phase of the next cycle's first tick, [0, dt)
    return first - round(first / dt) * dt  # as CycleMemory.locate will fix it


def commit_cycle(
    rule: LearningRule, memory: FloatArray, record: FloatArray, samples: NDArray[np.intp],
    length: float, dt: float, held: float, anchor: float, offset: float,
) -> tuple[float, float]:
    """Apply ``rule`` to one robot's memory at the end of a cycle (all in place).

    The update (:func:`commit_literal` or :func:`commit_causal`), then the Q-filter over
    the updated stretch; with the causal update the memory is then shifted to the phases
    of the next cycle's ticks (:func:`next_cycle_anchor`, by linear interpolation).

    Args:
        rule: The learning rule.
        memory: The robot's memory ``(K, n)`` [N·m].
        record: Its recorded increments ``(K, n)`` [N·m].
        samples: Sorted grid indices recorded in the cycle (non-empty).
        length: The cycle length ``T_j`` [s].
        dt: Grid spacing [s].
        held: Fractional grid index of the previous cycle's held tick, or NaN.
        anchor: This cycle's anchor [s], NaN if no tick located it.
        offset: The phase [s] at which this cycle read grid point 0.

    Returns:
        ``(held, offset)`` for the next cycle (NaN and 0 with the literal update).
    """
    keep = 1.0 - rule.leakage
    if rule.update == "literal":
        start, stop = commit_literal(memory, record, samples, length, dt, keep)
    else:
        start, stop = commit_causal(memory, record, samples, held, keep)
    if rule.q_filter is not None:  # (a stretch of fewer than 3 points stays as it is)
        rule.q_filter.apply(memory[start:stop])
    if rule.update == "literal":
        return math.nan, 0.0
    shift = 0.0
    if anchor == anchor:  # the next cycle's tick lattice follows from this one's
        nxt = next_cycle_anchor(anchor, length, dt)
        shift = (nxt - anchor) / dt
        shift_rows(memory, shift)
        offset = nxt
    return int(samples[-1]) - shift, offset
