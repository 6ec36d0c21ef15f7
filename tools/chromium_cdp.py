"""A small client of headless Chromium's DevTools protocol over --remote-debugging-pipe.

Standard library only: Chromium reads commands from file descriptor 3 and writes answers and
events to descriptor 4, one JSON message per NUL-terminated chunk. Used by the browser test of
`interplay view` (tests/tools/test_view_browser.py) and by tools/view_load_time.py.

    with Chromium() as browser:
        page = browser.new_page()
        page.open("file:///tmp/replay.html", ready="document.body.dataset.ready === '1'")
        print(page.evaluate("document.title"))
"""

import base64
import json
import os
import select
import shutil
import subprocess
import tempfile
import time


class CdpError(RuntimeError):
    """A protocol error, a timeout, or Chromium gone."""


def find_chromium():
    """The Chromium executable: $INTERPLAY_CHROMIUM, else chromium (Debian's package) on PATH."""
    for name in (os.environ.get("INTERPLAY_CHROMIUM"), "chromium", "chromium-browser", "google-chrome"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


class Chromium:
    """One headless Chromium process with a fresh profile, closed on exit."""

    def __init__(self, executable=None, width=1400, height=900, timeout_s=30.0):
        self.timeout_s = timeout_s
        executable = executable or find_chromium()
        if not executable:
            raise CdpError("chromium not found (apt-get install chromium, or set INTERPLAY_CHROMIUM)")
        self._profile = tempfile.mkdtemp(prefix="interplay-chromium-")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def wire_pipes():  # in the child: the protocol's descriptors 3 and 4
            r, w = os.dup(to_browser_r), os.dup(from_browser_w)
            os.dup2(r, 3)
            os.dup2(w, 4)
            os.set_inheritable(3, True)
            os.set_inheritable(4, True)

        flags = [
            "--headless", "--disable-gpu", "--remote-debugging-pipe", "--user-data-dir=" + self._profile,
            # Offline: no background connections (a closed network refuses them), no updates.
            "--no-first-run", "--no-default-browser-check", "--disable-background-networking",
            "--disable-component-update", "--disable-sync", "--disable-quic", "--disable-extensions",
            "--disable-default-apps", "--mute-audio", "--hide-scrollbars", "--force-device-scale-factor=1",
            "--window-size=%d,%d" % (width, height),
            # Chromium's sandbox refuses to run as root and needs user namespaces that containers
            # may not grant; the pages opened here are the project's own files.
            "--no-sandbox",
        ]
        self._log = tempfile.TemporaryFile()
        self._proc = subprocess.Popen([executable] + flags + ["about:blank"], preexec_fn=wire_pipes, pass_fds=(3, 4),
                                      stdin=subprocess.DEVNULL, stdout=self._log, stderr=self._log)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buffer = b""
        self._next_id = 0
        self.events = []  # every event received, as (session id, method, params)
        self.call("Browser.getVersion")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        if self._proc.poll() is None:
            try:
                self._send({"id": 0, "method": "Browser.close"})
                self._proc.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired, CdpError):
                self._proc.kill()
                self._proc.wait()
        for fd in (self._to_browser, self._from_browser):
            try:
                os.close(fd)
            except OSError:
                pass
        shutil.rmtree(self._profile, ignore_errors=True)

    def browser_log(self):
        self._log.seek(0)
        return self._log.read().decode("utf-8", "replace")

    def _send(self, message):
        try:
            os.write(self._to_browser, json.dumps(message).encode() + b"\0")
        except OSError as e:
            raise CdpError("chromium is gone (%s); its log:\n%s" % (e, self.browser_log())) from e

    def _receive(self, deadline):
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise CdpError("no answer from chromium within %.0f s" % self.timeout_s)
            ready, _, _ = select.select([self._from_browser], [], [], left)
            if not ready:
                continue
            chunk = os.read(self._from_browser, 1 << 20)
            if not chunk:
                raise CdpError("chromium closed the protocol pipe; its log:\n" + self.browser_log())
            self._buffer += chunk
        message, _, self._buffer = self._buffer.partition(b"\0")
        return json.loads(message)

    def call(self, method, params=None, session=None, timeout_s=None):
        """Sends one command and returns its result; events that arrive meanwhile are kept."""
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        self._send(message)
        deadline = time.monotonic() + (timeout_s or self.timeout_s)
        while True:
            m = self._receive(deadline)
            if "id" in m and m["id"] == self._next_id:
                if "error" in m:
                    raise CdpError("%s: %s" % (method, m["error"].get("message", m["error"])))
                return m.get("result", {})
            if "method" in m:
                self.events.append((m.get("sessionId"), m["method"], m.get("params", {})))

    def pump(self, seconds):
        """Receives events for this long."""
        deadline = time.monotonic() + seconds
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return
            ready, _, _ = select.select([self._from_browser], [], [], left)
            if ready:
                chunk = os.read(self._from_browser, 1 << 20)
                if not chunk:
                    raise CdpError("chromium closed the protocol pipe")
                self._buffer += chunk
                while b"\0" in self._buffer:
                    message, _, self._buffer = self._buffer.partition(b"\0")
                    m = json.loads(message)
                    if "method" in m:
                        self.events.append((m.get("sessionId"), m["method"], m.get("params", {})))

    def new_page(self):
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        page = Page(self, session)
        for domain in ("Page", "Runtime", "Log", "Network"):
            page.call(domain + ".enable")
        return page


