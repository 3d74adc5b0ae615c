"""Lifecycle of a local meshcat server: start it, talk to it with a timeout, shut it down.

``meshcat.Visualizer()`` starts a zmq server process (~0.3 s, bound to 127.0.0.1). Every
server started here is shut down by :func:`shutdown` (the context :func:`meshcat_server`
does so also on errors), so no process is left behind; nobody reads its pipes, so they are
drained in the background and the server never blocks on them.
"""

from __future__ import annotations

import contextlib
import io
import subprocess
import threading
import warnings
from collections.abc import Iterator
from typing import Any

from impactpb.errors import ImpactPBError

__all__ = ["call", "import_meshcat", "meshcat_server", "shutdown", "start_visualizer"]


def import_meshcat() -> Any:
    """The ``meshcat`` package with its animation and server modules loaded.

    Raises:
        ImportError: If meshcat is not installed.
    """
    try:
        with warnings.catch_warnings():  # meshcat 0.3.2 imports a deprecated pyzmq module
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
            import meshcat.animation  # noqa: F401
            import meshcat.servers.zmqserver  # noqa: F401
    except ImportError as err:  # pragma: no cover - meshcat is a hard dependency
        raise ImportError(
            "impactpb.viz.meshcat needs meshcat: pip install 'meshcat==0.3.2'"
        ) from err
    return meshcat


def start_visualizer(timeout: float) -> Any:
    """A ``meshcat.Visualizer`` on a fresh local server process.

    Args:
        timeout: Longest wait for an answer of the server [s].

    Raises:
        ImpactPBError: If the server cannot be started.
    """
    meshcat = import_meshcat()
    import zmq

    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL
        try:
            vis = meshcat.Visualizer()
        except Exception as err:
            raise ImpactPBError(f"could not start the meshcat server: {err}") from err
    proc = getattr(vis.window, "server_proc", None)
    if proc is not None:  # nobody reads the server's pipes: drain them so it never blocks
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                threading.Thread(target=_drain, args=(stream,), daemon=True).start()
    vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
    return vis


def _drain(stream: Any) -> None:
    """Read a pipe of the server until it closes."""
    with contextlib.suppress(Exception):
        for _ in iter(stream.readline, b""):
            pass


def shutdown(vis: Any) -> None:
    """Close the zmq socket and stop the server process started for ``vis``."""
    window = vis.window
    sock = getattr(window, "zmq_socket", None)
    if sock is not None:
        sock.close(linger=0)
    proc = getattr(window, "server_proc", None)
    if proc is not None and proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5.0)


@contextlib.contextmanager
def meshcat_server(timeout: float = 60.0) -> Iterator[Any]:
    """A ``meshcat.Visualizer`` on a fresh local server, shut down on exit.

    Args:
        timeout: Longest wait for an answer of the server [s].
    """
    vis = start_visualizer(timeout)
    try:
        yield vis
    finally:
        shutdown(vis)


def call(fn: Any, *args: Any, **kwargs: Any) -> Any:
    """Run a meshcat call, turning a server that stopped answering into an ImpactPBError."""
    import zmq

    try:
        return fn(*args, **kwargs)
    except zmq.Again as err:
        raise ImpactPBError("the meshcat server did not answer in time") from err
