"""A meshcat scene recorded into one self-contained HTML page, and the scene's small helpers.

A recording needs no meshcat server: :class:`RecordingWindow` stands in for the server's
connection and keeps each drawing command packed as meshcat's server packs it, and
:func:`page_html` puts them, with meshcat's JavaScript, into one HTML file that plays offline
with meshcat's animation controls. The helpers place the camera (:func:`set_view`), move the
scene's root so that the view follows the robot (:func:`follow`) and draw the floor's grid
(:func:`grid_points`).
"""

from __future__ import annotations

import base64
from pathlib import Path

import numpy as np

GRID_COLOR = 0x9A9A9A
#: floor grid spacing [m]
GRID_STEP = 0.5
#: the scene's root: everything drawn is under it (meshcat's visualizer path)
ROOT = "/meshcat"


class RecordingWindow:
    """Stands in for meshcat's server connection: keeps each command's packed bytes."""

    def __init__(self):
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        """Keep ``command`` (a meshcat command object), packed."""
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower()))


def translation(x: float, y: float, z: float) -> np.ndarray:
    """The 4 x 4 transform of a translation by (x, y, z) [m]."""
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def follow(x: float, y: float, z: float) -> np.ndarray:
    """The transform of the scene's root (:data:`ROOT`) that brings the world point (x, y, z)
    [m] to the origin, where meshcat's camera looks: the view follows that point."""
    return translation(-x, -y, -z)


def set_view(vis, camera: list[float]) -> None:
    """Place meshcat's camera at ``camera`` (its y-up frame, [m]) looking at the origin, and
    hide meshcat's grid and axes (they would stay at the robot: the scene moves under them)."""
    vis["/Cameras/default/rotated/<object>"].set_property("position", camera)
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)


def grid_points(lo: np.ndarray, hi: np.ndarray, step: float = GRID_STEP, z: float = 0.0):
    """3 x 2k end points (float32) of the grid lines covering [lo, hi] (x, y) [m] at height
    ``z`` [m], ``step`` [m] apart."""
    lo, hi = np.floor(lo / step) * step, np.ceil(hi / step) * step
    pts = []
    for x in np.arange(lo[0], hi[0] + step / 2, step):
        pts += [(x, lo[1], z), (x, hi[1], z)]
    for y in np.arange(lo[1], hi[1] + step / 2, step):
        pts += [(lo[0], y, z), (hi[0], y, z)]
    return np.array(pts, dtype=np.float32).T


def frame_rows(cols: dict, fps: float):
    """The rows of a log's columns (name -> value dicts) one ``1 / fps`` [s] of simulated time
    apart (every row when the log is sparser)."""
    t = np.asarray(cols["t"])
    step = max(1, round(1.0 / (fps * (t[1] - t[0])))) if len(t) > 1 else 1
    names = list(cols)
    for k in range(0, len(t), step):
        yield {n: float(cols[n][k]) for n in names}


def page_html(commands: list[bytes]) -> str:
    """meshcat's static page: its JavaScript inlined and the drawing commands replayed."""
    from meshcat.servers.zmqserver import VIEWER_ROOT

    js = (Path(VIEWER_ROOT) / "main.min.js").read_text()
    # replayed in order (a fetch() per command, as meshcat's server writes it, may resolve
    # out of order, and a transform must not arrive before its object)
    calls = _sequential(commands)
    return (
        "<!DOCTYPE html>\n<html><head><meta charset=utf-8><title>twmm-wbc run</title>"
        "<style>body{margin:0}#meshcat-pane{width:100vw;height:100vh;overflow:hidden}"
        '</style></head><body><div id="meshcat-pane"></div>\n<script>'
        + js
        + "</script>\n<script>\nvar viewer = new MeshCat.Viewer("
        'document.getElementById("meshcat-pane"));\n' + calls + "</script></body></html>\n"
    )


def _sequential(commands: list[bytes]) -> str:
    """Decode base64 commands in order, synchronously (no fetch races)."""
    blobs = ",\n".join('"' + base64.b64encode(c).decode("ascii") + '"' for c in commands)
    return (
        "var twmmCommands = [\n" + blobs + "\n];\n"
        "for (const s of twmmCommands) {\n"
        "  const bin = atob(s); const a = new Uint8Array(bin.length);\n"
        "  for (let i = 0; i < bin.length; i++) a[i] = bin.charCodeAt(i);\n"
        "  viewer.handle_command_bytearray(a);\n}\n"
    )
