"""Headless Chromium: a screenshot of a page taken once the page says it is ready, not after a fixed budget.

Chromium's own ``--screenshot`` shoots after a virtual-time budget, which a
large export (tens of MB of inlined meshes, decoded by the page's scripts)
can outlast or stall: the page is shot half-built, or the command hangs. Here
Chromium is driven through the DevTools protocol over a pipe
(``--remote-debugging-pipe``: JSON messages ending in a NUL byte, on file
descriptors 3 and 4; no port is opened). The page is polled until
``window.mobmanReady === true`` (the viewer's exports set it once every
command is decoded and two frames are drawn), then shot with
``Page.captureScreenshot``. A page that defines no ``mobmanReady`` is shot
once its load event has fired and ``settle`` seconds have passed.

Software WebGL (SwiftShader), a fresh profile, no network services.
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

from .exceptions import DependencyError

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

#: the page's readiness, read with Runtime.evaluate: true, false (not yet), or "none" (the page does not say)
READY = "typeof window.mobmanReady === 'undefined' ? (document.readyState === 'complete' ? 'none' : false) : window.mobmanReady"


def find_chromium() -> str | None:
    """Path of a Chromium/Chrome binary, or None."""
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


class _Pipe:
    """The DevTools protocol over Chromium's pipe: numbered requests, answers matched by id."""

    def __init__(self, to_chromium: int, from_chromium: int, deadline: float, what: str) -> None:
        self.out, self.inp, self.deadline, self.what = to_chromium, from_chromium, deadline, what
        self.buffer = b""
        self.next_id = 0

    def call(self, method: str, params: dict[str, Any] | None = None, session: str | None = None) -> dict[str, Any]:
        self.next_id += 1
        message: dict[str, Any] = {"id": self.next_id, "method": method, "params": params or {}}
        if session is not None:
            message["sessionId"] = session
        os.write(self.out, json.dumps(message).encode() + b"\0")
        while True:
            answer = self._read()
            if answer.get("id") == self.next_id:
                if "error" in answer:
                    raise DependencyError(f"Chromium refused {method} for {self.what}: {answer['error'].get('message')}")
                return answer.get("result", {})

    def _read(self) -> dict[str, Any]:
        import select

        while b"\0" not in self.buffer:
            left = self.deadline - time.monotonic()
            if left <= 0 or not select.select([self.inp], [], [], left)[0]:
                raise TimeoutError
            chunk = os.read(self.inp, 1 << 20)
            if not chunk:
                raise DependencyError(f"Chromium closed its pipe while rendering {self.what}")
            self.buffer += chunk
        text, _, self.buffer = self.buffer.partition(b"\0")
        return json.loads(text)


def screenshot(url: str, png: str | Path, size: tuple[int, int], timeout: float, settle: float = 2.0, what: str = "") -> Path:
    """Load ``url`` in headless Chromium, wait until the page is ready, and write its screenshot to ``png``.

    See :func:`render` (which also reads a value off the page).
    """
    return render(url, png, size, timeout, settle, what)[0]


def render(
    url: str, png: str | Path, size: tuple[int, int], timeout: float, settle: float = 2.0, what: str = "", report: str | None = None
) -> tuple[Path, Any]:  # fmt: skip
    """Load ``url`` in headless Chromium, wait until the page is ready, write its screenshot to ``png``.

    Returns the PNG's path and the value of the JavaScript expression ``report``, evaluated once the
    page is ready (None without one): e.g. the export's ``window.mobmanFailed``.

    Args:
        url: the page (a ``file://`` URI, with a ``#fragment`` if wanted).
        png: the PNG to write.
        size: the viewport (width, height) [px].
        timeout: the most time the whole screenshot may take [s].
        settle: for a page without ``mobmanReady``, the wait after its load event [s].
        what: the page's name in messages (default the URL).
        report: a JavaScript expression whose value (JSON-able) is returned, read after the screenshot.

    Raises:
        DependencyError: no Chromium, or it failed, or the page was not ready within ``timeout``.
    """
    binary = find_chromium()
    if binary is None:
        raise DependencyError("screenshots need Chromium: apt-get install chromium")
    what = what or url
    png = Path(png)
    to_r, to_w = os.pipe()  # we write, Chromium reads (its fd 3)
    from_r, from_w = os.pipe()  # Chromium writes (its fd 4), we read
    # Chromium's ends, moved above the low numbers so that putting them at 3 and 4 in the child clobbers neither
    high_r, high_w = fcntl.fcntl(to_r, fcntl.F_DUPFD, 100), fcntl.fcntl(from_w, fcntl.F_DUPFD, 100)
    for fd in (to_r, from_w):
        os.close(fd)

    def child_fds() -> None:  # runs in the child before exec; the fds other than 3 and 4 are closed after it
        os.dup2(high_r, 3)
        os.dup2(high_w, 4)

    deadline = time.monotonic() + timeout
    with tempfile.TemporaryDirectory(prefix="mobman_chromium_") as profile:
        cmd = [
            binary, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
            "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--hide-scrollbars", f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}", "--remote-debugging-pipe",
            "about:blank",
        ]  # fmt: skip
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                preexec_fn=child_fds, pass_fds=(3, 4))  # fmt: skip
        os.close(high_r)
        os.close(high_w)
        pipe = _Pipe(to_w, from_r, deadline, what)
        try:
            target = pipe.call("Target.createTarget", {"url": "about:blank"})["targetId"]
            session = pipe.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
            pipe.call("Emulation.setDeviceMetricsOverride", {"width": size[0], "height": size[1], "deviceScaleFactor": 1, "mobile": False}, session)
            pipe.call("Page.navigate", {"url": url}, session)
            loaded_at = None
            while True:
                state = pipe.call("Runtime.evaluate", {"expression": READY, "returnByValue": True}, session)["result"].get("value")
                if state is True:
                    break
                if state == "none":
                    loaded_at = time.monotonic() if loaded_at is None else loaded_at
                    if time.monotonic() - loaded_at >= settle:
                        break
                if time.monotonic() > deadline:
                    raise TimeoutError
                time.sleep(0.1)
            data = pipe.call("Page.captureScreenshot", {"format": "png"}, session)["data"]
            png.write_bytes(base64.b64decode(data))
            value = None
            if report is not None:
                value = pipe.call("Runtime.evaluate", {"expression": report, "returnByValue": True}, session)["result"].get("value")
            try:
                pipe.call("Browser.close")
            except (DependencyError, TimeoutError):
                pass
        except TimeoutError:
            raise DependencyError(f"Chromium ({binary}): {what} was not ready within {timeout:g} s") from None
        finally:
            os.close(to_w)
            os.close(from_r)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
    return png, value


__all__ = ["CHROMIUM_NAMES", "find_chromium", "render", "screenshot"]
