"""Tests of impactpb.viz.plots on a synthetic hammering run of the paper arm.

The run is built here (no simulator needed): the desired motion swings the tip from the
paper's impact point (-0.2, -0.3) on the wall x = -0.2 out and back once per period; the
actual motion adds a decaying error. The figures are inspected through their Figure objects
(labels, scales, the data drawn), and the written PNGs are decoded.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import matplotlib.image as mpimg
import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from impactpb.errors import InputError
from impactpb.surfaces import Box, FromFunction, Plane, Sphere
from impactpb.viz import plots
from impactpb.viz.plots import figures
from impactpb.viz.plots.time_series import MAX_PEAK_MARKS

WALL = Plane(point=(-0.2, 0.0, 0.0), normal=(1.0, 0.0, 0.0))
PERIOD = 1.0


def synthetic_run(robot: Any, duration: float = 4.0, rate: float = 200.0,
                  err0: float = 0.3, tau: float = 0.8) -> SimpleNamespace:
    """A trajectory-like object: t, q, v, q_d, v_d, impact_t, impact_q, cycle_times."""
    q_imp = robot.inverse_kinematics(np.array([-0.2, -0.3, 0.0]), np.array([-2.0, -1.0]))
    q_far = robot.inverse_kinematics(np.array([0.05, -0.32, 0.0]), np.array([-1.5, -1.0]))
    t = np.arange(0.0, duration + 1e-12, 1.0 / rate)
    phi = np.sin(np.pi * np.mod(t, PERIOD) / PERIOD)
    q_d = q_imp + phi[:, None] * (q_far - q_imp)
    q = q_d + err0 * np.exp(-t / tau)[:, None] * np.stack([np.sin(5 * t), np.cos(4 * t)], 1)
    impact_t = np.arange(1, int(duration / PERIOD) + 1) * PERIOD
    impact_q = np.array([[np.interp(ti, t, q[:, j]) for j in range(2)] for ti in impact_t])
    return SimpleNamespace(
        t=t, q=q, v=np.gradient(q, t, axis=0), q_d=q_d, v_d=np.gradient(q_d, t, axis=0),
        impact_t=impact_t, impact_q=impact_q, cycle_times=np.diff(impact_t, prepend=0.0),
    )


def batch_run(robot: Any, batch: int = 4) -> SimpleNamespace:
    """B robots: the synthetic run with robot-dependent errors, impacts NaN-padded."""
    runs = [synthetic_run(robot, err0=0.1 + 0.1 * b) for b in range(batch)]
    impact_t = np.stack([r.impact_t for r in runs])
    impact_t[0, -1] = np.nan  # robot 0 has one impact fewer
    impact_q = np.stack([r.impact_q for r in runs])
    impact_q[0, -1] = np.nan
    cycle_times = np.stack([r.cycle_times + 0.01 * b for b, r in enumerate(runs)])
    cycle_times[0, -1] = np.nan
    stack = {k: np.stack([getattr(r, k) for r in runs]) for k in ("q", "v", "q_d", "v_d")}
    return SimpleNamespace(t=runs[0].t, impact_t=impact_t, impact_q=impact_q,
                           cycle_times=cycle_times, **stack)


@pytest.fixture(scope="module")
def run(paper_robot: Any) -> SimpleNamespace:
    return synthetic_run(paper_robot)


def _vline_times(ax: Any) -> np.ndarray:
    """x positions of the vertical impact lines drawn with Axes.vlines."""
    xs = [seg[0, 0] for c in ax.collections if isinstance(c, LineCollection)
          for seg in c.get_segments()]
    return np.sort(np.array(xs))


# ----------------------------------------------------------------------------- time series


def test_joint_tracking_axes_data_and_impacts(run: SimpleNamespace) -> None:
    fig = plots.plot_joint_tracking(run.t, run.q, run.q_d, run.impact_t,
                                    joint_names=["joint1", "joint2"])
    assert isinstance(fig, Figure)
    axes = fig.axes
    assert len(axes) == 2
    for j, ax in enumerate(axes):
        assert ax.get_ylabel() == f"$q_{{{j + 1}}}$ [rad]"
        assert f"joint{j + 1}" in ax.get_title(loc="left")
        actual, desired = ax.get_lines()[:2]
        np.testing.assert_allclose(actual.get_ydata(), run.q[:, j])
        np.testing.assert_allclose(desired.get_ydata(), run.q_d[:, j])
        np.testing.assert_allclose(_vline_times(ax), run.impact_t)
    assert axes[-1].get_xlabel() == "time $t$ [s]"
    assert axes[0].get_legend() is not None
    assert "impact" in [t.get_text() for t in axes[0].get_legend().get_texts()]


def test_joint_tracking_without_desired_or_impacts(run: SimpleNamespace) -> None:
    fig = plots.plot_joint_tracking(run.t, run.q)
    assert len(fig.axes[0].get_lines()) == 1
    assert _vline_times(fig.axes[0]).size == 0


def test_tracking_errors_are_q_minus_qd(run: SimpleNamespace) -> None:
    fig = plots.plot_tracking_errors(run.t, run.q, run.v, run.q_d, run.v_d, run.impact_t)
    ax_q, ax_v = fig.axes
    assert "[rad]" in ax_q.get_ylabel() and r"\Delta q" in ax_q.get_ylabel()
    assert "[rad/s]" in ax_v.get_ylabel()
    assert ax_v.get_xlabel() == "time $t$ [s]"
    for j in range(2):
        np.testing.assert_allclose(ax_q.get_lines()[j].get_ydata(), run.q[:, j] - run.q_d[:, j])
        np.testing.assert_allclose(ax_v.get_lines()[j].get_ydata(), run.v[:, j] - run.v_d[:, j])
    np.testing.assert_allclose(_vline_times(ax_v), run.impact_t)


def test_a_prismatic_joint_is_plotted_in_metres(run: SimpleNamespace) -> None:
    names = ["lift", "swing"]
    fig = plots.plot_joint_tracking(run.t, run.q, run.q_d, joint_names=names,
                                    prismatic=(True, False))
    assert [ax.get_ylabel() for ax in fig.axes] == ["$q_{1}$ [m]", "$q_{2}$ [rad]"]
    fig = plots.plot_tracking_errors(run.t, run.q, run.v, run.q_d, run.v_d, joint_names=names,
                                     units=("rad (lift: m)", "rad/s (lift: m/s)"))
    ax_q, ax_v = fig.axes
    assert ax_q.get_ylabel().endswith("[rad (lift: m)]")
    assert ax_v.get_ylabel().endswith("[rad/s (lift: m/s)]")


def test_the_figures_of_a_mixed_arm_name_its_prismatic_joint(
    run: SimpleNamespace, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """write_figures takes the joint kinds and units from the robot."""
    from impactpb.robot import Robot

    mixed = Robot.from_urdf(Path(__file__).resolve().parent / "data" / "prismatic_lift_arm.urdf",
                            tip_frame="tip")
    labels: dict[str, list[str]] = {}

    def spy(name: str) -> Any:
        real = getattr(figures, name)

        def plot(*args: Any, **kwargs: Any) -> Figure:
            fig = real(*args, **kwargs)
            labels[name] = [ax.get_ylabel() for ax in fig.axes]
            return fig

        return plot

    for name in ("plot_joint_tracking", "plot_tracking_errors"):
        monkeypatch.setattr(figures, name, spy(name))
    figures.write_figures(run, mixed, WALL, tmp_path, td=PERIOD, ts=0.2)
    assert labels["plot_joint_tracking"] == ["$q_{1}$ [m]", "$q_{2}$ [rad]"]
    assert [label.split(" [")[-1] for label in labels["plot_tracking_errors"]] == [
        "rad (lift: m)]", "rad/s (lift: m/s)]"]


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda r: plots.plot_joint_tracking(r.t, r.q[:-1]), "q: expected shape"),
        (lambda r: plots.plot_joint_tracking(r.t, r.q, r.q_d[:, :1]), "q_d: expected shape"),
        (lambda r: plots.plot_joint_tracking(r.t[::-1], r.q), "non-decreasing"),
        (lambda r: plots.plot_tracking_errors(r.t, r.q, r.v, r.q_d, r.v_d[:5]), "v_d"),
        (lambda r: plots.plot_joint_tracking(r.t, r.q, prismatic=[True]), "prismatic: expected 2"),
    ],
)
def test_bad_arrays_raise_input_error(run: SimpleNamespace, call: Any, match: str) -> None:
    with pytest.raises(InputError, match=match):
        call(run)


# ----------------------------------------------------------------------------- tip path


def test_plane_axes_world_and_tilted() -> None:
    rng = np.random.default_rng(0)
    uv = rng.normal(size=(200, 2))
    xy = np.column_stack([uv, np.full(200, 0.3)])
    origin, e1, e2, labels = plots.plane_axes(xy)
    assert labels == ("$x$ [m]", "$y$ [m]")
    np.testing.assert_allclose(origin, [0, 0, 0.3])
    xz = np.column_stack([uv[:, 0], np.full(200, -1.0), uv[:, 1]])
    assert plots.plane_axes(xz)[3] == ("$x$ [m]", "$z$ [m]")
    # a plane tilted by 45° about x: in-plane axes orthonormal, vertical from -gravity
    n = np.array([0.0, -1.0, 1.0]) / np.sqrt(2)
    a, b = np.array([1.0, 0.0, 0.0]), np.cross(n, [1.0, 0.0, 0.0])
    pts = uv[:, :1] * a + uv[:, 1:] * b
    origin, e1, e2, labels = plots.plane_axes(pts, gravity=(0, 0, -9.81))
    assert labels[1] == "in-plane vertical [m]"
    for e in (e1, e2):
        assert abs(e @ n) < 1e-9 and abs(np.linalg.norm(e) - 1) < 1e-12
    assert abs(e1 @ e2) < 1e-12 and e2[2] > 0.5


def _contour_vertices(ax: Any) -> np.ndarray:
    verts = []
    for c in ax.collections:
        if hasattr(c, "get_paths") and c.__class__.__name__ in ("QuadContourSet", "ContourSet"):
            if c.get_linewidths() is not None and len(c.levels) == 1 and c.levels[0] == 0:
                verts += [p.vertices for p in c.get_paths() if len(p.vertices)]
    return np.concatenate(verts) if verts else np.zeros((0, 2))


def test_tip_path_draws_wall_paths_and_impacts(paper_robot: Any, run: SimpleNamespace) -> None:
    tip = paper_robot.tip_position(run.q)
    tip_d = paper_robot.tip_position(run.q_d)
    impacts = paper_robot.tip_position(run.impact_q)
    fig = plots.plot_tip_path(tip, tip_d, WALL, impacts, gravity=paper_robot.gravity)
    (ax,) = fig.axes
    assert ax.get_xlabel() == "$x$ [m]" and ax.get_ylabel() == "$y$ [m]"
    wall = _contour_vertices(ax)
    assert len(wall) > 10
    np.testing.assert_allclose(wall[:, 0], -0.2, atol=2e-3)  # the plane's trace x = -0.2
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("desired" in s for s in labels) and any("actual" in s for s in labels)
    assert "impacts" in labels
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    np.testing.assert_allclose(lines["desired $x_d = f(q_d)$"].get_xdata(), tip_d[:, 0])
    np.testing.assert_allclose(lines["actual $x = f(q)$"].get_ydata(), tip[:, 1])
    scatter = next(c for c in ax.collections if c.get_label() == "impacts")
    np.testing.assert_allclose(scatter.get_offsets(), impacts[:, :2])
    assert ax.get_aspect() == 1.0


@pytest.mark.parametrize(
    "surface",
    [Sphere(center=(-0.35, -0.3, 0.0), radius=0.15),
     Box(center=(-0.3, -0.3, 0.0), half_extents=(0.1, 0.1, 0.5)),
     FromFunction(lambda x: x[..., 0] + 0.2)],
    ids=["sphere", "box", "function"],
)
def test_tip_path_draws_any_surface_section(paper_robot: Any, run: SimpleNamespace,
                                           surface: Any) -> None:
    fig = plots.plot_tip_path(paper_robot.tip_position(run.q), surface=surface)
    wall = _contour_vertices(fig.axes[0])
    assert len(wall) > 10
    pts = np.column_stack([wall, np.zeros(len(wall))])
    f = np.asarray(surface.distance(pts))
    assert np.max(np.abs(f)) < 5e-3  # the drawn line is the zero level


def test_tip_path_rejects_bad_shape() -> None:
    with pytest.raises(InputError, match="tip"):
        plots.plot_tip_path(np.zeros((10, 2)))


# ----------------------------------------------------------------------------- cycles


def test_cycle_max_errors_per_cycle(run: SimpleNamespace) -> None:
    errs = plots.cycle_max_errors(run.t, run.q, run.q_d, run.impact_t)
    assert errs.shape == run.impact_t.shape
    dq = np.max(np.abs(run.q - run.q_d), axis=1)
    first = (run.t >= 0) & (run.t <= run.impact_t[0])
    second = (run.t >= run.impact_t[0]) & (run.t <= run.impact_t[1])
    assert errs[0] == pytest.approx(dq[first].max())
    assert errs[1] == pytest.approx(dq[second].max())
    assert np.all(np.diff(errs) < 0)  # the synthetic error decays


def test_cycles_figure_scales_band_and_lyapunov(run: SimpleNamespace) -> None:
    errs = plots.cycle_max_errors(run.t, run.q, run.q_d, run.impact_t)
    v_post = SimpleNamespace(v_post=np.exp(-np.arange(errs.size, dtype=float)))
    fig = plots.plot_cycles(run.cycle_times, errs, td=1.0, ts=0.3, lyapunov=v_post)
    ax_t, ax_e, ax_v = fig.axes
    assert ax_t.get_ylabel() == "cycle time $T_i$ [s]"
    assert ax_e.get_yscale() == "log" and "[rad]" in ax_e.get_ylabel()
    assert ax_v.get_yscale() == "log" and "[J]" in ax_v.get_ylabel()
    assert ax_v.get_xlabel() == "cycle $i$"
    (band,) = ax_t.patches  # the T_d ± T_s band of assumption (19), an axhspan rectangle
    assert band.get_y() == pytest.approx(0.7)
    assert band.get_y() + band.get_height() == pytest.approx(1.3)
    np.testing.assert_allclose(ax_e.get_lines()[0].get_ydata(), errs)
    np.testing.assert_allclose(ax_t.get_lines()[-1].get_ydata(), run.cycle_times)
    only_times = plots.plot_cycles(run.cycle_times)
    assert len(only_times.axes) == 1


def test_cycles_figure_shows_v_v2_and_velocity_errors(run: SimpleNamespace) -> None:
    k = run.cycle_times.size
    v = np.exp(-np.arange(k, dtype=float))
    v2 = 10.0 - np.arange(k, dtype=float)
    v2[-1] = np.nan  # the last cycle's V2 needs the next cycle
    dv, late = np.full(k, 2.0), np.full(k, 0.1)
    fig = plots.plot_cycles(run.cycle_times, None, 1.0, 0.3, v, v2=v2, max_dv=dv,
                            max_dv_late=late)
    ax_t, ax_dv, ax_v = fig.axes
    assert "\\dot q" in ax_dv.get_ylabel() and ax_dv.get_yscale() == "log"
    whole, after = ax_dv.get_lines()
    np.testing.assert_allclose(whole.get_ydata(), dv)
    np.testing.assert_allclose(after.get_ydata(), late)
    lines = {line.get_label(): line for line in ax_v.get_lines()}
    np.testing.assert_allclose(lines["$V(t_{si}^+)$ (21)"].get_ydata(), v)
    v2_line = lines["$V_2(t_{si}^+)$ (34)"]
    np.testing.assert_allclose(v2_line.get_ydata(), v2[:-1])  # NaN left out
    np.testing.assert_allclose(v2_line.get_xdata(), np.arange(1, k))
    with pytest.raises(InputError, match="v2: expected one value per cycle"):
        plots.plot_cycles(run.cycle_times, v2=np.ones(k + 1))


def test_tracking_errors_mark_the_feedforward_peaks(run: SimpleNamespace) -> None:
    times, values = run.impact_t[:-1] + 0.001, np.array([8.8, 15.7, 14.6])
    fig = plots.plot_tracking_errors(run.t, run.q, run.v, run.q_d, run.v_d, run.impact_t,
                                     feedforward_peaks=(times, values))
    ax_q, ax_v = fig.axes
    for ax in (ax_q, ax_v):  # one dotted collection per axis, a vertical segment per cycle
        (peaks,) = [c for c in ax.collections if c.get_label().endswith("peaks")
                    or "feedforward" in c.get_label()]
        segments = peaks.get_segments()
        np.testing.assert_allclose([s[0, 0] for s in segments], times)
        np.testing.assert_allclose([s[1, 0] for s in segments], times)
    labels = [c.get_label() for c in ax_q.collections]
    assert any("max 15.7 N·m" in label and f"t = {times[1]:.3f} s" in label for label in labels)


def test_many_feedforward_peaks_mark_the_largest_only(run: SimpleNamespace) -> None:
    count = MAX_PEAK_MARKS + 1
    times = np.linspace(run.t[0], run.t[-1], count)
    values = np.arange(count, dtype=float)
    values[7] = 99.0
    fig = plots.plot_tracking_errors(run.t, run.q, run.v, run.q_d, run.v_d, run.impact_t,
                                     feedforward_peaks=(times, values))
    (peaks,) = [c for c in fig.axes[0].collections if "feedforward" in c.get_label()]
    np.testing.assert_allclose([s[0, 0] for s in peaks.get_segments()], [times[7]])
    assert peaks.get_label().startswith("largest feedforward peak (99 N·m")


@pytest.mark.parametrize("as_dicts", [False, True], ids=["CycleTable", "metrics-cycles"])
def test_write_figures_from_a_cycle_table(paper_robot: Any, run: SimpleNamespace,
                                          tmp_path: Path, as_dicts: bool) -> None:
    k = run.impact_t.size
    rows = [dict(v_post=0.1 / (i + 1), v2_post=None if i == k - 1 else 1.0 - 0.1 * i,
                 max_abs_dv=1.0, max_abs_dv_late=0.1, feedforward_peak=5.0 + i,
                 feedforward_peak_time=float(run.impact_t[i]) - 0.5)
            for i in range(k)]
    table = rows if as_dicts else SimpleNamespace(rows=[SimpleNamespace(**r) for r in rows])
    columns = figures._table_columns(table)
    assert columns is not None
    np.testing.assert_allclose(columns["v2_post"], [1.0 - 0.1 * i for i in range(k - 1)]
                               + [np.nan])
    np.testing.assert_allclose(columns["feedforward_peak"], 5.0 + np.arange(k))
    paths = plots.write_figures(run, paper_robot, WALL, tmp_path, td=1.0, ts=0.3,
                                lyapunov=table)
    assert [p.name for p in paths] == ["joint_tracking.png", "tracking_errors.png",
                                       "tip_path.png", "cycles.png"]
    for p in paths:
        _check_png(p)


def test_a_long_tip_path_is_drawn_through_every_kth_row() -> None:
    np.testing.assert_array_equal(figures._drawn_rows(figures.TIP_PATH_POINTS),
                                  np.arange(figures.TIP_PATH_POINTS))
    rows = figures._drawn_rows(3 * figures.TIP_PATH_POINTS + 5)
    assert rows[0] == 0 and rows[-1] == 3 * figures.TIP_PATH_POINTS + 4
    assert figures.TIP_PATH_POINTS // 2 <= rows.size <= figures.TIP_PATH_POINTS + 1
    assert np.all(np.diff(rows) > 0) and np.max(np.diff(rows)) == 4


def test_cycles_rejects_mismatched_lengths(run: SimpleNamespace) -> None:
    with pytest.raises(InputError, match="one value per cycle"):
        plots.plot_cycles(run.cycle_times, np.ones(run.cycle_times.size + 1))


# ----------------------------------------------------------------------------- batch


def test_batch_summary_median_and_band(paper_robot: Any) -> None:
    b = batch_run(paper_robot, batch=4)
    fig = plots.plot_batch_summary(b.t, b.q, b.q_d, b.v, b.v_d, b.cycle_times, td=1.0, ts=0.3)
    ax_q, ax_v, ax_c = fig.axes
    assert ax_q.get_yscale() == "log" and "[rad]" in ax_q.get_ylabel()
    assert "[rad/s]" in ax_v.get_ylabel()
    assert ax_c.get_xlabel() == "cycle $i$"
    per_robot = np.max(np.abs(b.q - b.q_d), axis=2)
    np.testing.assert_allclose(ax_q.get_lines()[0].get_ydata(),
                               np.maximum(np.median(per_robot, axis=0), 1e-16))
    band = ax_q.collections[0].get_paths()[0].vertices
    assert band[:, 1].max() <= per_robot.max() + 1e-12
    assert band[:, 1].max() >= np.percentile(per_robot, 90, axis=0).max() - 1e-12
    median_t = ax_c.get_lines()[0].get_ydata()
    np.testing.assert_allclose(median_t[:-1], np.median(b.cycle_times[:, :-1], axis=0))
    np.testing.assert_allclose(median_t[-1], np.median(b.cycle_times[1:, -1]))  # NaN skipped


def test_batch_summary_rejects_single_run(run: SimpleNamespace) -> None:
    with pytest.raises(InputError, match="batch"):
        plots.plot_batch_summary(run.t, run.q, run.q_d)


# ----------------------------------------------------------------------------- writing


def _check_png(path: Path) -> None:
    assert path.is_file() and path.suffix == ".png"
    size = path.stat().st_size
    assert 5_000 < size < 200_000, f"{path.name}: {size} bytes"
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 500
    assert len(np.unique(img[..., :3].reshape(-1, 3).round(2), axis=0)) > 20  # not blank


def test_write_figures_single(paper_robot: Any, run: SimpleNamespace, tmp_path: Path) -> None:
    reference = SimpleNamespace(period=1.0, overrun=0.3)
    paths = plots.write_figures(run, paper_robot, WALL, tmp_path, reference=reference,
                                lyapunov=np.ones(run.impact_t.size))
    names = [p.name for p in paths]
    assert names == ["joint_tracking.png", "tracking_errors.png", "tip_path.png", "cycles.png"]
    for p in paths:
        assert p.parent == tmp_path / "figures"
        _check_png(p)


def test_write_figures_batch(paper_robot: Any, tmp_path: Path) -> None:
    b = batch_run(paper_robot, batch=4)
    paths = plots.write_figures(b, paper_robot, WALL, tmp_path, td=1.0, ts=0.3)
    names = [p.name for p in paths]
    assert names == ["joint_tracking.png", "tracking_errors.png", "tip_path.png", "cycles.png",
                     "batch_summary.png"]
    for p in paths:
        _check_png(p)


def test_write_figures_without_desired_motion(paper_robot: Any, run: SimpleNamespace,
                                              tmp_path: Path) -> None:
    passive = SimpleNamespace(t=run.t, q=run.q, v=run.v, q_d=None, v_d=None,
                              impact_t=np.zeros(0), impact_q=np.zeros((0, 2)),
                              cycle_times=np.zeros(0))
    paths = plots.write_figures(passive, paper_robot, None, tmp_path)
    assert [p.name for p in paths] == ["joint_tracking.png", "tip_path.png"]


def test_write_figures_passive_run_logs_nan_desired(paper_robot: Any, run: SimpleNamespace,
                                                    tmp_path: Path) -> None:
    nan = np.full_like(run.q, np.nan)
    passive = SimpleNamespace(t=run.t, q=run.q, v=run.v, q_d=nan, v_d=nan,
                              impact_t=run.impact_t, impact_q=run.impact_q,
                              cycle_times=run.cycle_times)
    paths = plots.write_figures(passive, paper_robot, WALL, tmp_path)
    assert [p.name for p in paths] == ["joint_tracking.png", "tip_path.png", "cycles.png"]


def test_cycle_max_errors_ignore_nan_rows(run: SimpleNamespace) -> None:
    q = np.array(run.q)
    q[run.t > 2.5] = np.nan  # failed after 2.5 s
    errs = plots.cycle_max_errors(run.t, q, run.q_d, run.impact_t)
    full = plots.cycle_max_errors(run.t, run.q, run.q_d, run.impact_t)
    np.testing.assert_allclose(errs[:2], full[:2])
    assert np.isfinite(errs[2]) and np.isnan(errs[3])
