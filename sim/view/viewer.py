"""meshcat views of a 3D run: the robot driving on a floor grid, its path, the end-effector
target and the target's path, the view following the robot.

The 3D robots are Pinocchio models without a geometry model (:func:`~twmm_wbc.robot.mount.mount_arm`
builds kinematics and inertias only). An arm from example-robot-data (the Z1, the Panda, ...)
is drawn with its real visual meshes (:func:`~.arm_meshes.arm_meshes`); another arm (the
paper's robot's) as one rod per link from a joint's origin to the next (the last to the end
effector) with a ball at each joint. The body is the box of its inertia (the box with the same
mass and principal moments), each wheel the cylinder of radius R and the width of its
inertia. Everything is placed by Pinocchio's forward kinematics of each logged row. The floor
is a grid of 0.5 m squares at z = 0 and the axle midpoint's path is drawn as a line on it;
with end-effector windows, the target is a green ball moving with the command and its path a
green line. The scene's root moves so that the robot stays where the camera looks.

:func:`record_html3d` writes one self-contained HTML file (the approach of
:mod:`.sagittal_viewer`: meshcat's commands packed as its server packs them, replayed by its own
JavaScript inlined in the page); :class:`LiveViewer3D` streams to a local meshcat server.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from twmm_wbc.robot.robot import Robot

from ..hosts import LOCALHOST
from .arm_meshes import arm_meshes
from .meshcat_server import ServedView
from .sagittal_viewer import (
    GRID_COLOR,
    ROOT,
    _html,
    _RecordingWindow,
    _rows,
    _translation,
    follow,
    grid_points,
    set_view,
)

BODY_COLOR = 0x6A7F99
WHEEL_COLOR = 0x303030
ARM_COLOR = 0xF28C19
JOINT_COLOR = 0x505050
PATH_COLOR = 0x1F5FD0
TARGET_COLOR = 0x20B040
#: the end-effector target's ball radius [m]
TARGET_RADIUS = 0.025
#: the height [m] above the axle's point on the floor that the view follows
FOLLOW_HEIGHT = 0.3
#: where a marker with nothing to show is put (far below the floor, too small to see) [m]
HIDDEN_Z = -100.0
#: rod and ball radii of the arm's drawing [m]
ROD_RADIUS, BALL_RADIUS = 0.02, 0.03


@dataclass
class Part:
    """One drawn object: its meshcat path, the joint it moves with and its placement there
    (the shape is set once; :meth:`SpatialScene.transforms` places it)."""

    path: str
    joint: int
    placement: np.ndarray  # 4x4 in the joint's frame


def inertia_box(inertia: pin.Inertia) -> tuple[float, float, float]:
    """The (x, y, z) sides [m] of the uniform box with this inertia's mass and moments about
    its CoM (its axes taken as the principal ones)."""
    m = max(inertia.mass, 1e-9)
    ix, iy, iz = np.diag(inertia.inertia)
    side = [6.0 * (iy + iz - ix) / m, 6.0 * (ix + iz - iy) / m, 6.0 * (ix + iy - iz) / m]
    return tuple(math.sqrt(max(s, 1e-4)) for s in side)


def _along_y(d: np.ndarray) -> np.ndarray:
    """A rotation taking +y (meshcat's cylinder axis) to the unit vector ``d``."""
    y = np.array([0.0, 1.0, 0.0])
    axis = np.cross(y, d)
    s, c = np.linalg.norm(axis), float(np.dot(y, d))
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    return pin.AngleAxis(math.atan2(s, c), axis / s).matrix()


class SpatialScene:
    """The 3D robot, the floor grid, the paths and the end-effector target in a meshcat
    visualizer.

    Args:
        robot: the robot (the plant's).
        vis: a ``meshcat.Visualizer`` (live, or built on a recording window).
        extent: ((x_min, y_min), (x_max, y_max)) [m] the floor grid covers (a margin of 1 m
            is added).

    Attributes:
        parts: the robot's drawn objects; meshes: the arm's meshes (empty: drawn with rods);
        targets: whether the end-effector target is drawn (:meth:`add_target`).
    """

    def __init__(self, robot: Robot, vis, extent=((-5.0, -5.0), (5.0, 5.0))):
        import meshcat.geometry as g

        self.robot, self.vis = robot, vis
        m = robot.model
        self._data = m.createData()
        self.parts: list[Part] = []
        self.targets = False
        mat = g.MeshLambertMaterial
        body = m.inertias[robot.pitch_id]
        self._add(g.Box(inertia_box(body)), mat(color=BODY_COLOR), "robot/body",
                  robot.pitch_id, _translation(*body.lever))  # fmt: skip
        for name, j in zip(("right_wheel", "left_wheel"), robot.wheel_ids, strict=True):
            w = m.inertias[j]
            i_tr = float(w.inertia[0, 0])
            width = math.sqrt(max(12.0 * i_tr / max(w.mass, 1e-9) - 3.0 * robot.R**2, 4e-4))
            self._add(g.Cylinder(width, robot.R), mat(color=WHEEL_COLOR), f"robot/{name}", j,
                      np.eye(4))  # fmt: skip
        self.meshes = arm_meshes(robot)
        if self.meshes:
            for mesh in self.meshes:
                self._add(g.TriangularMeshGeometry(mesh.vertices, mesh.faces),
                          mat(color=mesh.color, opacity=mesh.opacity),
                          f"robot/arm/{mesh.name}", mesh.joint, mesh.placement)  # fmt: skip
        else:
            self._arm_parts(g, mat)
        (x0, y0), (x1, y1) = extent
        lo, hi = np.array([x0, y0]) - 1.0, np.array([x1, y1]) + 1.0
        vis["floor/grid"].set_object(
            g.LineSegments(
                g.PointsGeometry(grid_points(lo, hi)), g.LineBasicMaterial(color=GRID_COLOR)
            )
        )
        # behind, to the right and above the robot (meshcat's camera frame is y-up:
        # (x, y, z)_three = (x, z, -y)_world, so this is world (-2.2, -2.2, 1.6) from the
        # point the view follows)
        set_view(vis, [-2.2, 1.6, 2.2])

    def add_target(self) -> None:
        """Draw the end-effector target from now on (a run with end-effector windows)."""
        import meshcat.geometry as g

        if not self.targets:
            self.vis["markers/ee_target"].set_object(
                g.Sphere(TARGET_RADIUS), g.MeshLambertMaterial(color=TARGET_COLOR, opacity=0.8)
            )
            self.targets = True

    def _add(self, geom, material, path: str, joint: int, placement: np.ndarray) -> None:
        self.vis[path].set_object(geom, material)
        self.parts.append(Part(path, joint, placement))

    def _arm_parts(self, g, mat) -> None:
        """A rod from each arm joint's origin to the next joint's (the last: the end
        effector's frame), and a ball at each joint."""
        r, m = self.robot, self.robot.model
        ids = list(r.arm_ids)
        # the arm's base: a rod from the body's top face up to the first joint
        body = m.inertias[r.pitch_id]
        top = body.lever[2] + 0.5 * inertia_box(body)[2]
        first = m.jointPlacements[ids[0]].translation
        if first[2] - top > 1e-3:
            T = np.eye(4)
            T[:3, :3] = _along_y(np.array([0.0, 0.0, 1.0]))
            T[:3, 3] = (first[0], first[1], 0.5 * (top + first[2]))
            self._add(g.Cylinder(first[2] - top, ROD_RADIUS * 1.5), mat(color=ARM_COLOR),
                      "robot/arm/base", r.pitch_id, T)  # fmt: skip
        for k, j in enumerate(ids):
            self._add(g.Sphere(BALL_RADIUS), mat(color=JOINT_COLOR), f"robot/arm/joint{k + 1}",
                      j, np.eye(4))  # fmt: skip
            if k + 1 < len(ids):
                end = m.jointPlacements[ids[k + 1]].translation
            elif r.ee_frame is not None and m.frames[r.ee_frame].parentJoint == j:
                end = m.frames[r.ee_frame].placement.translation
            else:
                continue
            length = float(np.linalg.norm(end))
            if length < 1e-4:  # coincident joint origins: nothing to draw
                continue
            T = np.eye(4)
            T[:3, :3] = _along_y(end / length)
            T[:3, 3] = 0.5 * end
            self._add(g.Cylinder(length, ROD_RADIUS), mat(color=ARM_COLOR),
                      f"robot/arm/link{k + 1}", j, T)  # fmt: skip

    def chart(self, row: dict) -> np.ndarray:
        """The chart c = [x, y, psi, q0, theta_r, theta_l, q...] of a logged row."""
        n = self.robot.n_arm
        keys = ["x", "y", "psi", "q0", "theta_r", "theta_l", *(f"q{i}" for i in range(1, n + 1))]
        return np.array([row[k] for k in keys])

    def transforms(self, row: dict) -> dict[str, np.ndarray]:
        """World transforms of every drawn object for one row, the end-effector target's
        (hidden outside a window) and the scene root's that keeps the robot in view."""
        m, d = self.robot.model, self._data
        pin.forwardKinematics(m, d, self.robot.q_pin(self.chart(row)))
        out = {p.path: d.oMi[p.joint].homogeneous @ p.placement for p in self.parts}
        if self.targets:
            target = [row.get(k, math.nan) for k in ("ee_x_ref", "ee_y_ref", "ee_z_ref")]
            shown = all(math.isfinite(v) for v in target)
            out["markers/ee_target"] = _translation(
                *(target if shown else (row["x"], row["y"], HIDDEN_Z))
            )
        out[ROOT] = follow(row["x"], row["y"], FOLLOW_HEIGHT)
        return out

    def show(self, row: dict) -> None:
        """Place everything at one row (live view)."""
        for path, T in self.transforms(row).items():
            self.vis[path].set_transform(T)

    def draw_path(self, x, y) -> None:
        """Draw (or redraw) the path trace through the points (x, y) [m], just above the
        floor."""
        self._line("floor/path", x, y, np.full(len(x), 0.003), PATH_COLOR)

    def draw_target_path(self, x, y, z) -> None:
        """Draw (or redraw) the end-effector target's path through the points (x, y, z) [m]
        (world frame; non-finite points, outside the windows, are left out)."""
        x, y, z = (np.asarray(v, dtype=float) for v in (x, y, z))
        keep = np.isfinite(x) & np.isfinite(y) & np.isfinite(z)
        if keep.any():
            self._line("markers/ee_path", x[keep], y[keep], z[keep], TARGET_COLOR)

    def _line(self, path: str, x, y, z, color: int) -> None:
        """A polyline through (x, y, z) [m] at ``path`` (one point drawn as a dot)."""
        import meshcat.geometry as g

        pts = np.vstack([np.asarray(x), np.asarray(y), np.asarray(z)]).astype(np.float32)
        if pts.shape[1] < 2:
            pts = np.hstack([pts, pts])
        self.vis[path].set_object(
            g.Line(g.PointsGeometry(pts), g.LineBasicMaterial(color=color, linewidth=3))
        )


def record_html3d(robot: Robot, cols: dict, path: str | Path, fps: float = 30.0) -> Path:
    """Record a 3D run (a log's columns) as a meshcat animation in one HTML file: the robot
    at ``fps`` frames per simulated second, the floor grid covering the path, the path, and
    with end-effector windows (the ``ee_*_ref`` columns) the target and its path; the view
    follows the robot."""
    import meshcat
    import meshcat.animation as ma

    window = _RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    x, y = np.asarray(cols["x"]), np.asarray(cols["y"])
    extent = ((float(x.min()), float(y.min())), (float(x.max()), float(y.max())))
    scene = SpatialScene(robot, vis, extent)
    scene.draw_path(x, y)
    if "ee_x_ref" in cols:
        scene.add_target()
        scene.draw_target_path(cols["ee_x_ref"], cols["ee_y_ref"], cols["ee_z_ref"])
    rows = list(_rows(cols, fps))
    if rows:
        scene.show(rows[0])
    anim = ma.Animation(default_framerate=fps)
    for i, row in enumerate(rows):
        with anim.at_frame(vis, i) as frame:
            for p, T in scene.transforms(row).items():
                frame[p].set_transform(T)
    vis.set_animation(anim, play=True, repetitions=1)
    path = Path(path)
    path.write_text(_html(window.commands))
    return path


class LiveViewer3D(ServedView):
    """Streams a 3D run to a meshcat server (started here) at about ``fps`` frames per
    second of simulated time, the path trace (and with end-effector windows the target's
    path) redrawn every ``trace_every`` frames.

    Args:
        robot: the robot (the plant's). fps: [1/s]. trace_every: frames between redraws.
        host: where the server's web page listens (default 127.0.0.1: this machine only).

    Attributes:
        vis: the ``meshcat.Visualizer``; url: its page (the address bound); scene: the
            drawing; server: the :class:`~.meshcat_server.MeshcatServer`.
    """

    def __init__(self, robot: Robot, fps: float = 30.0, trace_every: int = 5,
                 host: str = LOCALHOST):  # fmt: skip
        super().__init__(host)
        self.scene = SpatialScene(robot, self.vis, ((-10.0, -10.0), (10.0, 10.0)))
        self.fps, self.trace_every = fps, trace_every
        self._next, self._frames = 0.0, 0
        self._xs: list[float] = []
        self._ys: list[float] = []
        self._targets: list[tuple[float, float, float]] = []

    def update(self, row: dict) -> None:
        """Show a row if its time has come (call every tick)."""
        t = row["t"]
        if t + 1e-12 < self._next:
            return
        self._next = t + 1.0 / self.fps
        if "ee_x_ref" in row:
            self.scene.add_target()
            self._targets.append((row["ee_x_ref"], row["ee_y_ref"], row["ee_z_ref"]))
        self.scene.show(row)
        self._xs.append(row["x"])
        self._ys.append(row["y"])
        self._frames += 1
        if self._frames % self.trace_every == 1:
            self.scene.draw_path(self._xs, self._ys)
            if self._targets:
                self.scene.draw_target_path(*zip(*self._targets, strict=True))
