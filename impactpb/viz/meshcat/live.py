"""A live meshcat viewer: a server the user visits, updated from Python while a run goes.

:class:`LiveViewer` opens a meshcat server the user visits at :attr:`LiveViewer.url`, and
shows configurations (:meth:`LiveViewer.display`, e.g. while a simulation runs, or as the
``progress`` callback of ``simulate``), draws a run with its animation
(:meth:`LiveViewer.show_run`) or replays it in real time (:meth:`LiveViewer.replay`).
"""

from __future__ import annotations

import contextlib
import math
import time
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from impactpb.errors import ImpactPBError, InputError
from impactpb.viz.meshcat.send import ROOT, send_animation, send_static
from impactpb.viz.meshcat.server import call, shutdown, start_visualizer
from impactpb.viz.scene.motion import fill_gaps, validate_motion
from impactpb.viz.scene.robot_visuals import robot_geometry_nodes, skeleton_placements
from impactpb.viz.scene.run_scene import Scene, build_pose_scene, build_scene

__all__ = ["LiveViewer"]


class LiveViewer:
    """A meshcat server showing a robot and a surface, updated from Python.

    Example::

        viewer = LiveViewer(robot, surface)
        print(viewer.url)                          # open it in a browser
        viewer.replay(traj.t, traj.q, speed=0.5)   # half real time
        viewer.close()

    Args:
        robot: The :class:`impactpb.robot.Robot`.
        surface: The surface, or None.
        n_robots: Number of robots shown (a batch is drawn overlaid).
        open_browser: Open :attr:`url` in the default web browser.
        timeout: Longest wait for an answer of the server [s].

    Raises:
        InputError: If ``n_robots`` is not a positive integer.
        ImpactPBError: If the meshcat server cannot be started.
    """

    def __init__(self, robot: Any, surface: Any = None, *, n_robots: int = 1,
                 open_browser: bool = False, timeout: float = 30.0) -> None:
        if not (isinstance(n_robots, int) and n_robots >= 1):
            raise InputError(f"n_robots: expected a positive integer, got {n_robots!r}")
        self._robot = robot
        self._surface = surface
        self._n_robots = n_robots
        self._n = int(robot.model.nq)
        self._closed = True
        self._vis: Any = start_visualizer(timeout)
        self._closed = False
        try:
            visual_model = getattr(robot, "visual_model", None)
            nodes, ids = robot_geometry_nodes(visual_model, "robot/0")
            self._geometry = [(n.path.split("/", 2)[2], gid) for n, gid in zip(nodes, ids,
                                                                                strict=True)]
            q0 = np.tile(pin.neutral(robot.model), (n_robots, 1))
            self._load(build_pose_scene(robot, surface, q0), play=False)
            if open_browser:
                self._vis.open()
        except BaseException:
            self.close()
            raise

    @property
    def url(self) -> str:
        """Address of the viewer page, e.g. ``http://127.0.0.1:7000/static/``."""
        return str(self._vis.url())

    @property
    def closed(self) -> bool:
        """True once :meth:`close` ran."""
        return self._closed

    @property
    def server_pid(self) -> int | None:
        """Process id of the meshcat server started for this viewer."""
        proc = getattr(self._vis.window, "server_proc", None)
        return None if proc is None else int(proc.pid)

    def _check_open(self) -> None:
        if self._closed:
            raise ImpactPBError("this LiveViewer is closed")

    def _load(self, scene: Scene, play: bool) -> None:
        call(self._vis[ROOT].delete)
        call(send_static, self._vis, scene)
        call(send_animation, self._vis, scene, play=play)

    def display(self, q: npt.ArrayLike) -> None:
        """Show configuration(s) ``q``: (n,) or (n_robots, n) [rad].

        Raises:
            InputError: If ``q`` has the wrong shape or non-finite values.
        """
        self._check_open()
        qs = np.asarray(q, dtype=float)
        qs = qs[None] if qs.ndim == 1 else qs
        if qs.shape != (self._n_robots, self._n) or not np.all(np.isfinite(qs)):
            raise InputError(
                f"q: expected {self._n} finite joint positions [rad] for each of "
                f"{self._n_robots} robot(s), got shape {np.asarray(q).shape}"
            )
        model = self._robot.model
        visual_model = getattr(self._robot, "visual_model", None)
        root = self._vis[ROOT]
        if not self._geometry:  # no visual geometry: the joint/tip spheres of build_scene
            for b, qb in enumerate(qs):
                for k, m in enumerate(skeleton_placements(self._robot, qb[None])[0]):
                    call(root[f"robot/{b}/skeleton_{k}"].set_transform, m)
            return
        data = model.createData()
        gdata = pin.GeometryData(visual_model)
        for b, qb in enumerate(qs):
            pin.forwardKinematics(model, data, qb)
            pin.updateGeometryPlacements(model, data, visual_model, gdata)
            for name, gid in self._geometry:
                call(root[f"robot/{b}/{name}"].set_transform, gdata.oMg[gid].homogeneous)

    def show_run(self, t: npt.ArrayLike, q: npt.ArrayLike, q_d: npt.ArrayLike | None = None,
                 impacts: npt.ArrayLike | None = None, fps: float = 30.0,
                 play: bool = False) -> Scene:
        """Draw a run (tip paths, impacts, the surface around them) and load its animation.

        The animation is played and scrubbed from the "Animations" panel of the page.

        Args:
            t: Sample times (N,) [s].
            q: Joint positions (N, n), or (n_robots, N, n) [rad].
            q_d: Desired joint positions, shape of ``q`` [rad], or None.
            impacts: Joint positions at the impacts (K, n) or (n_robots, K, n) [rad].
            fps: Animation frames per second of simulated time [1/s].
            play: Start playing (looping) at once.

        Returns:
            The :class:`Scene` drawn.

        Raises:
            InputError: On arrays of the wrong shape.
        """
        self._check_open()
        ts, qs = validate_motion(t, q, self._n, "q", allow_nan=True)
        if qs.reshape(-1, ts.size, self._n).shape[0] != self._n_robots:
            raise InputError(f"q: this viewer shows {self._n_robots} robot(s), got {qs.shape}")
        scene = build_scene(self._robot, self._surface, ts, qs, q_d=q_d, impacts=impacts,
                            fps=fps)
        self._load(scene, play=play)
        return scene

    def replay(self, t: npt.ArrayLike, q: npt.ArrayLike, speed: float = 1.0,
               q_d: npt.ArrayLike | None = None, impacts: npt.ArrayLike | None = None,
               fps: float = 30.0) -> int:
        """Replay a run, blocking, at ``speed`` × real time.

        The paths and impacts are drawn first (:meth:`show_run`); then a configuration is
        sent about ``fps`` times per second of wall time, each showing the simulated time
        ``t[0] + speed × elapsed wall time`` (so a slow viewer drops frames, it does not lag).

        Args:
            t: Sample times (N,) [s].
            q: Joint positions (N, n), or (n_robots, N, n) [rad].
            speed: Playback speed, > 0 (1 = real time, 0.5 = half speed).
            q_d: Desired joint positions, shape of ``q`` [rad], or None.
            impacts: Joint positions at the impacts [rad], or None.
            fps: Frames per second of wall time [1/s].

        Returns:
            The number of frames sent.

        Raises:
            InputError: On a bad ``speed`` or bad arrays.
        """
        if not (isinstance(speed, (int, float)) and speed > 0 and math.isfinite(speed)):
            raise InputError(f"speed: expected a positive playback speed, got {speed!r}")
        ts, qs = validate_motion(t, q, self._n, "q", allow_nan=True)
        self.show_run(ts, qs, q_d=q_d, impacts=impacts, fps=fps, play=False)
        batch_q = np.stack([fill_gaps(qb) for qb in qs.reshape(-1, ts.size, self._n)])
        period = 1.0 / fps
        start = time.perf_counter()
        frames = 0
        while True:
            sim_t = min(ts[0] + speed * (time.perf_counter() - start), ts[-1])
            qk = np.array([[np.interp(sim_t, ts, qb[:, j]) for j in range(self._n)]
                           for qb in batch_q])
            self.display(qk)
            frames += 1
            if sim_t >= ts[-1]:
                return frames
            time.sleep(period - (time.perf_counter() - start) % period)

    def __call__(self, t: float, *args: Any, q: npt.ArrayLike | None = None,
                 **kwargs: Any) -> None:
        """Progress-callback form: show ``q`` while a simulation runs.

        ``simulate(..., progress=viewer)`` may call this as often as it likes; the
        configuration (n,) or (n_robots, n) [rad], passed as the keyword ``q``, is sent at
        most :attr:`max_rate` times per second of wall time. Calls without ``q`` (or after
        :meth:`close`) do nothing.

        Args:
            t: Simulated time [s] (unused; for the callback signature).
            *args: Ignored (other progress fields, e.g. the impact counts).
            q: Current joint positions [rad], or None.
            **kwargs: Ignored.
        """
        if q is None or self._closed:
            return
        now = time.monotonic()
        if now - self._last_live < 1.0 / self.max_rate:
            return
        self._last_live = now
        self.display(q)

    max_rate: float = 30.0
    """Largest number of :meth:`__call__` updates sent per second of wall time [1/s]."""

    _last_live: float = -math.inf

    def close(self) -> None:
        """Stop the meshcat server (idempotent)."""
        if not self._closed:
            self._closed = True
            shutdown(self._vis)

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()
