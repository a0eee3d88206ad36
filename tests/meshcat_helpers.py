"""Helpers of the meshcat tests (tests/test_viewer*.py): a recorded page's commands."""

from __future__ import annotations

import base64
import re
from pathlib import Path


def recorded_commands(html: str) -> list[dict]:
    """The meshcat commands a recorded page replays (its base64 blobs), decoded."""
    import umsgpack

    blobs = re.findall(r'^"([A-Za-z0-9+/=]+)",?$', html, re.M)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def animation_track(commands: list[dict], path: str, name: str) -> list:
    """The values of one animated property (``.position``, ...) of ``path``, frame by frame."""
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    (clip,) = [a["clip"] for a in anim["animations"] if a["path"] == path]
    (track,) = [t for t in clip["tracks"] if t["name"] == name]
    return [k["value"] for k in track["keys"]]


def chromium() -> str | None:
    """Debian's chromium (installed by .ci/run), if it is here."""
    import shutil

    return shutil.which("chromium") or shutil.which("chromium-browser")


def headless(page: Path | str, folder: Path, *what: str, budget_ms: int = 4000) -> str:
    """Open ``page`` in headless chromium for ``budget_ms`` of virtual time and do ``what``
    (``--screenshot=FILE``, ``--dump-dom``); its stdout (the DOM with ``--dump-dom``).

    Args:
        page: the HTML file, or a URL (``http://...``: a live server's page).
        folder: where chromium keeps its profile.
    """
    import subprocess

    exe = chromium()
    assert exe, "CI must install Debian's chromium (.ci/run does)"
    # headless chromium now and then hangs for good (about one call in five on the 2-core
    # machine: seconds normally, > 180 s hung); a hung call is killed and run again, fresh profile
    attempts = 4
    for attempt in range(attempts):
        cmd = [
            exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            f"--user-data-dir={folder / f'profile{attempt}'}", "--window-size=900,650",
            f"--virtual-time-budget={budget_ms}", *what, _address(page),
        ]  # fmt: skip
        try:
            return subprocess.run(cmd, check=True, capture_output=True, text=True,
                                  timeout=75).stdout  # fmt: skip
        except subprocess.TimeoutExpired:
            if attempt == attempts - 1:
                raise
    raise AssertionError("unreachable")


def _address(page: Path | str) -> str:
    """A URL as given, a file as its ``file://`` URI."""
    if isinstance(page, str) and page.startswith(("http://", "https://")):
        return page
    return Path(page).resolve().as_uri()


def live_scene_names(url: str, folder: Path, wanted: set[str], timeout: float = 90.0) -> set[str]:
    """The names in the scene tree of a live meshcat page, opened in headless chromium and
    read through the DevTools protocol until they include ``wanted`` or ``timeout`` [s] (a
    hang guard) runs out. A live page receives its objects over a websocket after it loads,
    so a one-shot ``--dump-dom`` sees only part of them.

    Args:
        url: the page. folder: where chromium keeps its profile (and its DevTools port file).
    """
    import asyncio
    import json
    import subprocess
    import time

    from tornado.websocket import websocket_connect

    exe = chromium()
    assert exe, "CI must install Debian's chromium (.ci/run does)"
    profile = folder / "live-profile"
    proc = subprocess.Popen([
        exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        f"--user-data-dir={profile}", "--window-size=900,650", "--remote-debugging-port=0", url,
    ], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    deadline = time.monotonic() + timeout
    try:
        port_file = profile / "DevToolsActivePort"
        while not port_file.is_file() or len(port_file.read_text().split()) < 2:
            assert time.monotonic() < deadline and proc.poll() is None, "no DevTools port"
            time.sleep(0.1)
        port, path = port_file.read_text().split()[:2]

        async def read() -> set[str]:
            conn = await websocket_connect(f"ws://127.0.0.1:{port}{path}")
            counter = 0

            async def call(method: str, params: dict, session: str | None = None) -> dict:
                nonlocal counter
                counter += 1
                msg = {"id": counter, "method": method, "params": params}
                if session is not None:
                    msg["sessionId"] = session
                await conn.write_message(json.dumps(msg))
                while True:
                    answer = json.loads(await conn.read_message())
                    if answer.get("id") == counter:
                        return answer.get("result", {})

            pages = []
            while not pages and time.monotonic() < deadline:
                infos = (await call("Target.getTargets", {}))["targetInfos"]
                pages = [t for t in infos if t["type"] == "page" and t["url"].startswith(url)]
                await asyncio.sleep(0.1)
            assert pages, "chromium opened no page at " + url
            target = {"targetId": pages[0]["targetId"], "flatten": True}
            session = (await call("Target.attachToTarget", target))["sessionId"]
            script = "Array.from(document.querySelectorAll('li.title')).map(e => e.textContent)"
            names: set[str] = set()
            while time.monotonic() < deadline:
                query = {"expression": script, "returnByValue": True}
                found = await call("Runtime.evaluate", query, session)
                names = set(found.get("result", {}).get("value") or [])
                if wanted <= names:
                    break
                await asyncio.sleep(0.25)
            conn.close()
            return names

        return asyncio.run(read())
    finally:
        proc.kill()
        proc.wait()
