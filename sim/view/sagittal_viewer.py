"""meshcat views of a run: recorded into one self-contained HTML file, or streamed live.

The robot is drawn from the URDF's visual geometry (boxes, cylinders, spheres and their
material colours), placed with Pinocchio's forward kinematics, with the wheels turning; the arm
CoG (red) and its command (green) are markers. The view follows the robot (the scene's root
moves so that the axle stays in the camera's centre) over a ground with a 0.5 m grid. A
recording needs no meshcat server: the drawing commands are packed as meshcat's own server
packs them and put, with meshcat's JavaScript, into one HTML file that plays offline with
meshcat's animation controls.
"""

from __future__ import annotations

import base64
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from twmm_wbc.robot.planar import PlanarRobot

from ..hosts import LOCALHOST
from .meshcat_server import ServedView

CoG_COLOR = 0xE02020
CMD_COLOR = 0x20B040
GROUND_COLOR = 0xB8B8B8
GRID_COLOR = 0x9A9A9A
#: floor grid spacing [m]
GRID_STEP = 0.5
#: the scene's root: everything drawn is under it (meshcat's visualizer path)
ROOT = "/meshcat"


@dataclass
class Visual:
    """One URDF visual: its link, shape, size, origin in the link frame and colour."""

    link: str
    shape: str  # box | cylinder | sphere
    size: tuple
    origin: np.ndarray  # 4x4
    color: int


def _rgba_to_int(text: str | None) -> int:
    if not text:
        return 0x888888
    r, g, b = (float(v) for v in text.split()[:3])
    return (int(r * 255) << 16) | (int(g * 255) << 8) | int(b * 255)


def _origin(el) -> np.ndarray:
    T = np.eye(4)
    if el is None:
        return T
    xyz = [float(v) for v in (el.get("xyz") or "0 0 0").split()]
    rpy = [float(v) for v in (el.get("rpy") or "0 0 0").split()]
    T[:3, :3] = pin.rpy.rpyToMatrix(*rpy)
    T[:3, 3] = xyz
    return T


def urdf_visuals(urdf_text: str) -> list[Visual]:
    """The box / cylinder / sphere visuals of a URDF (meshes are skipped)."""
    root = ET.fromstring(urdf_text)
    colors = {m.get("name"): _rgba_to_int(m.find("color").get("rgba"))
              for m in root.findall("material") if m.find("color") is not None}  # fmt: skip
    out = []
    for link in root.findall("link"):
        for vis in link.findall("visual"):
            geom = vis.find("geometry")
            if geom is None:
                continue
            mat = vis.find("material")
            color = 0x888888
            if mat is not None:
                c = mat.find("color")
                color = _rgba_to_int(c.get("rgba")) if c is not None else colors.get(
                    mat.get("name"), color)  # fmt: skip
            shape = geom[0]
            if shape.tag == "box":
                size = tuple(float(v) for v in shape.get("size").split())
            elif shape.tag == "cylinder":
                size = (float(shape.get("radius")), float(shape.get("length")))
            elif shape.tag == "sphere":
                size = (float(shape.get("radius")),)
            else:
                continue
            out.append(
                Visual(link.get("name"), shape.tag, size, _origin(vis.find("origin")), color)
            )
    return out


class _RecordingWindow:
    """Stands in for meshcat's server connection: keeps each command's packed bytes."""

    def __init__(self):
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower()))


# meshcat's Cylinder is along y; a URDF cylinder is along z
_CYL = np.eye(4)
_CYL[:3, :3] = pin.utils.rotate("x", math.pi / 2)


