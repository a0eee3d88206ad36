"""A robot drawn in a meshcat scene, for every robot: the shapes, and where each is at a
logged row.

A link is drawn with its URDF's visual geometry where it has some: the robot's own URDF's
boxes, cylinders, spheres and meshes with their materials' colours
(:func:`~.visuals.urdf_visuals`: the paper robot's blue body, dark wheels and orange arm), a
mounted arm's meshes from example-robot-data or its URDF file (:func:`~.arm_meshes.arm_meshes`:
the Z1's, the Panda's), each object drawn the one way :func:`~.visuals.meshcat_shape` draws
it. A link without visuals keeps a stand-in: the body the box of its inertia (the box with the
same mass and principal moments), a wheel the cylinder of radius R and the width of its
inertia, an arm link a rod from its joint's origin to the next (the last to the end effector)
with a ball at the joint. Everything is placed by Pinocchio's forward kinematics of each
logged row: a 3D log's chart, or a sagittal log's (``x``, ``theta_w``, ``q0``, the arm;
y = psi = 0, both wheels at ``theta_w``). The floor is a grid of 0.5 m squares at z = 0 and
the axle midpoint's path is drawn as a line on it; with the arm CoG's columns its place is a
red ball and its target a green one; with end-effector windows, the target is a green ball
moving with the command and its path a green line. The scene's root moves so that the robot
stays where the camera looks; the camera stands a few robot sizes away (:func:`robot_size`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from twmm_wbc.robot.robot import Robot, spatial_robot_of

from ..plant.sagittal_model import PlanarRobot
from .arm_meshes import arm_meshes
from .recording import GRID_COLOR, ROOT, follow, grid_points, set_view
from .recording import translation as _translation
from .visuals import Visual, meshcat_shape, urdf_visuals

__all__ = ["FOLLOW_HEIGHT", "Part", "RobotScene", "as_robot", "camera_position", "chart_of",
           "inertia_box", "robot_size"]  # fmt: skip

BODY_COLOR = 0x6A7F99
WHEEL_COLOR = 0x303030
ARM_COLOR = 0xF28C19
JOINT_COLOR = 0x505050
PATH_COLOR = 0x1F5FD0
TARGET_COLOR = 0x20B040
COG_COLOR = 0xE02020
#: the arm CoG's ball and its target's radii [m]
COG_RADIUS, COG_TARGET_RADIUS = 0.02, 0.015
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
    (the shape is set once; :meth:`RobotScene.transforms` places it)."""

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


#: the camera's direction from the point the view follows (world frame: ahead of the robot a
#: little, to its right and above, as the sagittal viewer's side view before 0.3)
CAMERA_DIRECTION = (0.1, -1.0, 0.3)
#: the camera's distance from that point, in robot sizes (:func:`robot_size`)
CAMERA_DISTANCE = 2.1


def robot_size(robot: Robot) -> float:
    """The robot's size [m]: the larger of its height (the highest joint origin or end
    effector at its ready posture, the zero one without, or the wheels' tops) and its
    tread."""
    m = robot.model
    d = m.createData()
    arm = np.zeros(robot.n_arm) if robot.ready is None else robot.ready
    pin.framesForwardKinematics(m, d, robot.q_pin(np.concatenate((np.zeros(6), arm))))
    tops = [2.0 * robot.R] + [d.oMi[j].translation[2] for j in range(1, m.njoints)]
    if robot.ee_frame is not None:
        tops.append(d.oMf[robot.ee_frame].translation[2])
    return float(max(max(tops), robot.W))


def camera_position(robot: Robot) -> list[float]:
    """Where the camera is [m], in meshcat's y-up camera frame ((x, y, z)_three =
    (x, z, -y)_world) from the point the view follows: :data:`CAMERA_DIRECTION`,
    :data:`CAMERA_DISTANCE` robot sizes away."""
    d = np.array(CAMERA_DIRECTION) / np.linalg.norm(CAMERA_DIRECTION)
    x, y, z = CAMERA_DISTANCE * robot_size(robot) * d
    return [float(x), float(z), float(-y)]


def as_robot(robot: Robot | PlanarRobot) -> Robot:
    """The robot a scene draws: ``robot`` itself, or the 3D model of a planar one (the paper
    robot's sagittal plant model, :func:`~twmm_wbc.robot.robot.spatial_robot_of`)."""
    return spatial_robot_of(robot) if isinstance(robot, PlanarRobot) else robot


