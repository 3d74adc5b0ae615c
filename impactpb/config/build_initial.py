"""The initial state of a config: ``{q, v}`` or errors ``{dq, ddq}`` from the reference.

With a ``batch`` section every robot of the batch gets its own sample of the varied keys,
drawn from ``numpy.random.default_rng(batch.seed)`` in the fixed key order of
:data:`~impactpb.config.schema_run.BATCH_VARIABLE_KEYS`, each ``(B, n)``. The initial tip
must be in free space (signed distance f >= 0, :func:`initial_tip_distance`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from impactpb.config.keys import KeyPath, origin_of
from impactpb.config.schema import ExperimentConfig
from impactpb.config.schema_run import BATCH_VARIABLE_KEYS, DistributionConfig, InitialConfig
from impactpb.errors import PenetrationError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.reference import Reference
    from impactpb.sim import InitialState, Plant

__all__ = ["build_initial_state", "initial_tip_distance", "initial_values"]

FloatArray = np.ndarray[Any, np.dtype[np.float64]]


def _sample(
    rng: np.random.Generator, dist: DistributionConfig, size: int, n: int
) -> FloatArray:
    """``(size, n)`` samples of one varied key (per-joint bounds or scalars)."""
    if dist.uniform is not None:
        lo = np.broadcast_to(np.asarray(dist.uniform[0], float), (n,))
        hi = np.broadcast_to(np.asarray(dist.uniform[1], float), (n,))
        return rng.uniform(lo, hi, size=(size, n))
    assert dist.normal is not None
    mean = np.broadcast_to(np.asarray(dist.normal[0], float), (n,))
    std = np.broadcast_to(np.asarray(dist.normal[1], float), (n,))
    return rng.normal(mean, std, size=(size, n))


def initial_values(config: ExperimentConfig, n: int) -> dict[str, FloatArray]:
    """The initial vectors of the config: ``(n,)``, or ``(B, n)`` with a batch section.

    Args:
        config: The resolved config (initial state with both partners).
        n: Number of joints.

    Returns:
        ``{"q", "v"}`` [rad], [rad/s] for an absolute state, else ``{"dq", "ddq"}``.
    """
    init = config.initial
    keys = ("q", "v") if init.is_absolute else ("dq", "ddq")
    values = {k: np.asarray(getattr(init, k), dtype=float) for k in keys}
    if config.batch is None:
        return values
    size = config.batch.size
    values = {k: np.tile(x, (size, 1)) for k, x in values.items()}
    rng = np.random.default_rng(config.batch.seed)
    for full_key in BATCH_VARIABLE_KEYS:
        dist = config.batch.vary.get(full_key)
        if dist is not None:
            values[full_key.split(".", 1)[1]] = _sample(rng, dist, size, n)
    return values


def build_initial_state(
    config: ExperimentConfig, reference: Reference | None, n: int
) -> InitialState:
    """The initial state ``q(0), q̇(0)`` of the config.

    Args:
        config: The resolved config.
        reference: The reference q_r(s) (needed for the ``{dq, ddq}`` form).
        n: Number of joints.

    Returns:
        The state; ``q(0) = q_r(0) + dq``, ``q̇(0) = q̇_r(0) + ddq`` for the error form.
    """
    from impactpb.sim import InitialState

    values = initial_values(config, n)
    if config.initial.is_absolute:
        return InitialState(values["q"], values["v"])
    assert reference is not None  # guaranteed by check_consistency
    return InitialState.from_errors(reference, values["dq"], values["ddq"])


def _check_outside(
    distance: FloatArray,
    q0: FloatArray,
    init: InitialConfig,
    origins: Mapping[KeyPath, str],
) -> None:
    """Raise a PenetrationError naming the first robot whose tip is not in free space."""
    inside = np.flatnonzero(~(distance >= 0.0))
    if inside.size == 0:
        return
    i = int(inside[0])
    what = "initial.q" if init.is_absolute else "initial.dq"
    how = "q(0)" if init.is_absolute else "q(0) = q_r(0) + dq"
    who = "" if distance.size == 1 else f" (robot {i} of the batch, {inside.size} inside)"
    q_txt = np.array2string(q0[i], precision=4, separator=", ")
    origin = origin_of(origins, tuple(what.split(".")))
    raise PenetrationError(
        f"{what}: the initial tip is inside the surface{who}: f = {distance[i]:.6g} m < 0 "
        f"at {how} = {q_txt} rad" + (f" ({origin})" if origin else "")
    )


def initial_tip_distance(
    plant: Plant,
    initial: InitialState,
    init: InitialConfig,
    origins: Mapping[KeyPath, str],
) -> FloatArray:
    """Signed distance of every initial tip to the surface, checked to be in free space.

    Args:
        plant: Robot + surface + impact law.
        initial: The initial state, ``q`` of shape ``(n,)`` or ``(B, n)`` [rad].
        init: The ``initial`` section (names the field at fault).
        origins: Where each key was written, for the message.

    Returns:
        ``(B,)`` distances f >= 0 [m], read-only.

    Raises:
        PenetrationError: A tip is inside the surface (f < 0, or NaN); the message names
            the first such robot of the batch and where the initial state was written.
    """
    q0 = np.atleast_2d(np.asarray(initial.q, dtype=float))
    distance = np.atleast_1d(np.asarray(plant.impact_law.signed_distance(q0), dtype=float))
    _check_outside(distance, q0, init, origins)
    distance.setflags(write=False)
    return distance
