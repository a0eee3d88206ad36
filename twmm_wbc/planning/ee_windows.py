"""End-effector target windows and the frame changes of their targets on a moving base.

An :class:`EEWindow` is one end-effector target over a time window: a fixed point, the
position at the window's start, a circle or a :class:`~twmm_wbc.planning.trajectory.Trajectory`, in
the world or the vehicle frame, with an optional orientation, blended in from where the end
effector is over a ramp (:func:`smoothstep`). A window that follows a moving one starts from
its motion (:func:`window_start`), seen in its own frame through the frame changes of a point
on a moving, turning base (:func:`to_world_motion`, :func:`to_vehicle_motion`). These are the
targets :class:`twmm_wbc.planning.reach.Reach` follows and a scenario's ``[[commands.ee]]`` windows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control.rotations import slerp
from ..errors import TwmmInputError
from .trajectory import Trajectory

__all__ = ["FRAMES", "EEWindow", "smoothstep", "to_vehicle", "to_vehicle_motion", "to_world",
           "to_world_motion", "window_start"]  # fmt: skip

#: the frames a window's target may be given in
FRAMES = ("vehicle", "world")


def smoothstep(t: float, ramp: float) -> tuple[float, float, float]:
    """The blend 10 s^3 - 15 s^4 + 6 s^5 of s = t / ramp, clipped to [0, 1], and its first and
    second time derivatives [1/s, 1/s^2]; 1 for ``ramp`` = 0. Its acceleration starts and
    ends at zero (a cubic's jumps by 6 / ramp^2 at both ends: with a planned CoG that is a
    jump of the balance's equilibrium pitch)."""
    if ramp <= 0.0 or t >= ramp:
        return 1.0, 0.0, 0.0
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    s = t / ramp
    s2 = s * s
    return (s * s2 * (10.0 - 15.0 * s + 6.0 * s2), 30.0 * s2 * (1.0 - s) ** 2 / ramp,
            60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (ramp * ramp))  # fmt: skip


@dataclass(frozen=True)
class EEWindow:
    """One end-effector target over a time window.

    Attributes:
        start, stop: the window [s]. frame: "vehicle" or "world". ramp: the blend from the
            end effector's position at ``start`` [s].
        point: the fixed point [m] (None: a circle, a trajectory, or ``hold_start``).
        hold_start: hold the position at the window's start (``point = "start"``).
        center: the circle's centre [m] (None with a circle: ``"start"``); radius [m],
            frequency [Hz], axes: the plane's (first, second) axes.
        orientation: the end effector's rotation matrix in ``frame``, row by row (None: the
            position alone).
        trajectory: a 3-vector trajectory of the point [m] over the run's time (None: a
            point, a circle or ``hold_start``).

    Raises:
        TwmmInputError: a bad frame, times or ramp, or not exactly one of ``point``,
            ``hold_start``, a circle (``radius`` > 0) and ``trajectory``.
    """

    start: float
    stop: float
    frame: str
    ramp: float
    point: tuple[float, float, float] | None = None
    hold_start: bool = False
    center: tuple[float, float, float] | None = None
    radius: float = 0.0
    frequency: float = 0.0
    axes: tuple[int, int] = (0, 1)
    orientation: tuple[float, ...] | None = None
    trajectory: Trajectory | None = None

    def __post_init__(self) -> None:
        if self.frame not in FRAMES:
            raise TwmmInputError(f"frame: {self.frame!r} is not one of {', '.join(FRAMES)}")
        if not (math.isfinite(self.start) and math.isfinite(self.stop) and self.stop > self.start):
            raise TwmmInputError(f"stop: must be > start ({self.start!r} s), got {self.stop!r}")
        if not (math.isfinite(self.ramp) and self.ramp >= 0.0):
            raise TwmmInputError(f"ramp: a duration >= 0 [s], got {self.ramp!r}")
        kinds = (self.point is not None, self.hold_start, self.radius > 0.0,
                 self.trajectory is not None)  # fmt: skip
        if sum(kinds) != 1:
            raise TwmmInputError("point: give exactly one of point, hold_start, a circle "
                                 "(radius > 0) and trajectory")  # fmt: skip
        if self.trajectory is not None and np.shape(self.trajectory.values)[1:] != (3,):
            raise TwmmInputError("trajectory: a Trajectory of 3-vectors (x, y, z) [m]")

    @property
    def settled(self) -> float:
        """When the blend is over and the metrics start [s]."""
        return self.start + self.ramp

    def path(self, t: float, p_start: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The unblended target at t [s]: position [m], velocity [m/s], acceleration [m/s^2]
        in the window's frame; ``p_start``: the end effector's position at the start [m]."""
        zero = np.zeros(3)
        if self.point is not None:
            return np.array(self.point), zero, zero.copy()
        if self.hold_start:
            return p_start.copy(), zero, zero.copy()
        if self.trajectory is not None:
            return self.trajectory.at(t)
        a, b = self.axes
        if self.center is None:
            c = p_start.copy()
            c[a] -= self.radius
        else:
            c = np.array(self.center)
        w = 2.0 * math.pi * self.frequency
        ph = w * (t - self.start)
        r, co, si = self.radius, math.cos(ph), math.sin(ph)
        p, v, acc = c, np.zeros(3), np.zeros(3)
        p[a] += r * co
        p[b] += r * si
        v[a], v[b] = -r * w * si, r * w * co
        acc[a], acc[b] = -r * w * w * co, -r * w * w * si
        return p, v, acc

    def rotation(self, t: float, r_start: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The orientation target at t [s] (rotation matrix, angular velocity [rad/s] and
        acceleration [rad/s^2] in the window's frame): slerp from the end effector's rotation
        ``r_start`` at the start to :attr:`orientation` with the positions' blend (the
        smoothstep over ``ramp``). Only for a window with an orientation."""
        k, dk, ddk = smoothstep(t - self.start, self.ramp)
        return slerp(r_start, np.reshape(self.orientation, (3, 3)), k, dk, ddk)

    def target(
        self,
        t: float,
        p_start: np.ndarray,
        v_start: np.ndarray | None = None,
        a_start: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The target at t [s] (position [m], velocity [m/s], acceleration [m/s^2]): the path
        blended in from ``p_start`` over ``ramp``, p_s + k (path - p_s), and when the window
        follows a moving target, its velocity ``v_start`` [m/s] and acceleration
        ``a_start`` [m/s^2] at the start (in this window's frame) faded out over the ramp:
        + (1 - k) (v_s tau + a_s tau^2 / 2), tau = t - start. The target is then as smooth
        (position, velocity, acceleration) across the windows' seam as within them."""
        p, v, a = self.path(t, p_start)
        tau = t - self.start
        k, dk, ddk = smoothstep(tau, self.ramp)
        d = p - p_start
        pos, vel, acc = p_start + k * d, dk * d + k * v, ddk * d + 2.0 * dk * v + k * a
        if k < 1.0 and v_start is not None:
            u = 1.0 - k  # v_s h + a_s h2 / 2 with h = tau u and h2 = tau^2 u
            pos = pos + v_start * (tau * u)
            vel = vel + v_start * (u - tau * dk)
            acc = acc + v_start * (-2.0 * dk - tau * ddk)
            if a_start is not None:
                pos = pos + a_start * (0.5 * tau * tau * u)
                vel = vel + a_start * (tau * u - 0.5 * tau * tau * dk)
                acc = acc + a_start * (u - 2.0 * tau * dk - 0.5 * tau * tau * ddk)
        return pos, vel, acc


def to_vehicle(pose, R: float, p: np.ndarray) -> np.ndarray:
    """A world point [m] (z up from the ground) in the vehicle frame of the base ``pose``
    (x, y, psi) [m, m, rad]; ``R``: the wheel radius [m] (the frame's height)."""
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


def window_start(windows, i: int, t_prev, motion) -> tuple | None:
    """The start (position, velocity, acceleration) of window ``i`` in its frame, [m, m/s,
    m/s^2]: the previous window's target where it ends at this one's start (velocity and
    acceleration None when there is a gap; None for no previous target: a blend from rest).

    Args:
        windows: the windows. i: the window's index.
        t_prev: the previous window's target (position, velocity, acceleration) at the
            start, in its frame, or None.
        motion: (to_world, to_vehicle), the frame changes at the start, each (p, v, a) ->
            (p, v, a).

    Returns:
        The start (p, v, a) in window ``i``'s frame, or None.
    """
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
