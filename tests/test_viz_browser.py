"""Opens the offline ``scene.html`` of the paper arm in headless Chromium.

The browser is driven through the DevTools protocol over ``--remote-debugging-pipe``
(stdlib only: JSON messages separated by NUL bytes on file descriptors 3 and 4), which gives
JavaScript exceptions and console errors, every network request, JavaScript evaluation
and screenshots. WebGL runs on SwiftShader (software), so no GPU is needed.

The test checks that the page loads every object and its animation with no JavaScript
error, makes no request other than ``file:``/``data:``/``blob:``, has a WebGL canvas, that
the screenshot shows the robot (its blue and orange links, many colours, pixels that differ
from the background) and that the animation plays (a later screenshot differs).

Set ``IMPACTPB_SAVE_SCREENSHOT=1`` to copy the screenshot to ``docs/images/scene_paper.png``.
"""

from __future__ import annotations

import base64
import contextlib
import fcntl
import json
import os
import select
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path
from types import TracebackType
from typing import Any

import matplotlib.image as mpimg
import numpy as np
import pytest

from impactpb.surfaces import Plane
from impactpb.viz.meshcat import write_scene_html

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[1]
WIDTH, HEIGHT = 800, 600
WALL = Plane(point=(-0.2, 0.0, 0.0), normal=(1.0, 0.0, 0.0))


def _chromium() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.fail(
            "headless Chromium is needed for the browser test and was not found: install it "
            "with `apt-get install chromium` (Debian/Ubuntu, as root) — `make test` does it "
            "via scripts/ensure_chromium.sh"
        )
    return exe


