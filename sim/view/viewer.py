"""meshcat views of a run of any robot: recorded into one self-contained HTML file
(:func:`record_html`) or streamed live (:class:`LiveViewer`).

The robot and its markers are drawn by :class:`~.scene.RobotScene` (a 3D log, or a sagittal
one read as y = psi = 0); the recorded page is :mod:`.recording`'s; the live server listens
on 127.0.0.1 unless asked (:mod:`.meshcat_server`). The 3D viewer's names before 0.3
(``SpatialScene``, ``record_html3d``, ``LiveViewer3D``) are these, warning; the sagittal
viewer's module (``twmm_wbc.sim.view.sagittal_viewer``) is this one
(:data:`twmm_wbc.old_paths.MOVED`), and its ``record_html`` and ``LiveViewer`` take the
planar model as they did.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from twmm_wbc.robot.robot import Robot

from ..hosts import LOCALHOST
from ..plant.sagittal_model import PlanarRobot
from .meshcat_server import ServedView
from .recording import ROOT, RecordingWindow, frame_rows, page_html
from .scene import FOLLOW_HEIGHT, RobotScene, as_robot, inertia_box

__all__ = ["FOLLOW_HEIGHT", "ROOT", "LiveViewer", "RobotScene", "as_robot", "inertia_box",
           "record_html"]  # fmt: skip


def record_html(robot: Robot | PlanarRobot, cols: dict, path: str | Path,
                fps: float = 30.0) -> Path:  # fmt: skip
    """Record a run of any robot (a log's columns) as a meshcat animation in one HTML file:
    the robot at ``fps`` frames per simulated second, the floor grid covering the path, the
    path, with the arm CoG's columns the CoG and its target, and with end-effector windows
    (the ``ee_*_ref`` columns) the target and its path; the view follows the robot.

    Args:
        robot: the robot (the plant's; a planar model is drawn as its 3D model).
        cols: the log's columns (a 3D log, or a sagittal one: y = psi = 0).
        path: the HTML file. fps: frames per second of simulated time [1/s].

    Returns:
        ``path``.
    """
    import meshcat
    import meshcat.animation as ma

    window = RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    x = np.asarray(cols["x"], dtype=float)
    y = np.asarray(cols["y"], dtype=float) if "y" in cols else np.zeros_like(x)
    extent = ((float(x.min()), float(y.min())), (float(x.max()), float(y.max()))) if len(x) else (
        (0.0, 0.0), (0.0, 0.0))  # fmt: skip
    scene = RobotScene(robot, vis, extent)
    scene.draw_path(x, y)
    if "x_cog" in cols:
        scene.add_cog()
    if "ee_x_ref" in cols:
        scene.add_target()
        scene.draw_target_path(cols["ee_x_ref"], cols["ee_y_ref"], cols["ee_z_ref"])
    rows = list(frame_rows(cols, fps))
    if rows:
        scene.show(rows[0])  # the first frame, shown before the animation plays
    anim = ma.Animation(default_framerate=fps)
    for i, row in enumerate(rows):
        with anim.at_frame(vis, i) as frame:
            for p, T in scene.transforms(row).items():
                frame[p].set_transform(T)
    vis.set_animation(anim, play=True, repetitions=1)
    path = Path(path)
    path.write_text(page_html(window.commands))
    return path


class LiveViewer(ServedView):
    """Streams a run of any robot to a meshcat server (started here) at about ``fps`` frames
    per second of simulated time, the path trace (and with end-effector windows the target's
    path) redrawn every ``trace_every`` frames; a time that goes back starts a new run.

    The server listens on ``host`` only (:class:`~.meshcat_server.MeshcatServer`); meshcat's
    own messages are kept off stdout: the caller prints :attr:`url` where it wants it. Every
    frame is sent as soon as its row arrives; to play at real time wrap :meth:`update` in
    :class:`twmm_wbc.sim.cli.execute.RealTimePacer` (as ``twmm run --meshcat`` does).

    Args:
        robot: the robot (the plant's; a planar model is drawn as its 3D model).
        fps: [1/s]. trace_every: frames between redraws of the traces.
        host: where the server's web page listens (default 127.0.0.1: this machine only).

    Attributes:
        vis: the ``meshcat.Visualizer``; url: its page (the address bound); scene: the
            drawing; server: the :class:`~.meshcat_server.MeshcatServer`.
    """

    def __init__(self, robot: Robot | PlanarRobot, fps: float = 30.0, trace_every: int = 5,
                 host: str = LOCALHOST):  # fmt: skip
        super().__init__(host)
        self.scene = RobotScene(robot, self.vis, ((-10.0, -10.0), (10.0, 10.0)))
        self.fps, self.trace_every = fps, trace_every
        self._new_run(0.0)

    def _new_run(self, t: float) -> None:
        """Forget the traces: the next frame is the one at ``t`` [s]."""
        self._next, self._last_t, self._frames = t, t, 0
        self._xs: list[float] = []
        self._ys: list[float] = []
        self._targets: list[tuple[float, float, float]] = []

    def update(self, row: dict) -> None:
        """Show a row if its time has come (call every tick; cheap otherwise).

        Args:
            row: one tick's logged values (``t`` [s], the state names, the CoG and
                end-effector columns where the log has them).
        """
        t = row["t"]
        if t < self._last_t:
            self._new_run(t)  # time went back: a new run
        self._last_t = t
        if t + 1e-12 < self._next:
            return
        self._next = t + 1.0 / self.fps
        if "x_cog" in row:
            self.scene.add_cog()
        if "ee_x_ref" in row:
            self.scene.add_target()
            self._targets.append((row["ee_x_ref"], row["ee_y_ref"], row["ee_z_ref"]))
        self.scene.show(row)
        self._xs.append(row["x"])
        self._ys.append(row.get("y", 0.0))
        self._frames += 1
        if self._frames % self.trace_every == 1:
            self.scene.draw_path(self._xs, self._ys)
            if self._targets:
                self.scene.draw_target_path(*zip(*self._targets, strict=True))


#: the 3D viewer's names before 0.3 -> their names now
_RENAMED = {"SpatialScene": "RobotScene", "record_html3d": "record_html",
            "LiveViewer3D": "LiveViewer"}  # fmt: skip


def __getattr__(name: str):
    """The 3D viewer's names before 0.3, warning (``DeprecationWarning``)."""
    if name in _RENAMED:
        from twmm_wbc.deprecated import warn_renamed

        new = _RENAMED[name]
        warn_renamed(f"{__name__}.{name}", f"sim.view.viewer.{new}")
        return globals()[new]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
