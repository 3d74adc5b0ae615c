"""Sweep definitions without running anything: value specs, axes, the sweep file, the
expansion order, resume bookkeeping and the grouping into batched tasks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from impactpb.config.schema_sweep import SweepConfig
from impactpb.errors import ConfigError, InputError
from impactpb.sweep import CliAxes, expand, load_sweep
from impactpb.sweep.axes import axes_from_cli
from impactpb.sweep.grouping import make_tasks
from impactpb.sweep.values import parse_grid, parse_law


def test_grid_specs() -> None:
    assert parse_grid("f", "0.5,1,2") == [0.5, 1, 2]
    assert parse_grid("f", "[0.1, 0.2],[0.3, 0.4]") == [[0.1, 0.2], [0.3, 0.4]]
    assert parse_grid("f", "linspace(0, 1, 3)") == [0.0, 0.5, 1.0]
    assert parse_grid("f", "logspace(0, 2, 3)") == pytest.approx([1.0, 10.0, 100.0])
    assert parse_grid("f", [1, 2]) == [1, 2]


@pytest.mark.parametrize("spec, words", [
    ("linspace(0, 1)", "takes 3"),
    ("linspace(0, 1, 2.5)", "positive integer"),
    ("uniform(0, 1)", "random law"),
])
def test_bad_grid_specs_name_the_field(spec: str, words: str) -> None:
    with pytest.raises(ConfigError, match=words) as err:
        parse_grid("--grid controller.beta", spec)
    assert err.value.field == "--grid controller.beta"


def test_laws() -> None:
    law = parse_law("f", "uniform(0.2, 0.8)")
    x = law.sample(np.random.default_rng(0), (1000,))
    assert 0.2 <= x.min() and x.max() <= 0.8
    assert parse_law("f", "normal(1, 0.5)").kind == "normal"
    for bad in ("uniform(1, 0)", "normal(0, -1)", "gauss(0, 1)"):
        with pytest.raises(ConfigError):
            parse_law("f", bad)


def test_cli_axes_and_their_batchability() -> None:
    axes = axes_from_cli(["controller.beta=0.5,1"], ["initial.dq[0]=uniform(0, 0.1)"],
                         ["initial.dq+initial.ddq=0.5,1"])
    assert [a.name for a in axes] == ["controller.beta", "initial.dq[0]",
                                      "scale:initial.dq+initial.ddq"]
    assert [a.batchable for a in axes] == [False, True, True]
    with pytest.raises(ConfigError, match="two axes change"):
        axes_from_cli(["initial.dq=[0,0]"], [], ["initial.dq=2"])
    with pytest.raises(ConfigError, match="batch"):
        axes_from_cli(["batch.size=3"], [], [])
    with pytest.raises(InputError, match="KEY=VALUES"):
        axes_from_cli(["controller.beta"], [], [])


def test_expansion_order_and_overrides() -> None:
    spec = load_sweep("paper_2link", CliAxes(
        grid=["controller.beta=0.5,1"], scale=["initial.dq=linspace(0.5, 1, 3)"],
        random=["impact.restitution=uniform(0.3, 0.6)"], samples=2, seed=7))
    points = expand(spec)
    assert len(points) == 2 * 3 * 2
    assert [p.values["controller.beta"] for p in points[:6]] == [0.5] * 6  # first slowest
    base_dq = spec.base.config.initial.dq
    p = points[1]  # beta 0.5, scale 0.5, second draw
    assert p.overrides[0] == "controller.beta=0.5"
    assert p.overrides[2] == f"initial.dq=[{0.5 * base_dq[0]!r}, {0.5 * base_dq[1]!r}]"
    # each grid point sees the same draws; the draws differ from each other
    e = [q.values["impact.restitution"] for q in points]
    assert e[0::2] == [e[0]] * 6 and e[1::2] == [e[1]] * 6 and e[0] != e[1]
    assert points[0].group == ("controller.beta=0.5", f"impact.restitution={e[0]!r}")
    assert [q.index for q in expand(spec)] == list(range(12))
    assert expand(spec) == points  # deterministic


def test_per_joint_random_draws_have_the_key_length() -> None:
    spec = load_sweep("paper_2link", CliAxes(random=["initial.dq=normal(0.5, 0.1)"],
                                             samples=3))
    values = [p.values["initial.dq"] for p in expand(spec)]
    assert all(len(v) == 2 for v in values)


def test_sweep_block_in_a_file(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(
        "sweep:\n"
        "  base: paper_2link\n"
        "  set: [sim.duration=1]\n"
        "  axes:\n"
        "    - {key: controller.beta, grid: 'logspace(-1, 0, 2)'}\n"
        "    - {scale: [initial.dq, initial.ddq], grid: [0.5, 1], name: s}\n"
        "  tolerance: 0.1\n")
    spec = load_sweep(path)
    assert spec.base.config.sim.duration == 1
    assert [a.name for a in spec.axes] == ["controller.beta", "s"]
    assert spec.tolerance == 0.1 and len(expand(spec)) == 4
    # the command line adds axes and replaces options
    more = load_sweep(path, CliAxes(grid=["sim.substeps=1,2"], tolerance=0.2))
    assert len(expand(more)) == 8 and more.tolerance == 0.2
    assert more.digest() != spec.digest()


@pytest.mark.parametrize("block, field", [
    ("  axes: []\n", "sweep.axes"),
    ("  axes:\n    - {key: a.b}\n", "sweep.axes[0]"),
    ("  axes:\n    - {key: controller.beta, grid: [1], colour: red}\n", "sweep.axes[0].colour"),
    ("  axes:\n    - {key: controller.beta, random: 'uniform(0, 1)'}\n", "sweep"),
    ("  axes:\n    - {key: controller.beta, grid: 'linspace(1, 2)'}\n", "sweep.axes[0].grid"),
])
def test_bad_sweep_blocks_name_the_key(tmp_path: Path, block: str, field: str) -> None:
    path = tmp_path / "s.yaml"
    path.write_text("sweep:\n  base: paper_2link\n" + block)
    with pytest.raises(ConfigError) as err:
        load_sweep(path)
    assert err.value.field == field


def test_base_with_a_batch_is_refused() -> None:
    with pytest.raises(ConfigError, match="own batches"):
        load_sweep("paper_2link", CliAxes(
            grid=["controller.beta=1,2"],
            overrides=["batch={size: 2, vary: {initial.dq: {uniform: [0.5, 0.6]}}}"]))
    with pytest.raises(InputError, match="no axes"):
        load_sweep("paper_2link")


def test_schema_requires_samples_with_a_random_axis() -> None:
    with pytest.raises(ValueError, match="samples"):
        SweepConfig.model_validate({"axes": [{"key": "a.b", "random": "uniform(0, 1)"}]})


def test_grouping_batches_points_that_differ_only_in_the_initial_state() -> None:
    spec = load_sweep("paper_2link", CliAxes(grid=["controller.beta=0.5,1"],
                                             scale=["initial.dq=linspace(0.5, 1, 8)"]))
    points = expand(spec)
    tasks = make_tasks(points, workers=2, min_batch=2)
    assert [len(t.points) for t in tasks] == [8, 8] and all(t.batched for t in tasks)
    assert all(len({p.group for p in t.points}) == 1 for t in tasks)
    # one group, four workers: split into four batches
    one = [p for p in points if p.values["controller.beta"] == 1]
    assert [len(t.points) for t in make_tasks(one, workers=4, min_batch=2)] == [2, 2, 2, 2]
    # below min_batch, and with batch=False, point by point
    assert all(not t.batched for t in make_tasks(points, workers=2, min_batch=32))
    assert len(make_tasks(points, workers=2, batch=False)) == 16
    assert len(make_tasks(points, 2, max_batch=3, min_batch=2)) == 6
