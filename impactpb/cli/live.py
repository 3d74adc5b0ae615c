"""``impactpb run --viz``: watch the running simulation in a live meshcat viewer."""

from __future__ import annotations

import sys
import time
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.config import BuiltExperiment

__all__ = ["LiveWatch"]


class _Watched:
    """A controller proxy that keeps a copy of the last measured q (for ``--viz``).

    Model-free like the controller it wraps: it only sees what the controller sees.
    """

    def __init__(self, inner: Any) -> None:
        self._inner = inner
        self.n = inner.n
        self.latest: np.ndarray[Any, Any] | None = None

    def reset(self, batch_size: int) -> None:
        """Forwarded."""
        self._inner.reset(batch_size)

    def torque(self, s: Any, q: Any, v: Any, q_d: Any, v_d: Any) -> Any:
        """Forwarded, keeping a copy of ``q`` (B, n) [rad]."""
        self.latest = np.array(q, dtype=float)
        return self._inner.torque(s, q, v, q_d, v_d)

    def end_cycle(self, robots: Any, cycle_time: Any) -> None:
        """Forwarded."""
        self._inner.end_cycle(robots, cycle_time)


def _watched_zero_torque(n: int) -> Any:
    """A ZeroTorque (the simulator requires one for passive runs) that remembers q."""
    from impactpb.control import ZeroTorque

    class WatchedZeroTorque(ZeroTorque):
        latest: np.ndarray[Any, Any] | None = None

        def torque(self, s: Any, q: Any, v: Any, q_d: Any, v_d: Any) -> Any:
            self.latest = np.array(q, dtype=float)
            return super().torque(s, q, v, q_d, v_d)

    return WatchedZeroTorque(n)


class LiveWatch:
    """Show the running simulation in a meshcat viewer (a progress callback).

    The simulator's progress callback reports only the time and the impact count, so the
    controller is wrapped (:class:`_Watched`) and each progress call displays the latest
    measured q. The run is paced to real time (a fast simulation would flash past) and
    displayed at about :attr:`FPS` frames per second.

    Attributes:
        built: The experiment to run instead of the given one: its controller is wrapped
            and its progress interval is 1 / :attr:`FPS` [s].
        viewer: The live meshcat viewer (its URL is printed on stderr).
    """

    FPS = 30.0

    def __init__(self, built: BuiltExperiment) -> None:
        import dataclasses

        from impactpb.control import ZeroTorque
        from impactpb.sim import SimSettings
        from impactpb.viz import LiveViewer

        inner = built.controller
        self._watched: Any = (
            _watched_zero_torque(inner.n) if isinstance(inner, ZeroTorque) else _Watched(inner)
        )
        settings = SimSettings(**{**built.settings.as_dict(), "progress_interval": 1 / self.FPS})
        self.built = dataclasses.replace(built, controller=self._watched, settings=settings)
        self.viewer = LiveViewer(built.robot, built.surface, n_robots=built.batch_size)
        print(f"meshcat viewer: {self.viewer.url}", file=sys.stderr, flush=True)
        self._start: float | None = None

    def __call__(self, t: float, impacts: Any = None, *args: Any, **kwargs: Any) -> None:
        """Display the latest configuration; wait until wall time catches up with ``t``."""
        now = time.perf_counter()
        if self._start is None:
            self._start = now - float(t)
        q = self._watched.latest
        if q is not None:
            self.viewer.display(q if q.shape[0] > 1 else q[0])
        ahead = self._start + float(t) - time.perf_counter()
        if ahead > 0:
            time.sleep(ahead)

    def finish(self, trajectory: Any) -> None:
        """Keep the viewer until Enter on a terminal, then stop its server."""
        try:
            if trajectory is not None and sys.stdin.isatty():
                input("run done; press Enter to stop the viewer ")
        except (KeyboardInterrupt, EOFError):
            pass
        finally:
            self.viewer.close()