#: the chart's names in a log's row, and what a sagittal log (no y, psi, per-wheel angles)
#: has in their place: a run along the x axis with both wheels at theta_w
_CHART = ("x", "y", "psi", "q0", "theta_r", "theta_l")
_SAGITTAL = {"y": None, "psi": None, "theta_r": "theta_w", "theta_l": "theta_w"}


def chart_of(row: dict, n_arm: int) -> np.ndarray:
    """The chart c = [x, y, psi, q0, theta_r, theta_l, q...] of a logged row of any robot (a
    sagittal log's: y = psi = 0, theta_r = theta_l = theta_w)."""
    values = []
    for k in (*_CHART, *(f"q{i}" for i in range(1, n_arm + 1))):
        if k in row:
            values.append(row[k])
        else:
            stand_in = _SAGITTAL.get(k)
            values.append(0.0 if stand_in is None else row[stand_in])
    return np.array(values)


class RobotScene:
    """A robot, the floor grid, the paths, the arm CoG and the end-effector target in a
    meshcat visualizer.

    Args:
        robot: the robot (the plant's; a planar model is drawn as its 3D model,
            :func:`as_robot`).
        vis: a ``meshcat.Visualizer`` (live, or built on a recording window).
        extent: ((x_min, y_min), (x_max, y_max)) [m] the floor grid covers (a margin of 1 m
            is added).

    Attributes:
        parts: the robot's drawn objects; meshes: the arm's meshes (empty: drawn with rods);
        targets: whether the end-effector target is drawn (:meth:`add_target`); cog: whether
        the arm CoG and its target are (:meth:`add_cog`).
    """

    def __init__(self, robot: Robot | PlanarRobot, vis, extent=((-5.0, -5.0), (5.0, 5.0))):
        import meshcat.geometry as g

        robot = as_robot(robot)
        self.robot, self.vis = robot, vis
        m = robot.model
        self._data = m.createData()
        self.parts: list[Part] = []
        self.targets = self.cog = False
        mat = g.MeshLambertMaterial
        #: the robot's own URDF's visuals, and a mounted arm's
        self.visuals, self.meshes = urdf_visuals(robot), arm_meshes(robot)
        for v in self.visuals:
            self._draw(v, f"robot/links/{v.name}")
        own = {v.joint for v in self.visuals}
        body = m.inertias[robot.pitch_id]
        if robot.pitch_id not in own:
            self._add(g.Box(inertia_box(body)), mat(color=BODY_COLOR), "robot/body",
                      robot.pitch_id, _translation(*body.lever))  # fmt: skip
        for name, j in zip(("right_wheel", "left_wheel"), robot.wheel_ids, strict=True):
            if j in own:
                continue
            w = m.inertias[j]
            i_tr = float(w.inertia[0, 0])
            width = math.sqrt(max(12.0 * i_tr / max(w.mass, 1e-9) - 3.0 * robot.R**2, 4e-4))
            self._add(g.Cylinder(width, robot.R), mat(color=WHEEL_COLOR), f"robot/{name}", j,
                      np.eye(4))  # fmt: skip
        for mesh in self.meshes:
            self._draw(mesh, f"robot/arm/{mesh.name}")
        self._arm_parts(g, mat, own | {v.joint for v in self.meshes})
        (x0, y0), (x1, y1) = extent
        lo, hi = np.array([x0, y0]) - 1.0, np.array([x1, y1]) + 1.0
        vis["floor/grid"].set_object(
            g.LineSegments(
                g.PointsGeometry(grid_points(lo, hi)), g.LineBasicMaterial(color=GRID_COLOR)
            )
        )
        set_view(vis, camera_position(robot))

    def add_target(self) -> None:
        """Draw the end-effector target from now on (a run with end-effector windows)."""
        import meshcat.geometry as g

        if not self.targets:
            self.vis["markers/ee_target"].set_object(
                g.Sphere(TARGET_RADIUS), g.MeshLambertMaterial(color=TARGET_COLOR, opacity=0.8)
            )
            self.targets = True

    def add_cog(self) -> None:
        """Draw the arm CoG (red) and its target (green) from now on (a log with the CoG's
        columns)."""
        import meshcat.geometry as g

        if not self.cog:
            mat = g.MeshLambertMaterial
            self.vis["markers/cog"].set_object(g.Sphere(COG_RADIUS), mat(color=COG_COLOR))
            self.vis["markers/cog_cmd"].set_object(
                g.Sphere(COG_TARGET_RADIUS), mat(color=TARGET_COLOR, opacity=0.8)
            )
            self.cog = True

    def _draw(self, visual: Visual, path: str) -> None:
        """Draw a geometry object of the robot (:func:`~.visuals.meshcat_shape`) at ``path``."""
        import meshcat.geometry as g

        shape, fix = meshcat_shape(visual.geometry)
        material = g.MeshLambertMaterial(color=visual.color, opacity=visual.opacity)
        self._add(shape, material, path, visual.joint, visual.placement @ fix)

    def _add(self, geom, material, path: str, joint: int, placement: np.ndarray) -> None:
        self.vis[path].set_object(geom, material)
        self.parts.append(Part(path, joint, placement))

    def _arm_parts(self, g, mat, drawn: set[int]) -> None:
        """For each arm joint without visuals (not in ``drawn``), a rod from its origin to
        the next joint's (the last: the end effector's frame) and a ball at the joint; the
        first joint's also a rod up from the body's top face."""
        r, m = self.robot, self.robot.model
        ids = list(r.arm_ids)
        # the arm's base: a rod from the body's top face up to the first joint
        body = m.inertias[r.pitch_id]
        top = body.lever[2] + 0.5 * inertia_box(body)[2]
        first = m.jointPlacements[ids[0]].translation
        if ids[0] not in drawn and first[2] - top > 1e-3:
            T = np.eye(4)
            T[:3, :3] = _along_y(np.array([0.0, 0.0, 1.0]))
            T[:3, 3] = (first[0], first[1], 0.5 * (top + first[2]))
            self._add(g.Cylinder(first[2] - top, ROD_RADIUS * 1.5), mat(color=ARM_COLOR),
                      "robot/arm/base", r.pitch_id, T)  # fmt: skip
        for k, j in enumerate(ids):
            if j in drawn:
                continue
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
        """The chart c = [x, y, psi, q0, theta_r, theta_l, q...] of a logged row
        (:func:`chart_of`)."""
        return chart_of(row, self.robot.n_arm)

    def _cog_marks(self, c: np.ndarray, row: dict) -> dict[str, np.ndarray]:
        """The arm CoG's ball and its target's (hidden where a row of it is not held), from
        the vehicle frame (its origin the axle's middle, at height R) into the world."""
        x, y, psi = c[:3]
        cs, sn, z0 = math.cos(psi), math.sin(psi), self.robot.R

        def world(px: float, py: float, pz: float) -> np.ndarray:
            return _translation(x + cs * px - sn * py, y + sn * px + cs * py, z0 + pz)

        cog = [row.get(f"{k}_cog", 0.0) for k in "xyz"]
        cmd = [row.get(f"{k}_cog_cmd", math.nan) for k in "xyz"]
        if not math.isfinite(cmd[1]):  # the sagittal task holds x and z; y stays where it is
            cmd[1] = cog[1]
        held = all(math.isfinite(v) for v in cmd)
        hidden = _translation(x, y, HIDDEN_Z)
        return {"markers/cog": world(*cog), "markers/cog_cmd": world(*cmd) if held else hidden}

    def transforms(self, row: dict) -> dict[str, np.ndarray]:
        """World transforms of every drawn object for one row, the end-effector target's
        (hidden outside a window) and the scene root's that keeps the robot in view."""
        m, d = self.robot.model, self._data
        c = self.chart(row)
        pin.forwardKinematics(m, d, self.robot.q_pin(c))
        out = {p.path: d.oMi[p.joint].homogeneous @ p.placement for p in self.parts}
        if self.cog:
            out.update(self._cog_marks(c, row))
        if self.targets:
            target = [row.get(k, math.nan) for k in ("ee_x_ref", "ee_y_ref", "ee_z_ref")]
            shown = all(math.isfinite(v) for v in target)
            out["markers/ee_target"] = _translation(*(target if shown else (c[0], c[1], HIDDEN_Z)))
        out[ROOT] = follow(c[0], c[1], FOLLOW_HEIGHT)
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
