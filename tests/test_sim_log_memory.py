"""The batch-log memory cache reuses an arena only when no trajectory refers to it."""

from __future__ import annotations

import numpy as np
import pytest

from impactpb.control import PassivityPD
from impactpb.reference import design_cubic_reference
from impactpb.robot import Robot
from impactpb.sim import InitialState, Plant, SimSettings, clear_log_cache, simulate
from impactpb.sim.log_memory import LogArenas, carve, carve_size, log_arenas
from impactpb.surfaces import Plane

WALL = Plane((-0.2, 0.0, 0.0), (1.0, 0.0, 0.0))
LAYOUT: list[tuple[tuple[int, ...], type]] = [((7, 3, 2), np.float64), ((7, 3), np.float64),
                                              ((7, 3), np.bool_)]


def test_carve_lays_out_aligned_views_of_the_arena() -> None:
    need = carve_size(LAYOUT)
    assert need == 384 + 192 + 64  # 336, 168, 21 bytes, each rounded up to 64
    arena = np.zeros(need, dtype=np.uint8)
    a, b, c = carve(arena, LAYOUT)
    assert a.shape == (7, 3, 2) and a.dtype == np.float64 and a.flags.c_contiguous
    assert c.dtype == np.bool_ and c.shape == (7, 3)
    for x in (a, b, c):
        assert x.base is arena or np.shares_memory(x, arena)
        assert (x.ctypes.data - arena.ctypes.data) % 64 == 0
    a[:] = 1.0
    b[:] = 2.0
    c[:] = True
    assert not np.shares_memory(a, b) and not np.shares_memory(b, c)
    np.testing.assert_array_equal(a, 1.0)
    with pytest.raises(ValueError, match="too small"):
        carve(np.zeros(need - 64, dtype=np.uint8), LAYOUT)


def test_an_arena_is_reused_only_when_nothing_refers_to_it() -> None:
    cache = LogArenas(cap=1e6)
    first = cache.take(1000)
    view = first[10:20].view()
    del first
    second = cache.take(1000)  # the view keeps the first arena busy
    assert cache.allocated == 2 and cache.reused == 0
    assert not np.shares_memory(view, second)
    derived = view[2:5]  # a view of a view still refers to the arena
    del view
    third = cache.take(900)
    assert cache.allocated == 3 and not np.shares_memory(derived, third)
    del derived
    fourth = cache.take(800)  # now the first arena is free again: smallest fit first
    assert cache.reused == 1 and fourth.nbytes == 1000
    del second, third, fourth
    assert cache.free_bytes() == 2900
    assert cache.clear() == 2900 and cache.cached_bytes == 0


def test_the_cache_stays_under_its_cap() -> None:
    cache = LogArenas(cap=2500)
    a = cache.take(1000)
    del a
    b = cache.take(2000)  # 1000 free + 2000 would exceed: the free one is released
    assert cache.cached_bytes == 2000
    c = cache.take(2000)  # b is busy: c is handed out but not cached
    assert cache.cached_bytes == 2000 and c.nbytes == 2000
    del b, c
    assert cache.free_bytes() == 2000


def test_a_kept_trajectory_is_never_overwritten_by_the_next_run(paper_robot: Robot) -> None:
    ref = design_cubic_reference(paper_robot, WALL, [-0.2, -0.3, 0.0], [-0.7, 0.0, 0.0], 1.0,
                                 0.3, [-1.4, -1.9], 0.5).reference
    plant = Plant(paper_robot, WALL, 0.5)
    ctrl = PassivityPD([5.0, 2.0], [25.0, 4.0])
    rng = np.random.default_rng(5)

    def run(scale: float) -> object:
        dq = 0.2 * np.pi * rng.uniform(0.5, 1.0, (6, 2)) * scale
        return simulate(plant, ctrl, ref, InitialState.from_errors(ref, dq, np.zeros((6, 2))),
                        SimSettings(duration=0.3))

    clear_log_cache()
    cache = log_arenas()
    kept = run(1.0)
    snapshot = {name: np.array(getattr(kept, name)) for name in ("q", "v", "tau", "sdf", "phase")}
    before = (cache.reused, cache.allocated)
    other = run(0.7)  # ``kept`` holds its arena: the run gets another one
    assert cache.allocated == before[1] + 1
    for name, values in snapshot.items():
        np.testing.assert_array_equal(getattr(kept, name), values, err_msg=name)
    assert not np.shares_memory(kept.q, other.q)  # type: ignore[attr-defined]
    del other
    again = run(0.7)  # the second arena is free now: reused, already mapped
    assert cache.reused == before[0] + 1
    for name, values in snapshot.items():
        np.testing.assert_array_equal(getattr(kept, name), values, err_msg=name)
    del again, kept
    assert clear_log_cache() > 0
