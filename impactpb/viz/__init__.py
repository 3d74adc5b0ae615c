"""Visualisation of runs: matplotlib figures and meshcat 3D scenes.

- :mod:`impactpb.viz.plots`: the paper's Fig. 5/6-style figures, per-cycle and batch
  summaries, :func:`write_figures` for ``DIR/figures/*.png``.
- :mod:`impactpb.viz.scene`: the meshcat content of a run (:func:`build_scene`: robots,
  surface, paths, impacts, animation frames), built without a server.
- :mod:`impactpb.viz.meshcat`: :func:`write_scene_html` (self-contained, offline
  ``scene.html`` with the run animated) and :class:`LiveViewer` (a meshcat server).

The names below are loaded on first use, so ``import impactpb.viz`` stays cheap and
matplotlib/meshcat are imported only by the code that needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.viz.meshcat import LiveViewer, scene_html, write_scene_html
    from impactpb.viz.plots import (
        cycle_max_errors,
        plot_batch_summary,
        plot_cycles,
        plot_joint_tracking,
        plot_tip_path,
        plot_tracking_errors,
        write_figures,
    )
    from impactpb.viz.scene import build_scene

_EXPORTS = {
    "LiveViewer": "impactpb.viz.meshcat",
    "build_scene": "impactpb.viz.scene",
    "scene_html": "impactpb.viz.meshcat",
    "write_scene_html": "impactpb.viz.meshcat",
    "cycle_max_errors": "impactpb.viz.plots",
    "plot_batch_summary": "impactpb.viz.plots",
    "plot_cycles": "impactpb.viz.plots",
    "plot_joint_tracking": "impactpb.viz.plots",
    "plot_tip_path": "impactpb.viz.plots",
    "plot_tracking_errors": "impactpb.viz.plots",
    "write_figures": "impactpb.viz.plots",
}

__all__ = [
    "LiveViewer",
    "build_scene",
    "cycle_max_errors",
    "plot_batch_summary",
    "plot_cycles",
    "plot_joint_tracking",
    "plot_tip_path",
    "plot_tracking_errors",
    "scene_html",
    "write_figures",
    "write_scene_html",
]


def __getattr__(name: str) -> Any:
    """Import the public names lazily (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'impactpb.viz' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
