"""A headless Chromium driven over the DevTools protocol, for checking HTML pages as a reader sees them.

The browser is the system's (``chromium``, e.g. Debian's package); nothing is downloaded. It
starts with a fresh profile and no network services, and is spoken to over one WebSocket
(`websocket-client`) with a flattened session per page.
"""

from __future__ import annotations

import base64
import json
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import websocket

#: the system browsers tried, in this order
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "chrome")

#: headless, no sandbox (CI runs as root), no GPU, no network services, a first run without dialogs
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--remote-debugging-port=0",
)

#: what the page reports about itself: images (loaded or not), internal links and whether
#: their target exists, and how wide the content is against the window
PAGE_FACTS = """(() => {
  const images = Array.from(document.images).map(i => ({src: i.getAttribute('src'), complete: i.complete,
      width: i.naturalWidth, shown: i.getBoundingClientRect().width}));
  const links = Array.from(document.querySelectorAll('a[href^="#"]')).map(a => {
      const id = decodeURIComponent(a.getAttribute('href').slice(1));
      return {href: a.getAttribute('href'), found: id.length > 0 && document.getElementById(id) !== null};
  });
  return {images: images, links: links, title: document.title,
          scroll_width: document.documentElement.scrollWidth, window_width: window.innerWidth,
          headings: Array.from(document.querySelectorAll('h2')).map(h => ({id: h.id, text: h.textContent}))};
})()"""


def find_browser() -> str | None:
    """The path of a system Chromium, or None."""
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return None


class Chromium:
    """A headless Chromium process and its DevTools connection; use as a context manager."""

    def __init__(self, executable: str, timeout: float = 30.0):
        self.timeout = timeout
        self._profile = tempfile.TemporaryDirectory(prefix="multiring-chromium-")
        self.process = subprocess.Popen(
            [executable, *FLAGS, f"--user-data-dir={self._profile.name}", "about:blank"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        port_file = Path(self._profile.name) / "DevToolsActivePort"
        deadline = time.monotonic() + timeout
        while not (port_file.exists() and len(port_file.read_text().split()) >= 2):
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise RuntimeError(f"{executable} did not open its DevTools port within {timeout:g} s")
            time.sleep(0.05)
        port, path = port_file.read_text().split()[:2]
        self.ws = websocket.create_connection(f"ws://127.0.0.1:{port}{path}", timeout=timeout, suppress_origin=True)
        self._next_id = 0
        self.events: list[dict] = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        """End the browser (this process only) and remove its profile."""
        if getattr(self, "ws", None) is not None:
            self.ws.close()
            self.ws = None
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._profile.cleanup()

    def send(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        """Call a DevTools method and return its result; events that arrive meanwhile are kept."""
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params or {}}
        if session is not None:
            message["sessionId"] = session
        self.ws.send(json.dumps(message))
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            reply = json.loads(self.ws.recv())
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]
            self.events.append(reply)
        raise TimeoutError(f"{method}: no answer within {self.timeout:g} s")

    def wait_for(self, method: str, session: str) -> dict:
        """Wait for an event of a page (kept in `events` too)."""
        for event in self.events:
            if event.get("method") == method and event.get("sessionId") == session:
                return event
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            event = json.loads(self.ws.recv())
            self.events.append(event)
            if event.get("method") == method and event.get("sessionId") == session:
                return event
        raise TimeoutError(f"no {method} within {self.timeout:g} s")

    def open(self, url: str, width: int, height: int = 900) -> str:
        """Open `url` in a new page `width` CSS pixels wide; returns the page's session, once loaded."""
        target = self.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log"):
            self.send(f"{domain}.enable", session=session)
        self.send(
            "Emulation.setDeviceMetricsOverride",
            {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
            session=session,
        )
        self.send("Page.navigate", {"url": url}, session=session)
        self.wait_for("Page.loadEventFired", session)
        return session

    def evaluate(self, expression: str, session: str):
        """The value of a JavaScript expression on a page."""
        result = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True}, session=session)
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression[:60]}...: {result['exceptionDetails']}")
        return result["result"]["value"]

    def errors(self, session: str) -> list[str]:
        """The page's console errors, uncaught exceptions and failed loads, so far."""
        out = []
        for event in self.events:
            if event.get("sessionId") != session:
                continue
            method, params = event.get("method"), event.get("params", {})
            if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                out.append("console: " + " ".join(str(a.get("value", a.get("description"))) for a in params["args"]))
            elif method == "Runtime.exceptionThrown":
                out.append("exception: " + params["exceptionDetails"].get("text", ""))
            elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
                out.append(f"log: {params['entry'].get('text')} {params['entry'].get('url', '')}".strip())
        return out

    def screenshot(self, session: str, path: Path) -> Path:
        """The whole page as a PNG."""
        data = self.send("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True}, session=session)
        path = Path(path)
        path.write_bytes(base64.b64decode(data["data"]))
        return path


def check_page(browser: Chromium, page: Path, width: int, screenshot: Path | None = None) -> dict:
    """What a reader of `page` at `width` pixels would find broken.

    Returns the page's facts (`PAGE_FACTS`) and ``problems``: images that did not load,
    internal links without a target, console errors, and content wider than the window.
    """
    session = browser.open(Path(page).resolve().as_uri(), width)
    facts = browser.evaluate(PAGE_FACTS, session)
    problems = [f"image {i['src']} did not load" for i in facts["images"] if not (i["complete"] and i["width"] > 0)]
    problems += [f"link {a['href']} has no target" for a in facts["links"] if not a["found"]]
    problems += browser.errors(session)
    if facts["scroll_width"] > facts["window_width"] + 1:
        problems.append(f"the page is {facts['scroll_width']} px wide in a {facts['window_width']} px window")
    if screenshot is not None:
        browser.screenshot(session, screenshot)
    facts["problems"] = problems
    return facts
