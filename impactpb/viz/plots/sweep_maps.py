"""Region-of-convergence maps of a sweep: a heat map over two axes, and 1-D curves.

:func:`convergence_map` colours each cell (x, y) by the final error on a log scale and
draws the convergence boundary (the 0.5 contour of the converged fraction); where other
axes vary too, a cell shows the worst (largest) error over them and the fraction of its
points that converged. :func:`error_curves` draws the final error against one axis, one
curve per value of a second axis (or the worst case over the others).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from impactpb.errors import InputError

__all__ = ["convergence_map", "error_curves"]

_FLOOR = 1e-8
"""Errors below this are drawn at it [rad] (log colour)."""


def _grid(x: Sequence[float], y: Sequence[float], err: Sequence[float | None],
          ok: Sequence[bool]) -> tuple[Any, Any, Any, Any]:
    """Unique x, y and the (ny, nx) worst error and converged fraction of each cell."""
    xs, ys = np.unique(np.asarray(x, float)), np.unique(np.asarray(y, float))
    worst = np.full((ys.size, xs.size), np.nan)
    frac = np.zeros((ys.size, xs.size))
    count = np.zeros((ys.size, xs.size))
    for xi, yi, e, c in zip(x, y, err, ok):
        i, j = int(np.searchsorted(ys, yi)), int(np.searchsorted(xs, xi))
        value = np.inf if e is None or not np.isfinite(e) else max(float(e), _FLOOR)
        worst[i, j] = value if np.isnan(worst[i, j]) else max(worst[i, j], value)
        frac[i, j] += float(bool(c))
        count[i, j] += 1
    return xs, ys, worst, np.divide(frac, count, out=np.zeros_like(frac), where=count > 0)


def _edges(v: Any) -> Any:
    """Cell edges around sorted centres (geometric when all positive and spread out)."""
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5]) if v[0] <= 0 else v[0] * np.array([0.8, 1.25])
    if np.all(v > 0) and v[-1] / v[0] > 20:
        lv = np.log(v)
        mid = np.exp(0.5 * (lv[1:] + lv[:-1]))
        return np.concatenate([[v[0] ** 2 / mid[0]], mid, [v[-1] ** 2 / mid[-1]]])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def convergence_map(x: Sequence[float], y: Sequence[float], error: Sequence[float | None],
                    converged: Sequence[bool], x_label: str, y_label: str,
                    error_label: str = "final max |Δq| [rad]", title: str = "") -> Figure:
    """A heat map of the final error over two axes, with the convergence boundary.

    Args:
        x: The x value of every point.
        y: The y value of every point.
        error: The final error of every point [rad] (None: the run failed; drawn as the
            largest colour, hatched).
        converged: Whether each point converged.
        x_label: Name of the x axis.
        y_label: Name of the y axis.
        error_label: Label of the colour bar.
        title: Figure title.

    Returns:
        The figure.

    Raises:
        InputError: The inputs are empty or of different lengths.
    """
    if not len(x) or not (len(x) == len(y) == len(error) == len(converged)):
        raise InputError("convergence_map: x, y, error and converged must be non-empty and "
                         "of one length")
    xs, ys, worst, frac = _grid(x, y, error, converged)
    finite = worst[np.isfinite(worst)]
    top = float(finite.max()) if finite.size else 1.0
    shown = np.where(np.isinf(worst), top, worst)
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.subplots()
    bottom = float(finite.min()) if finite.size else _FLOOR
    mesh = ax.pcolormesh(_edges(xs), _edges(ys), np.ma.masked_invalid(shown), shading="flat",
                         norm=LogNorm(vmin=bottom, vmax=max(top, bottom * 10)),
                         cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=error_label)
    failed = np.argwhere(np.isinf(worst))
    for i, j in failed:
        ax.text(xs[j], ys[i], "×", ha="center", va="center", color="red", fontsize=14)
    if xs.size > 1 and ys.size > 1 and frac.min() < 0.5 < frac.max():
        ax.contour(xs, ys, frac, levels=[0.5], colors="white", linewidths=2.0)
    gx, gy = np.meshgrid(xs, ys)
    ax.scatter(gx[frac >= 0.5], gy[frac >= 0.5], marker="o", s=18, facecolors="white",
               edgecolors="black", label="converged")
    if np.all(xs > 0) and xs[-1] / xs[0] > 20:
        ax.set_xscale("log")
    if np.all(ys > 0) and ys[-1] / ys[0] > 20:
        ax.set_yscale("log")
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    ax.set_title(title or "region of convergence (white: boundary, o: converged)")
    return fig


def error_curves(x: Sequence[float], error: Sequence[float | None], x_label: str,
                 series: Sequence[Any] | None = None, series_label: str = "",
                 tolerance: float | None = None,
                 error_label: str = "final max |Δq| [rad]") -> Figure:
    """The final error against one axis: one curve per value of ``series`` (worst case).

    Args:
        x: The x value of every point.
        error: The final error of every point [rad] (None: failed, not drawn).
        x_label: Name of the x axis.
        series: The value of a second axis for every point (one curve each), or None.
        series_label: Name of that axis.
        tolerance: The convergence tolerance [rad], drawn as a dashed line.
        error_label: Label of the y axis.

    Returns:
        The figure.
    """
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.subplots()
    labels = list(series) if series is not None else [None] * len(x)
    for label in sorted(set(labels), key=lambda v: (v is None, v)):
        sel = [(float(a), float(e)) for a, e, s in zip(x, error, labels)
               if s == label and e is not None and np.isfinite(e)]
        if not sel:
            continue
        worst: dict[float, float] = {}
        for a, e in sel:
            worst[a] = max(worst.get(a, 0.0), max(e, _FLOOR))
        xs = sorted(worst)
        name = "worst over the other axes" if label is None else f"{series_label} = {label:.4g}"
        ax.plot(xs, [worst[a] for a in xs], marker="o", label=name)
    if tolerance is not None:
        ax.axhline(tolerance, color="gray", linestyle="--", label=f"tolerance {tolerance:g}")
    ax.set_yscale("log")
    ax.set_xlabel(x_label)
    ax.set_ylabel(error_label)
    ax.legend(fontsize="small")
    return fig
