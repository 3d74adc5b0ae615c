"""Meshcat 3D views of a run: a self-contained ``scene.html`` and a live viewer.

- :func:`write_scene_html` bakes a whole run (the scene of
  :func:`impactpb.viz.scene.build_scene`) into one HTML file that opens offline in any
  browser, with the motion as a looping animation at ``fps`` frames per second of
  simulated time.
- :class:`LiveViewer` opens a meshcat server the user visits at :attr:`LiveViewer.url`, and
  shows configurations or replays a run in real time.

Modules (one concept each): :mod:`~.server` (a local meshcat server's lifecycle),
:mod:`~.send` (a scene and its animation sent to a viewer), :mod:`~.static_html` (the
offline page) and :mod:`~.live` (:class:`LiveViewer`).
"""

from impactpb.viz.meshcat.live import LiveViewer
from impactpb.viz.meshcat.static_html import scene_html, write_scene_html

__all__ = ["LiveViewer", "scene_html", "write_scene_html"]