class DevTools:
    """A headless Chromium driven over the DevTools protocol pipe."""

    def __init__(self, exe: str, timeout: float = 30.0) -> None:
        self.timeout = timeout
        self._profile = tempfile.TemporaryDirectory(prefix="impactpb-chromium-")
        cmd_r, self._cmd_w = os.pipe()
        self._out_r, out_w = os.pipe()

        def child_fds() -> None:  # the protocol: commands on fd 3, replies on fd 4
            a = fcntl.fcntl(cmd_r, fcntl.F_DUPFD, 10)
            b = fcntl.fcntl(out_w, fcntl.F_DUPFD, 10)
            os.dup2(a, 3)
            os.dup2(b, 4)

        args = [
            exe, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--disable-extensions", "--mute-audio", f"--user-data-dir={self._profile.name}",
            f"--window-size={WIDTH},{HEIGHT}", "--remote-debugging-pipe", "about:blank",
        ]
        self.proc = subprocess.Popen(
            args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL, preexec_fn=child_fds, pass_fds=(3, 4),
            start_new_session=True,
        )
        os.close(cmd_r)
        os.close(out_w)
        self._buf = b""
        self._id = 0
        self.session: str | None = None
        self.events: list[dict[str, Any]] = []

    def __enter__(self) -> DevTools:
        return self

    def __exit__(self, kind: type[BaseException] | None, err: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def _message(self, deadline: float) -> dict[str, Any]:
        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("chromium did not answer in time")
            if select.select([self._out_r], [], [], left)[0]:
                chunk = os.read(self._out_r, 1 << 20)
                if not chunk:
                    raise RuntimeError("chromium closed the DevTools pipe (crashed?)")
                self._buf += chunk
        raw, self._buf = self._buf.split(b"\0", 1)
        return dict(json.loads(raw))

    def send(self, method: str, params: dict[str, Any] | None = None,
             browser: bool = False) -> dict[str, Any]:
        self._id += 1
        msg: dict[str, Any] = {"id": self._id, "method": method, "params": params or {}}
        if not browser and self.session is not None:
            msg["sessionId"] = self.session
        os.write(self._cmd_w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + self.timeout
        while True:
            reply = self._message(deadline)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return dict(reply.get("result", {}))
            self.events.append(reply)

    def attach(self) -> None:
        targets = self.send("Target.getTargets", browser=True)["targetInfos"]
        page = next(t for t in targets if t["type"] == "page")
        self.session = self.send("Target.attachToTarget",
                                 {"targetId": page["targetId"], "flatten": True},
                                 browser=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.send(f"{domain}.enable")
        self.send("Emulation.setDeviceMetricsOverride",
                  {"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False})

    def evaluate(self, expression: str, await_promise: bool = False) -> Any:
        res = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                             "awaitPromise": await_promise})
        if "exceptionDetails" in res:
            raise RuntimeError(f"{expression[:60]}...: {res['exceptionDetails']}")
        return res["result"].get("value")

    def wait_for(self, expression: str, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while not self.evaluate(expression):
            if time.monotonic() > deadline:
                raise TimeoutError(f"page never satisfied: {expression}")
            time.sleep(0.1)

    def screenshot(self, path: Path) -> np.ndarray:
        data = self.send("Page.captureScreenshot", {"format": "png"})["data"]
        path.write_bytes(base64.b64decode(data))
        return np.asarray(mpimg.imread(path))[..., :3]

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.send("Browser.close", browser=True)
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)  # the group of the browser we started
            self.proc.wait()
        for fd in (self._cmd_w, self._out_r):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._profile.cleanup()

    def problems(self) -> list[str]:
        """JavaScript exceptions, console errors and error log entries seen so far."""
        out = []
        for e in self.events:
            method, params = e.get("method"), e.get("params", {})
            if method == "Runtime.exceptionThrown":
                out.append(json.dumps(params["exceptionDetails"])[:400])
            elif method == "Runtime.consoleAPICalled" and params["type"] in ("error", "assert"):
                out.append(json.dumps(params["args"])[:400])
            elif method == "Log.entryAdded" and params["entry"]["level"] == "error":
                out.append(params["entry"]["text"][:400])
        return out

    def requests(self) -> list[str]:
        return [e["params"]["request"]["url"] for e in self.events
                if e.get("method") == "Network.requestWillBeSent"]


def _synthetic_run(robot: Any) -> tuple[np.ndarray, ...]:
    """Two hammering cycles of the paper arm (tip out from the wall point and back)."""
    q_imp = robot.inverse_kinematics(np.array([-0.2, -0.3, 0.0]), np.array([-2.0, -1.0]))
    q_far = robot.inverse_kinematics(np.array([0.05, -0.32, 0.0]), np.array([-1.5, -1.0]))
    t = np.arange(0.0, 2.0 + 1e-12, 0.005)
    q_d = q_imp + np.sin(np.pi * np.mod(t, 1.0))[:, None] * (q_far - q_imp)
    q = q_d + 0.15 * np.exp(-2 * t)[:, None] * np.stack([np.sin(5 * t), np.cos(4 * t)], 1)
    impact_q = np.array([[np.interp(ti, t, q[:, j]) for j in range(2)] for ti in (1.0, 2.0)])
    return t, q, q_d, impact_q


def _background(img: np.ndarray) -> np.ndarray:
    """Per-row background colour: the median of the 8 leftmost and rightmost pixels."""
    edges = np.concatenate([img[:, :8], img[:, -8:]], axis=1)
    return np.median(edges, axis=1)[:, None, :]


def test_scene_html_renders_in_headless_chromium(paper_robot: Any, tmp_path: Path) -> None:
    exe = _chromium()
    t, q, q_d, impact_q = _synthetic_run(paper_robot)
    page = write_scene_html(tmp_path / "scene.html", paper_robot, WALL, t, q, q_d=q_d,
                            impacts=impact_q, fps=30)
    n_objects = 6 + 1 + 2 + len(impact_q)  # robot geometries, wall, two paths, impacts

    with DevTools(exe) as browser:
        browser.attach()
        browser.send("Page.navigate", {"url": page.resolve().as_uri()})
        browser.wait_for(
            "typeof viewer !== 'undefined' && viewer.animator.duration > 0 && (() => {"
            " let n = 0; viewer.scene_tree.find(['meshcat', 'impactpb']).object.traverse("
            f" o => {{ if (o.isMesh || o.isLine) n++; }}); return n >= {n_objects}; }})()"
        )
        browser.evaluate("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))",
                         await_promise=True)
        first = browser.screenshot(tmp_path / "scene.png")
        info = browser.evaluate(
            "({canvas: !!document.querySelector('canvas'),"
            " webgl: viewer.renderer.getContext() instanceof WebGL2RenderingContext"
            "        || viewer.renderer.getContext() instanceof WebGLRenderingContext,"
            " duration: viewer.animator.duration, actions: viewer.animator.actions.length,"
            " loops: viewer.animator.actions.every(a => a.loop === 2201"  # THREE.LoopRepeat
            "        && a.repetitions === Infinity),"
            " time0: viewer.animator.actions[0].time})"
        )
        time.sleep(0.6)
        info["time1"] = browser.evaluate("viewer.animator.actions[0].time")
        later = browser.screenshot(tmp_path / "scene_later.png")
        problems = browser.problems()
        requests = browser.requests()

    assert problems == [], f"JavaScript errors in scene.html: {problems}"
    offline = [u for u in requests if not u.startswith(("file:", "data:", "blob:"))]
    assert offline == [], f"scene.html requested the network: {offline}"
    assert info["canvas"] and info["webgl"], info
    assert info["duration"] == pytest.approx(t[-1], abs=1.0 / 30)  # the whole run, baked in
    assert info["actions"] == 5  # one clip per moving geometry
    assert info["loops"], "the animation should loop forever"
    assert info["time1"] != info["time0"], "the animation does not play"

    assert first.shape == (HEIGHT, WIDTH, 3)
    colours = np.unique((first * 15).round().reshape(-1, 3), axis=0)
    assert len(colours) >= 30, f"only {len(colours)} distinct colours: blank page?"
    differs = np.abs(first - _background(first)).max(axis=2) > 0.08
    assert differs.mean() > 0.02, f"only {differs.mean():.1%} of the pixels are not background"
    r, g, b = first[..., 0], first[..., 1], first[..., 2]
    blue = (b - r > 0.25) & (b > 0.4)  # link 1, URDF rgba (0.20, 0.45, 0.80)
    orange = (r > 0.6) & (g > 0.25) & (g < 0.75) & (b < 0.35) & (r - b > 0.4)  # link 2
    assert blue.sum() > 300 and orange.sum() > 300, (blue.sum(), orange.sum())
    moved = np.abs(later - first).max(axis=2) > 0.1
    assert moved.sum() > 200, "the robot did not move between two screenshots"

    if os.environ.get("IMPACTPB_SAVE_SCREENSHOT"):
        target = ROOT / "docs" / "images" / "scene_paper.png"
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(tmp_path / "scene.png", target)
