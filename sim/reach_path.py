"""The CoG targets of a controlled 3D scenario with ``[controller] cog_targets = "plan"``.

:class:`PlannedCoG` turns the scenario's end-effector windows into the path the end effector
is asked to follow in the vehicle frame, plans the arm CoG along it with
:func:`twmm_wbc.reach_plan.plan_reach` before the run, and gives the CoG task its targets each
tick. A world-frame window is brought into the vehicle frame along the base's nominal path:
the speed command through the velocity loop's rate limit, integrated (velocity mode), or the
initial pose (pitch mode), and the heading integrated from the yaw-rate command. At run time
the difference between the target the end effector is given (from the measured base) and the
planned one shifts the CoG target by the plan's sensitivity.
"""

from __future__ import annotations

import math

import numpy as np

from twmm_wbc.reach_plan import ReachPlan, plan_reach
from twmm_wbc.spatial_model import SpatialRobot
from twmm_wbc.spatial_state import SpatialState
from twmm_wbc.velocity import LEAN, lean_filter

from .scenario3d_control import Control3D

__all__ = ["PlannedCoG", "nominal_base"]


def nominal_base(
    control: Control3D, state: SpatialState, t_end: float, gains, gravity: float, dt: float = 1e-3
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The base's nominal path as the velocity loop's reference model makes it: times [s],
    (x, y, psi) per time [m, m, rad] and the lean beyond the equilibrium [rad]. The speed
    command is rate-limited to ``gains.max_accel`` [m/s^2]; the lean is atan(a_ref / g)
    through the loop's lean filter (``gains.omega_f``); in pitch mode the base stays and
    does not lean. ``gains``: the controller's
    :class:`~twmm_wbc.velocity.VelocityGains`."""  # fmt: skip
    t = dt * np.arange(math.ceil(t_end / dt) + 2)
    pose = np.empty((len(t), 3))
    lean = np.zeros(len(t))
    x, y, psi, v = state.x, state.y, state.psi, state.v
    step, w = gains.max_accel * dt, float(gains.omega_f)
    filt, out = np.zeros(8), np.zeros(3)  # the loop's lean filter (LEAN, DLEAN of its state)
    for k, tk in enumerate(t):
        pose[k] = (x, y, psi)
        lean[k] = filt[LEAN]
        a = 0.0
        if control.v is not None:
            a = max(-step, min(step, control.v(tk)[0] - v)) / dt
            v += a * dt
        lean_filter(w, dt, filt, math.atan(a / gravity), out)
        x += v * math.cos(psi) * dt
        y += v * math.sin(psi) * dt
        psi += control.w(tk)[0] * dt
    return t, pose, lean


def to_vehicle(pose, R: float, p: np.ndarray) -> np.ndarray:
    """A world point [m] (z up from the ground) in the vehicle frame of the base ``pose``
    (x, y, psi) [m, m, rad]."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    dx, dy = p[0] - pose[0], p[1] - pose[1]
    return np.array([c * dx + s * dy, -s * dx + c * dy, p[2] - R])


def to_world(pose, R: float, p: np.ndarray) -> np.ndarray:
    """A vehicle-frame point [m] in the world frame of the base ``pose``."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.array([pose[0] + c * p[0] - s * p[1], pose[1] + s * p[0] + c * p[1], R + p[2]])


def _cross_w(w: float, p: np.ndarray) -> np.ndarray:
    """w e_z x p."""
    return np.array([-w * p[1], w * p[0], 0.0])


def to_world_motion(pose, base_v, w: float, R: float, p, v, a):
    """A vehicle-frame point's position [m], velocity [m/s] and acceleration [m/s^2]
    (relative to the frame) in the world frame, the base at ``pose`` (x, y, psi) moving at
    ``base_v`` (vx, vy) [m/s] and turning at ``w`` [rad/s] (its accelerations neglected)."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    vv = v + _cross_w(w, p)
    av = a + 2.0 * _cross_w(w, v) + _cross_w(w, _cross_w(w, p))
    vw = rot @ vv
    vw[:2] += base_v
    return to_world(pose, R, p), vw, rot @ av


def to_vehicle_motion(pose, base_v, w: float, R: float, p, v, a):
    """The inverse of :func:`to_world_motion`: a world point's motion relative to the
    vehicle frame."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rot_t = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    pv = to_vehicle(pose, R, p)
    dv = np.array([v[0] - base_v[0], v[1] - base_v[1], v[2]])
    vv = rot_t @ dv - _cross_w(w, pv)
    av = rot_t @ a - 2.0 * _cross_w(w, vv) - _cross_w(w, _cross_w(w, pv))
    return pv, vv, av


def window_start(windows, i: int, t_prev, motion) -> tuple:
    """The start (position, velocity, acceleration) of window ``i`` in its frame, [m, m/s,
    m/s^2]: the previous window's target where it ends at this one's start (velocity and
    acceleration None when there is a gap, or for the first window: a blend from rest).

    Args:
        windows: the windows; t_prev: the previous window's target (position, velocity,
            acceleration) at the start, in its frame, or None; motion: (to_world,
            to_vehicle) -> the frame change at the start, each (p, v, a) -> (p, v, a)."""
    w = windows[i]
    if t_prev is None:
        return None
    p, v, a = t_prev
    prev = windows[i - 1]
    if prev.frame != w.frame:
        p, v, a = motion[0 if w.frame == "world" else 1](p, v, a)
    if abs(prev.stop - w.start) > 1e-9:
        return p, None, None
    return p, v, a


class PlannedCoG:
    """The planned CoG targets of a scenario's end-effector windows (module docstring).

    Args:
        control: the scenario's controlled form (with windows); robot: the controller's model;
        state: the initial state; gains: the controller's velocity-loop gains
        (:class:`~twmm_wbc.velocity.VelocityGains`).
    """

    def __init__(self, control: Control3D, robot: SpatialRobot, state: SpatialState, gains):
        self.control = control
        self.robot = robot
        windows = control.ee
        t_end = max(w.stop for w in windows)
        self._t, self._pose, self._lean = nominal_base(control, state, t_end, gains,
                                                       robot.gravity)  # fmt: skip
        p0 = robot.ee(state.chart(), state.rates()).pose.translation.copy()
        self._starts: dict[int, np.ndarray] = {}
        self._p0 = p0
        #: the plan (:class:`~twmm_wbc.reach_plan.ReachPlan`)
        self.plan: ReachPlan = plan_reach(robot, state.q, self.path, t_end, lean=self.lean)

    def _k(self, t: float) -> int:
        return min(round(t / (self._t[1] - self._t[0])), len(self._t) - 1)

    def base(self, t: float) -> np.ndarray:
        """The nominal base pose (x, y, psi) at t [s]."""
        return self._pose[self._k(t)]

    def lean(self, t: float) -> float:
        """The nominal lean beyond the equilibrium at t [s] [rad]."""
        return float(self._lean[self._k(t)])

    def _motion(self, t: float):
        """The frame changes at t along the nominal base."""
        pose = self.base(t)
        h = self._t[1] - self._t[0]
        k = self._k(t)
        k0, k1 = max(k - 1, 0), min(k + 1, len(self._t) - 1)
        vel = (self._pose[k1] - self._pose[k0]) / ((k1 - k0) * h)
        R = self.robot.R
        return (
            lambda p, v, a: to_world_motion(pose, vel[:2], vel[2], R, p, v, a),
            lambda p, v, a: to_vehicle_motion(pose, vel[:2], vel[2], R, p, v, a),
        )

    def _start(self, i: int) -> tuple:
        """Window ``i``'s start (p, v, a) in its frame (cached)."""
        if i not in self._starts:
            w, windows = self.control.ee[i], self.control.ee
            if i == 0:
                start = (self._p0, None, None)
                if w.frame == "world":
                    start = (to_world(self.base(w.start), self.robot.R, self._p0), None, None)
            else:
                prev = windows[i - 1]  # its target where it ends (held over a gap)
                t_prev = prev.target(prev.stop, *self._start(i - 1))
                start = window_start(windows, i, t_prev, self._motion(w.start))
            self._starts[i] = start
        return self._starts[i]

    def path(self, t: float) -> np.ndarray:
        """The end effector's planned target at t [s] in the vehicle frame [m]: each
        window's target from the previous one's at its start; between and after the
        windows the last one's end is held (before the first: the start position)."""
        windows = self.control.ee
        i = next((j for j, w in enumerate(windows) if w.start <= t < w.stop), -1)
        if i < 0:
            done = [j for j, w in enumerate(windows) if w.stop <= t]
            if not done:
                return self._p0.copy()
            i = done[-1]
            t = windows[i].stop
        w = windows[i]
        p, _, _ = w.target(t, *self._start(i))
        if w.frame == "world":
            p = to_vehicle(self.base(t), self.robot.R, p)
        return p

    def targets(self, t: float, ee_target: np.ndarray | None, ee_rate: np.ndarray | None):
        """The CoG targets at t [s]: position [m], rate [m/s], acceleration [m/s^2] in the
        vehicle frame; ``ee_target``, ``ee_rate``: the end effector's target at t in the
        vehicle frame as the run has it and its rate (None outside the windows)."""
        return self.plan.cog_at(t, ee_target, ee_rate)
