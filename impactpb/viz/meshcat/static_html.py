"""A self-contained ``scene.html`` of a run that opens offline in any browser.

Meshcat 0.3.2 builds static HTML only through its server: ``Visualizer.static_html()`` asks
the zmq server for the scene tree and inlines ``main.min.js`` (three.js) and every command
as a base64 ``data:`` URL, so the page makes no network request. A local server is
therefore started for each page (:func:`~impactpb.viz.meshcat.server.meshcat_server`) and
always shut down afterwards, also on errors.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy.typing as npt

from impactpb.viz.meshcat.send import send_animation, send_static
from impactpb.viz.meshcat.server import call, meshcat_server
from impactpb.viz.scene.run_scene import build_scene

__all__ = ["scene_html", "write_scene_html"]


def scene_html(
    robot: Any,
    surface: Any,
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    q_d: npt.ArrayLike | None = None,
    impacts: npt.ArrayLike | None = None,
    fps: float = 30.0,
    impact_t: npt.ArrayLike | None = None,
) -> str:
    """The self-contained HTML page of a run (see :func:`write_scene_html`)."""
    scene = build_scene(robot, surface, t, q, q_d=q_d, impacts=impacts, fps=fps,
                        impact_t=impact_t)
    with meshcat_server() as vis:
        call(send_static, vis, scene)
        call(send_animation, vis, scene)
        html: str = call(vis.static_html)
    return html


def write_scene_html(
    path: str | Path,
    robot: Any,
    surface: Any,
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    q_d: npt.ArrayLike | None = None,
    impacts: npt.ArrayLike | None = None,
    fps: float = 30.0,
    impact_t: npt.ArrayLike | None = None,
) -> Path:
    """Write a self-contained, offline ``scene.html`` with the whole run animated.

    The page holds three.js and every object inline (no ``src``/``href`` to the network);
    the animation plays on load and loops. The page grows with the run length and the meshes
    (three.js alone is about 0.85 MB; mesh files are embedded in base64).

    Args:
        path: Output file (its folder is created).
        robot: The :class:`impactpb.robot.Robot`.
        surface: The surface, or None.
        t: Sample times (N,) [s].
        q: Joint positions (N, n) or (B, N, n) [rad].
        q_d: Desired joint positions, shape of ``q`` [rad], or None.
        impacts: Joint positions at the impacts (K, n) or (B, K, n) [rad], or None.
        fps: Frames per second of simulated time [1/s] (30-60 is smooth).
        impact_t: Impact times (K,) or (B, K) [s], used when ``impacts`` is None.

    Returns:
        The path written.

    Raises:
        InputError: On bad arrays or ``fps``.
        ImpactPBError: If the local meshcat server cannot be started or stops answering.
    """
    out = Path(path)
    html = scene_html(robot, surface, t, q, q_d=q_d, impacts=impacts, fps=fps, impact_t=impact_t)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(html, encoding="utf-8")
    return out