class RobotScene:
    """The robot and its markers in a meshcat visualizer.

    The scene follows the robot: :meth:`transforms` moves the scene's root (:data:`ROOT`) so
    that the axle stays where the camera looks, the ground and its 0.5 m grid passing by.

    Args:
        robot: the robot to draw (the plant's).
        vis: a ``meshcat.Visualizer`` (live, or built on a recording window).
        extent: (x_min, x_max) [m] the ground covers (a margin of 1 m is added).
    """

    def __init__(self, robot: PlanarRobot, vis, extent: tuple[float, float] = (-10.0, 10.0)):
        import meshcat.geometry as g

        self.robot = robot
        self.vis = vis
        self.visuals = urdf_visuals(robot.urdf_text)
        m = robot.model
        self._frames = [m.getFrameId(v.link) for v in self.visuals]
        self._data = m.createData()
        for i, v in enumerate(self.visuals):
            if v.shape == "box":
                geom = g.Box(v.size)
            elif v.shape == "cylinder":
                geom = g.Cylinder(v.size[1], v.size[0])
            else:
                geom = g.Sphere(v.size[0])
            vis[self._path(i)].set_object(geom, g.MeshLambertMaterial(color=v.color))
        vis["markers/cog"].set_object(g.Sphere(0.02), g.MeshLambertMaterial(color=CoG_COLOR))
        vis["markers/cog_cmd"].set_object(
            g.Sphere(0.015), g.MeshLambertMaterial(color=CMD_COLOR, opacity=0.8)
        )
        x0, x1 = extent[0] - 1.0, extent[1] + 1.0
        ground = g.Box([x1 - x0, 2.0, 0.01])
        vis["ground"].set_object(ground, g.MeshLambertMaterial(color=GROUND_COLOR))
        vis["ground"].set_transform(_translation(0.5 * (x0 + x1), 0.0, -robot.R - 0.005))
        lines = grid_points(np.array([x0, -1.0]), np.array([x1, 1.0]), z=-robot.R + 0.001)
        vis["ground_grid"].set_object(
            g.LineSegments(g.PointsGeometry(lines), g.LineBasicMaterial(color=GRID_COLOR))
        )
        # side view (the sagittal plane); meshcat's camera lives in a y-up frame:
        # (x, y, z)_three = (x, z, -y)_world, so this sits at world y = -1.8, looking at the
        # origin, where follow() keeps the point 0.2 m above the axle
        set_view(vis, [0.2, 0.45, 1.8])

    def _path(self, i: int) -> str:
        v = self.visuals[i]
        return f"robot/{v.link}/{i}"

    def transforms(self, row: dict) -> dict[str, np.ndarray]:
        """World transforms of every drawn object for one row of a trajectory."""
        r = self.robot
        qr = np.array([row["theta_w"], row["q0"], *[row[f"q{i}"] for i in range(1, r.n_arm + 1)]])
        q = r.q_pin(qr)
        pin.framesForwardKinematics(r.model, self._data, q)
        out = {}
        for i, (fid, v) in enumerate(zip(self._frames, self.visuals, strict=True)):
            T = self._data.oMf[fid].homogeneous @ v.origin
            if v.shape == "cylinder":
                T = T @ _CYL
            out[self._path(i)] = T
        axle = row["x"]
        out[ROOT] = follow(axle, 0.0, 0.2)
        out["markers/cog"] = _translation(axle + row["x_cog"], 0.0, row["z_cog"])
        xc, zc = row.get("x_cog_cmd", math.nan), row.get("z_cog_cmd", math.nan)
        if np.isfinite(xc) and np.isfinite(zc):
            out["markers/cog_cmd"] = _translation(axle + xc, 0.0, zc)
        else:
            out["markers/cog_cmd"] = _translation(axle + row["x_cog"], 0.0, -10.0)  # hidden
        return out

    def show(self, row: dict) -> None:
        """Place everything at one row (live view)."""
        for path, T in self.transforms(row).items():
            self.vis[path].set_transform(T)


def _translation(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def follow(x: float, y: float, z: float) -> np.ndarray:
    """The transform of the scene's root (:data:`ROOT`) that brings the world point (x, y, z)
    [m] to the origin, where meshcat's camera looks: the view follows that point."""
    return _translation(-x, -y, -z)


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


def _rows(cols: dict, fps: float):
    t = np.asarray(cols["t"])
    step = max(1, round(1.0 / (fps * (t[1] - t[0])))) if len(t) > 1 else 1
    names = list(cols)
    for k in range(0, len(t), step):
        yield {n: float(cols[n][k]) for n in names}


def record_html(robot: PlanarRobot, cols: dict, path: str | Path, fps: float = 30.0) -> Path:
    """Record a trajectory (a log's columns) as a meshcat animation in one HTML file."""
    import meshcat
    import meshcat.animation as ma

    window = _RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    x = np.asarray(cols["x"])
    scene = RobotScene(robot, vis, (float(x.min()), float(x.max())) if len(x) else (0.0, 0.0))
    rows = list(_rows(cols, fps))
    if rows:
        scene.show(rows[0])  # the first frame, shown before the animation plays
    anim = ma.Animation(default_framerate=fps)
    for i, row in enumerate(rows):
        with anim.at_frame(vis, i) as frame:
            for p, T in scene.transforms(row).items():
                frame[p].set_transform(T)
    vis.set_animation(anim, play=True, repetitions=1)
    html = _html(window.commands)
    path = Path(path)
    path.write_text(html)
    return path


def _html(commands: list[bytes]) -> str:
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


class LiveViewer(ServedView):
    """Streams a run to a meshcat server (started here) at about ``fps`` frames per second.

    The server listens on ``host`` only (:class:`~.meshcat_server.MeshcatServer`); meshcat's
    own messages are kept off stdout: the caller prints :attr:`url` where it wants it.

    Args:
        robot: the robot to draw (the plant's).
        fps: frames per second of simulated time [1/s]. Every frame is sent as soon as its row
            arrives; to play at real time wrap :meth:`update` in
            :class:`twmm_wbc.sim.cli.execute.RealTimePacer` (as ``twmm run --meshcat`` does).
        host: where the server's web page listens (default 127.0.0.1: this machine only).

    Attributes:
        vis: the ``meshcat.Visualizer``; url: the address of its page (the one bound); scene:
            the drawing; server: the :class:`~.meshcat_server.MeshcatServer`.
    """

    def __init__(self, robot: PlanarRobot, fps: float = 30.0, host: str = LOCALHOST):
        super().__init__(host)
        self.scene = RobotScene(robot, self.vis)
        self.fps = fps
        self._next = 0.0
        self._last_t = -1.0

    def update(self, row: dict) -> None:
        """Show a row if its time has come (call every tick; cheap otherwise).

        Args:
            row: one tick's logged values (``t`` [s], the state names, the CoG columns).
        """
        t = row["t"]
        if t < self._last_t:
            self._next = t  # time went back: a new run
        self._last_t = t
        if t + 1e-12 >= self._next:
            self.scene.show(row)
            self._next = t + 1.0 / self.fps
