"""Matplotlib figures of a run, in the style of the paper's Figs. 5 and 6.

Every function returns a :class:`matplotlib.figure.Figure` built without pyplot (no global
state, no GUI backend), so it is safe in scripts, tests and threads. Modules (one concept
each): :mod:`~.style` (colours, resolution, shared marks), :mod:`~.inputs` (array checks),
:mod:`~.time_series` (joint tracking, Fig. 5; tracking errors), :mod:`~.tip_path` (tip path
in the plane of motion, Fig. 6), :mod:`~.cycles` (per-cycle summary), :mod:`~.batch`
(spread over a batch) and :mod:`~.figures` (:func:`write_figures`, the PNGs of
``impactpb run``).
"""

from impactpb.viz.plots.batch import plot_batch_summary
from impactpb.viz.plots.cycles import cycle_max_errors, plot_cycles
from impactpb.viz.plots.figures import write_figures
from impactpb.viz.plots.time_series import plot_joint_tracking, plot_tracking_errors
from impactpb.viz.plots.tip_path import plane_axes, plot_tip_path

__all__ = [
    "cycle_max_errors",
    "plane_axes",
    "plot_batch_summary",
    "plot_cycles",
    "plot_joint_tracking",
    "plot_tip_path",
    "plot_tracking_errors",
    "write_figures",
]
