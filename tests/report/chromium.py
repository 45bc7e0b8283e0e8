"""A minimal headless-Chromium driver over the DevTools protocol on ``--remote-debugging-pipe``
(fd 3: commands to the browser, fd 4: replies and events; NUL-terminated JSON). No selenium or
playwright: only Debian's ``chromium`` package and the standard library.

``load_page(path)`` opens a ``file://`` page at a given width, waits until it has loaded and
the plotly figures have drawn, and returns the console errors / uncaught exceptions, what each
figure drew, and a full-page PNG screenshot.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path


def chromium_path() -> str | None:
    """The Chromium binary, if one is installed."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


#: JavaScript evaluated in the page: per plotly figure, how much it drew.
_FIGURE_PROBE = """
(() => Array.from(document.querySelectorAll('.js-plotly-plot')).map(el => ({
  id: el.id,
  width: el.getBoundingClientRect().width,
  height: el.getBoundingClientRect().height,
  traces: el.querySelectorAll('.scatterlayer .trace, .heatmaplayer .hm, g.trace').length,
  paths: Array.from(el.querySelectorAll('.scatterlayer path.js-line'))
               .filter(p => (p.getAttribute('d') || '').length > 20).length,
  images: el.querySelectorAll('.heatmaplayer image, .hm image').length,
  data: (el.data || []).length,
})))()
"""


@dataclass
class PageResult:
    """What a page did in the browser."""

    errors: list[str] = field(default_factory=list)
    figures: list[dict] = field(default_factory=list)
    values: dict = field(default_factory=dict)
    png: bytes = b""
    title: str = ""


class _Pipe:
    def __init__(self, proc: subprocess.Popen, to_browser: int, from_browser: int) -> None:
        self.proc, self.w, self.r = proc, to_browser, from_browser
        self.buf = b""
        self.next_id = 0
        self.events: list[dict] = []

    def send(self, method: str, params: dict | None = None, session: str | None = None,
             timeout: float = 60.0) -> dict:
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self.w, json.dumps(msg).encode() + b"\0")
        want = self.next_id
        deadline = time.monotonic() + timeout
        while True:
            reply = self._read(deadline)
            if reply.get("id") == want:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def _read(self, deadline: float) -> dict:
        import select

        while b"\0" not in self.buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no reply from chromium")
            ready, _, _ = select.select([self.r], [], [], left)
            if ready:
                chunk = os.read(self.r, 1 << 20)
                if not chunk:
                    raise RuntimeError("chromium closed the pipe")
                self.buf += chunk
        raw, _, self.buf = self.buf.partition(b"\0")
        return json.loads(raw)

    def wait_event(self, method: str, timeout: float = 60.0) -> dict:
        deadline = time.monotonic() + timeout
        for i, ev in enumerate(self.events):
            if ev.get("method") == method:
                return self.events.pop(i)
        while True:
            ev = self._read(deadline)
            if ev.get("method") == method:
                return ev
            self.events.append(ev)


def load_page(path: Path, width: int = 1400, height: int = 900, settle: float = 1.0,
              timeout: float = 90.0, probes: dict[str, str] | None = None,
              max_height: int = 16000) -> PageResult:
    """Open ``path`` in headless Chromium and report errors, figures and a screenshot.

    ``probes``: name → JavaScript expression, evaluated after loading into ``values``.
    ``max_height``: the screenshot is cut there [px].
    """
    binary = chromium_path()
    if binary is None:
        raise RuntimeError("chromium is not installed")
    profile = tempfile.mkdtemp(prefix="dctval-chromium-")
    to_r, to_w = os.pipe()        # commands: we write to_w, chromium reads fd 3
    from_r, from_w = os.pipe()    # replies: chromium writes fd 4, we read from_r

    def child_fds() -> None:       # fds 3 and 4 of the child, whatever numbers ours have
        import fcntl

        a = fcntl.fcntl(to_r, fcntl.F_DUPFD, 10)
        b = fcntl.fcntl(from_w, fcntl.F_DUPFD, 10)
        os.dup2(a, 3)
        os.dup2(b, 4)

    args = [binary, "--headless", "--remote-debugging-pipe", "--no-sandbox", "--disable-gpu",
            "--no-first-run", "--no-default-browser-check", "--disable-extensions",
            "--disable-background-networking", "--disable-dev-shm-usage",
            "--allow-file-access-from-files", f"--user-data-dir={profile}",
            f"--window-size={width},{height}", "about:blank"]
    proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, preexec_fn=child_fds, close_fds=False)
    os.close(to_r)
    os.close(from_w)
    pipe = _Pipe(proc, to_w, from_r)
    out = PageResult()
    try:
        target = pipe.send("Target.createTarget", {"url": "about:blank"}, timeout=timeout)
        session = pipe.send("Target.attachToTarget", {"targetId": target["targetId"],
                                                      "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log"):
            pipe.send(f"{domain}.enable", session=session)
        pipe.send("Emulation.setDeviceMetricsOverride",
                  {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
                  session=session)
        pipe.send("Page.navigate", {"url": Path(path).resolve().as_uri()}, session=session)
        pipe.wait_event("Page.loadEventFired", timeout=timeout)
        time.sleep(settle)
        # poll until the figures stop changing (a slow machine draws heat maps later)
        deadline, previous = time.monotonic() + 30.0, None
        while True:
            res = pipe.send("Runtime.evaluate", {"expression": _FIGURE_PROBE,
                                                 "returnByValue": True}, session=session)
            out.figures = res.get("result", {}).get("value") or []
            if out.figures == previous or time.monotonic() > deadline:
                break
            previous = out.figures
            time.sleep(0.5)
        out.title = pipe.send("Runtime.evaluate", {"expression": "document.title",
                                                   "returnByValue": True},
                              session=session)["result"].get("value", "")
        for name, expression in (probes or {}).items():
            got = pipe.send("Runtime.evaluate", {"expression": expression,
                                                 "returnByValue": True}, session=session)
            out.values[name] = got.get("result", {}).get("value")
        metrics = pipe.send("Page.getLayoutMetrics", session=session)
        full_h = int(metrics.get("cssContentSize", metrics.get("contentSize"))["height"])
        shot = pipe.send("Page.captureScreenshot",
                         {"format": "png", "captureBeyondViewport": True,
                          "clip": {"x": 0, "y": 0, "width": width,
                                   "height": min(full_h, max_height), "scale": 1}},
                         session=session, timeout=timeout)
        out.png = base64.b64decode(shot["data"])
        for ev in pipe.events:
            method, p = ev.get("method"), ev.get("params", {})
            if method == "Runtime.exceptionThrown":
                d = p.get("exceptionDetails", {})
                out.errors.append(d.get("exception", {}).get("description") or d.get("text"))
            elif method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.errors.append(" ".join(str(a.get("value", a.get("description", "")))
                                           for a in p.get("args", [])))
            elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                out.errors.append(p["entry"].get("text", ""))
    finally:
        try:
            pipe.send("Browser.close", timeout=10)
        except Exception:  # noqa: BLE001 - closing a browser that already went away
            pass
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        os.close(to_w)
        os.close(from_r)
        shutil.rmtree(profile, ignore_errors=True)
    return out


def png_is_blank(png: bytes, tolerance: int = 8) -> bool:
    """Whether a PNG is one flat colour (every pixel within ``tolerance`` of the first)."""
    import io

    import matplotlib.image as mpimg
    import numpy as np

    img = mpimg.imread(io.BytesIO(png), format="png")
    arr = (np.asarray(img)[..., :3] * 255).astype(int)
    return bool(np.all(np.abs(arr - arr[0, 0]) <= tolerance))
