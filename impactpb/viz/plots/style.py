"""Shared look of the run figures: colours, resolution, axes grids, impact and period marks.

Every figure is a :class:`matplotlib.figure.Figure` built without pyplot (no global state,
no GUI backend: PNGs are rendered by Agg), so the figures are safe in scripts, tests and
threads.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

FloatArray = npt.NDArray[np.float64]

DPI = 120
"""Resolution of the written PNGs [dots per inch]."""

ACTUAL = "#d62728"
"""Colour of the actual motion (red)."""
DESIRED = "#1f9e3a"
"""Colour of the desired motion and the desired period (green)."""
IMPACT = "#7b2cbf"
"""Colour of the impacts and the cycle times (violet)."""
SURFACE = "#4a5a6a"
"""Colour of the surface's trace (blue-grey)."""
JOINT_COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf",
                "#bcbd22", "#7f7f7f"]
"""Colour of joint j is ``JOINT_COLORS[j % len(JOINT_COLORS)]``."""


def new_figure(n_rows: int, n_cols: int = 1, height: float = 2.2, width: float = 8.0,
               sharex: bool = True) -> tuple[Figure, list[Axes]]:
    """A figure with a grid of axes, flattened row by row.

    Args:
        n_rows: Number of rows of axes.
        n_cols: Number of columns of axes.
        height: Height of one row [in] (the figure is at least 2.8 in high).
        width: Width of the figure [in].
        sharex: Whether the axes share their x axis.

    Returns:
        ``(figure, axes)``.
    """
    fig = Figure(figsize=(width, max(2.8, height * n_rows)), dpi=DPI, layout="constrained")
    axes = fig.subplots(n_rows, n_cols, sharex=sharex, squeeze=False)
    return fig, [ax for row in axes for ax in row]


def mark_impacts(ax: Axes, impact_t: FloatArray, label: bool = False) -> None:
    """Thin vertical lines at the impact times (one collection, cheap for many impacts).

    Args:
        ax: The axes (time on x) [s].
        impact_t: Impact times (K,) [s], finite.
        label: Whether the lines get the legend entry "impact".
    """
    if impact_t.size:
        ax.vlines(impact_t, 0, 1, transform=ax.get_xaxis_transform(), colors=IMPACT,
                  linewidth=0.6, alpha=0.45, zorder=0, label="impact" if label else "_impact")


def mark_period(ax: Axes, td: float | None, ts: float | None, band_label: str) -> None:
    """The desired period T_d as a dashed line, with the band T_d ± T_s when ``ts`` is given.

    Args:
        ax: The axes (cycle time on y) [s].
        td: Desired period T_d [s], or None (nothing is drawn).
        ts: Overrun T_s [s], or None (no band).
        band_label: Legend entry of the band.
    """
    if td is None:
        return
    if ts is not None:
        ax.axhspan(td - ts, td + ts, color=DESIRED, alpha=0.12, label=band_label)
    ax.axhline(td, color=DESIRED, linestyle="--", linewidth=1.0, label="$T_d$")


def joint_labels(n: int, joint_names: Sequence[str] | None) -> list[str]:
    """Axis titles ``"joint j (name)"`` of n joints (without names when they do not fit)."""
    if joint_names is not None and len(joint_names) == n:
        return [f"joint {j + 1} ({joint_names[j]})" for j in range(n)]
    return [f"joint {j + 1}" for j in range(n)]


def save_png(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as a PNG at :data:`DPI` to ``path`` and return the path."""
    fig.savefig(path, dpi=DPI, format="png", metadata={"Software": "impactpb"})
    return path
