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


def headless(page: Path, folder: Path, *what: str, budget_ms: int = 4000) -> str:
    """Open ``page`` in headless chromium for ``budget_ms`` of virtual time and do ``what``
    (``--screenshot=FILE``, ``--dump-dom``); its stdout (the DOM with ``--dump-dom``).

    Args:
        page: the HTML file. folder: where chromium keeps its profile.
    """
    import subprocess

    exe = chromium()
    assert exe, "CI must install Debian's chromium (.ci/run does)"
    cmd = [
        exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        f"--user-data-dir={folder / 'profile'}", "--window-size=900,650",
        f"--virtual-time-budget={budget_ms}", *what, page.resolve().as_uri(),
    ]  # fmt: skip
    return subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=180).stdout