class Page:
    """One tab, driven through its session."""

    def __init__(self, browser, session):
        self.browser = browser
        self.session = session

    def call(self, method, params=None, timeout_s=None):
        return self.browser.call(method, params, self.session, timeout_s)

    def events(self, method=None):
        return [p for s, m, p in self.browser.events if s == self.session and (method is None or m == method)]

    def evaluate(self, expression, timeout_s=None):
        """The value of a JavaScript expression (promises are awaited); page exceptions raise."""
        r = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True, "awaitPromise": True},
                      timeout_s)
        if "exceptionDetails" in r:
            d = r["exceptionDetails"]
            raise CdpError("page error: %s" % d.get("exception", {}).get("description", d.get("text")))
        return r["result"].get("value")

    def wait_for(self, expression, timeout_s=None):
        """Waits until the expression is truthy."""
        deadline = time.monotonic() + (timeout_s or self.browser.timeout_s)
        while True:
            if self.evaluate(expression):
                return
            if time.monotonic() > deadline:
                raise CdpError("timed out waiting for: " + expression)
            self.browser.pump(0.02)

    def open(self, url, ready, timeout_s=None):
        """Navigates and waits until `ready` holds; returns the seconds that took."""
        t0 = time.monotonic()
        r = self.call("Page.navigate", {"url": url}, timeout_s)
        if r.get("errorText"):
            raise CdpError("cannot open %s: %s" % (url, r["errorText"]))
        self.wait_for(ready, timeout_s)
        return time.monotonic() - t0

    def key(self, key, code=None, key_code=None):
        """Presses and releases one key (e.g. "ArrowRight", " ")."""
        codes = {"ArrowRight": ("ArrowRight", 39), "ArrowLeft": ("ArrowLeft", 37), " ": ("Space", 32)}
        code, key_code = codes.get(key, (code or key, key_code or 0))
        base = {"key": key, "code": code, "windowsVirtualKeyCode": key_code, "nativeVirtualKeyCode": key_code}
        self.call("Input.dispatchKeyEvent", dict(base, type="keyDown", text=key if key == " " else ""))
        self.call("Input.dispatchKeyEvent", dict(base, type="keyUp"))

    def click(self, x, y):
        """A left click at a point of the viewport (CSS pixels)."""
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            self.call("Input.dispatchMouseEvent",
                      {"type": kind, "x": x, "y": y, "button": "left" if kind != "mouseMoved" else "none",
                       "buttons": 1 if kind == "mousePressed" else 0, "clickCount": 1})

    def wheel(self, x, y, delta_y):
        self.call("Input.dispatchMouseEvent", {"type": "mouseWheel", "x": x, "y": y, "deltaX": 0, "deltaY": delta_y})

    def screenshot(self, path):
        data = self.call("Page.captureScreenshot", {"format": "png"})["data"]
        png = base64.b64decode(data)
        with open(path, "wb") as f:
            f.write(png)
        return png
