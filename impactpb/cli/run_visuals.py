"""The optional visual files of ``impactpb run``: ``figures/*.png`` and ``scene.html``.

Each writer returns the summary entries of what it wrote. A figure that cannot be drawn
is a warning, not a failure of the run: the trajectory and metrics are already saved.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from impactpb.errors import ImpactPBError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.config import BuiltExperiment

__all__ = ["write_figures", "write_html"]


def _cycle_rows(built: BuiltExperiment, trajectory: Any, metrics: dict[str, Any]) -> Any:
    """The figures' per-cycle rows (V, V2, max |Δq̇|, feedforward peak), or None.

    The ``cycles`` of ``metrics.json`` (the figures show the table the metrics hold, not a
    second evaluation of it), for a repetitive controller's single run.
    """
    cfg = built.experiment.config.controller
    if built.reference is None or cfg.type != "repetitive" or np.ndim(trajectory.q) != 2:
        return None
    return metrics.get("cycles") or None


def write_figures(built: BuiltExperiment, trajectory: Any, out_dir: Path,
                  metrics: dict[str, Any]) -> list[str]:
    """Write ``out_dir/figures/*.png``; ``["figures/ (N png)"]``, or ``[]`` with a warning.

    ``metrics``: what :func:`impactpb.outputs.write_run` wrote (its ``cycles`` table).
    """
    from impactpb.outputs import FIGURES_DIR
    from impactpb.viz import write_figures as plot_figures

    try:
        paths = plot_figures(
            trajectory, built.robot, built.surface, out_dir,
            reference=built.reference, lyapunov=_cycle_rows(built, trajectory, metrics),
        )
    except (ImportError, OSError, ValueError, RuntimeError, ImpactPBError) as err:
        print(f"warning: figures not written: {type(err).__name__}: {err}", file=sys.stderr)
        return []
    return [f"{FIGURES_DIR}/ ({len(paths)} png)"]


def write_html(built: BuiltExperiment, trajectory: Any, out_dir: Path) -> list[str]:
    """Write ``out_dir/scene.html`` (self-contained 3D animation); ``["scene.html (X MB)"]``."""
    from impactpb.outputs import SCENE_FILE
    from impactpb.viz import write_scene_html

    path = out_dir / SCENE_FILE
    q_d = np.asarray(trajectory.q_d)
    write_scene_html(
        path, built.robot, built.surface, np.asarray(trajectory.t), np.asarray(trajectory.q),
        q_d=q_d if np.all(np.isfinite(q_d)) else None,
        impact_t=np.asarray(trajectory.impact_t),
    )
    size = path.stat().st_size / 1e6
    return [f"{SCENE_FILE} ({size:.1f} MB)"]
