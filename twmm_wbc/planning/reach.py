"""Reaching as a library call: the end-effector targets and the planned CoG targets per tick.

A planner builds one :class:`Reach` from the robot and the controller's settings, gives it
the end effector's targets once (:meth:`Reach.plan`: :class:`~twmm_wbc.planning.ee_windows.EEWindow`
time windows holding a point, following a circle or a
:class:`~twmm_wbc.planning.trajectory.Trajectory`, in the world or the vehicle frame) with the
base's motion commands (speed and yaw rate, or nothing in pitch mode) and the start state, then each
tick asks :meth:`Reach.command` for
what to put into the controller: the end-effector target (for
:meth:`~twmm_wbc.control.ee_task.EETask.set_target`) and, with the CoG planned, the CoG targets with
their rates (for the :class:`~twmm_wbc.control.command.Command`);
:meth:`ReachTarget.apply` writes both.
:meth:`Reach.replan` changes the targets from a time on (a target that moved).

Why the CoG is planned: with the arm CoG held the end effector can only go where the arm
reaches without moving its CoG, a thin set (:mod:`twmm_wbc.planning.reach_plan`). The plan follows
the end effector's path in the vehicle frame: a world-frame window is seen from the base's
*nominal* motion (:func:`nominal_base`: the speed command through the velocity loop's rate
limit, integrated, the lean it takes to accelerate, the heading integrated from the yaw-rate
command), each window starting from the previous one's target
(:func:`~twmm_wbc.planning.ee_windows.window_start`). At run
time the target is built from the measured base, and its difference from the planned one
shifts the CoG target by the plan's sensitivity
(:meth:`~twmm_wbc.planning.reach_plan.ReachPlan.cog_at`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..control.config import STATION_KEEPING
from ..control.rotations import yaw_matrix
from ..control.velocity import VelocityGains
from ..errors import TwmmInputError
from ..robot.robot import Robot
from ..robot.state import State
from .ee_windows import (
    EEWindow,
    to_vehicle,
    to_vehicle_motion,
    to_world,
    to_world_motion,
    window_start,
)
from .nominal_base import (  # noqa: F401 (re-exported)
    NOMINAL_DT,
    Command1D,
    nominal_base,
    plan_lean_gain,
)
from .reach_plan import ReachPlan, plan_reach

__all__ = [
    "PLAN_SPAN_MAX",
    "EEWindow",
    "PlannedPath",
    "Reach",
    "ReachTarget",
    "nominal_base",
    "plan_lean_gain",
]

#: the longest span a CoG plan covers [s]: it is computed before the run, sample by sample
#: (about 0.4 ms of planning per 10 ms of plan on a 2-core machine, so 120 s plan in ~5 s)
PLAN_SPAN_MAX = 120.0


class PlannedPath:
    """The end effector's planned path across windows, seen from the nominal base, and the CoG
    plan along it (module docstring).

    Args:
        windows: the end-effector windows, in time order.
        robot: the controller's model. state: the state at ``t0``.
        gains: the controller's velocity-loop gains.
        v, w: the speed and yaw-rate commands (:func:`nominal_base`).
        t0: the time of ``state`` [s]; the plan covers ``t0`` to the last window's stop.

    Raises:
        TwmmInputError: a target the arm cannot reach while balanced
            (:func:`~twmm_wbc.planning.reach_plan.plan_reach`).
    """

    def __init__(self, windows: Sequence[EEWindow], robot: Robot, state: State,
                 gains: VelocityGains, v=None, w=None, t0: float = 0.0):  # fmt: skip
        self.windows = tuple(windows)
        self.robot = robot
        self.t0 = t0
        t_end = max(w.stop for w in self.windows) - t0
        if t_end > PLAN_SPAN_MAX:
            raise TwmmInputError(
                f"windows: a CoG plan covers its windows before the run, at most "
                f"{PLAN_SPAN_MAX:g} s from its start; these end {t_end:g} s after it (give "
                "the last window an earlier stop, or plan with cog=False)"
            )
        gain = plan_lean_gain(robot, state)
        self._t, self._pose, self._lean = nominal_base(state, t_end, gains, robot.gravity,
                                                       v=v, w=w, t0=t0, lean_gain=gain)  # fmt: skip
        self._p0 = robot.ee(state.chart(), state.rates()).pose.translation.copy()
        self._starts: dict[int, tuple] = {}
        #: the plan (:class:`~twmm_wbc.planning.reach_plan.ReachPlan`), its times from ``t0``
        self.plan: ReachPlan = plan_reach(robot, state.q, lambda u: self.path(t0 + u), t_end,
                                          lean=lambda u: self.lean(t0 + u))  # fmt: skip

    def _k(self, t: float) -> int:
        return min(round((t - self.t0) / (self._t[1] - self._t[0])), len(self._t) - 1)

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
            w, windows = self.windows[i], self.windows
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
        windows = self.windows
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
        return self.plan.cog_at(t - self.t0, ee_target, ee_rate)


# ---------------------------------------------------------------- the planner's object
@dataclass
class ReachTarget:
    """What :meth:`Reach.command` gives for one tick.

    Attributes:
        window: the index of the window t is in (-1: none; the end effector is then free).
        frame: the window's frame ("world" or "vehicle"; None outside a window).
        position, velocity, acceleration: the end-effector target in ``frame`` [m, m/s,
            m/s^2] (None outside a window).
        orientation, angular_velocity, angular_acceleration: its rotation (3 x 3) and rates
            [rad/s, rad/s^2] in ``frame`` (None without an orientation).
        vehicle, vehicle_rate: the target and its rate relative to the vehicle frame [m, m/s].
        cog, dcog, ddcog: the planned arm CoG target in the vehicle frame [m, m/s, m/s^2]
            (None without a CoG plan).
    """

    window: int = -1
    frame: str | None = None
    position: np.ndarray | None = None
    velocity: np.ndarray | None = None
    acceleration: np.ndarray | None = None
    orientation: np.ndarray | None = None
    angular_velocity: np.ndarray | None = None
    angular_acceleration: np.ndarray | None = None
    vehicle: np.ndarray | None = None
    vehicle_rate: np.ndarray | None = None
    cog: np.ndarray | None = None
    dcog: np.ndarray | None = None
    ddcog: np.ndarray | None = None

    def apply(self, cmd, ctrl) -> None:
        """Write the targets into the controller: the end-effector target into
        ``ctrl.ee_task`` (cleared outside a window) and the CoG targets of the rows the
        controller's CoG task reads (``ctrl.command_fields``) into ``cmd``.

        Args:
            cmd: the tick's :class:`~twmm_wbc.control.command.Command`.
            ctrl: the :class:`~twmm_wbc.control.controller.Controller`.
        """
        ee = ctrl.ee_task
        if ee is not None:
            if self.window < 0:
                if ee.active:
                    ee.clear_target()
            elif self.orientation is None:
                ee.set_target(self.position, self.velocity, self.acceleration, frame=self.frame)
            else:
                ee.set_target(self.position, self.velocity, self.acceleration, frame=self.frame,
                              orientation=self.orientation,
                              angular_velocity=self.angular_velocity,
                              angular_acceleration=self.angular_acceleration)  # fmt: skip
        if self.cog is not None:
            fields = ctrl.command_fields
            for i, a in enumerate("xyz"):
                if f"{a}_cog" in fields:
                    setattr(cmd, f"{a}_cog", float(self.cog[i]))
                    setattr(cmd, f"d{a}_cog", float(self.dcog[i]))
                    setattr(cmd, f"dd{a}_cog", float(self.ddcog[i]))


_KEEP = object()


class Reach:
    """Reaching for a planner: plan once, query the targets each tick, replan when the target
    moves (module docstring).

    Args:
        robot: the controller's model (with an end-effector frame).
        velocity: the controller's velocity-loop gains (its ``config.velocity``; the nominal
            base's speed profile and lean).

    Raises:
        TwmmInputError: a robot without an end-effector frame.
    """

    def __init__(self, robot: Robot, velocity: VelocityGains = STATION_KEEPING):
        if robot.ee_frame is None:
            raise TwmmInputError(f"robot: {robot.name} has no end-effector frame to reach with")
        self.robot = robot
        self.gains = velocity
        self.windows: tuple[EEWindow, ...] = ()
        #: the CoG plan (:class:`PlannedPath`; None: the CoG is not planned)
        self.planned: PlannedPath | None = None
        self._v = self._w = None
        self._window = -1
        self._start: tuple = (np.zeros(3), None, None)  # the window's start (p, v, a)
        self._rot_start = np.eye(3)  # the end effector's rotation at the start (its frame)
        self._last: tuple | None = None  # the last tick's target (p, v, a)

    @staticmethod
    def _windows(windows, t0: float) -> tuple[EEWindow, ...]:
        ws = (windows,) if isinstance(windows, EEWindow) else tuple(windows)
        if not ws or not all(isinstance(w, EEWindow) for w in ws):
            raise TwmmInputError("windows: one EEWindow or a sequence of them, at least one")
        if ws[0].start < t0 - 1e-9:
            raise TwmmInputError(f"windows[0].start: at or after {t0:g} s, got {ws[0].start:g}")
        for i in range(1, len(ws)):
            if ws[i].start < ws[i - 1].stop:
                raise TwmmInputError(f"windows[{i}].start: in time order and not overlapping: "
                                     f"{ws[i].start:g} s is before the previous window's stop "
                                     f"({ws[i - 1].stop:g} s)")  # fmt: skip
        return ws

    def plan(self, windows: EEWindow | Sequence[EEWindow], state: State, v=None, w=None,
             cog: bool = True, t: float = 0.0) -> ReachPlan | None:  # fmt: skip
        """Set the end effector's targets and plan the CoG along them.

        Args:
            windows: the targets, one :class:`EEWindow` or several in time order.
            state: the state at ``t`` (the measured one).
            v: the base's speed command [m/s]: a number, a scalar Trajectory or t -> value
                (None: pitch mode, the base stays).
            w: the yaw-rate command [rad/s], the same forms (None: 0).
            cog: plan the CoG targets (False: the end-effector targets only, the CoG held
                by the caller's command).
            t: the time of ``state`` [s].

        Returns:
            The CoG plan (None with ``cog`` False).

        Raises:
            TwmmInputError: bad windows or commands (named), or a target the arm cannot
                reach while balanced.
        """
        self.windows = self._windows(windows, t)
        self._v, self._w = v, w
        self._window, self._last = -1, None
        return self._plan_cog(self.windows, state, cog, t)

    def _plan_cog(self, windows, state: State, cog: bool, t: float) -> ReachPlan | None:
        self.planned = None
        if cog:
            self.planned = PlannedPath(windows, self.robot, state, self.gains, self._v,
                                       self._w, t)  # fmt: skip
        return None if self.planned is None else self.planned.plan

    def replan(self, t: float, state: State, windows: EEWindow | Sequence[EEWindow],
               v=_KEEP, w=_KEEP) -> ReachPlan | None:  # fmt: skip
        """Replace the targets from ``t`` on (a target that moved): the window ``t`` is in
        ends at ``t``, the new ones follow (one starting at ``t`` blends on from the current
        target, moving as it did), and the CoG is planned again from ``state``.

        Args:
            t: now [s]. state: the measured state at ``t``.
            windows: the new targets (starting at or after ``t``).
            v, w: new base commands (as in :meth:`plan`; left out: the same).

        Returns:
            The new CoG plan (None if the CoG is not planned).
        """
        new = self._windows(windows, t)
        kept = []
        for win in self.windows:
            if win.stop <= t:
                kept.append(win)
            elif win.start < t:
                kept.append(replace(win, stop=t))
        if v is not _KEEP:
            self._v = v
        if w is not _KEEP:
            self._w = w
        self.windows = (*kept, *new)
        return self._plan_cog(new, state, self.planned is not None, t)

    def command(self, t: float, state: State) -> ReachTarget:
        """The targets at t [s] from the measured ``state`` (:class:`ReachTarget`; write them
        with :meth:`ReachTarget.apply`). A window starts from where the end effector is, and
        moving on as the previous window's target did when it ends at this one's start."""
        windows = self.windows
        i = next((j for j, w in enumerate(windows) if w.start <= t < w.stop), -1)
        out = ReachTarget()
        if i < 0:
            self._window = -1
        else:
            self._window_target(t, state, i, out)
        if self.planned is not None:
            out.cog, out.dcog, out.ddcog = self.planned.targets(t, out.vehicle, out.vehicle_rate)
        return out

    def _window_target(self, t: float, state: State, i: int, out: ReachTarget) -> None:
        windows, win, R = self.windows, self.windows[i], self.robot.R
        pose = (state.x, state.y, state.psi)
        base_v = (state.v * math.cos(state.psi), state.v * math.sin(state.psi))
        motion = (
            lambda p, v, a: to_world_motion(pose, base_v, state.dpsi, R, p, v, a),
            lambda p, v, a: to_vehicle_motion(pose, base_v, state.dpsi, R, p, v, a),
        )
        if i != self._window:  # the window starts: where the end effector is now, moving
            # on as the previous target did when it ends here (window_start)
            pose_ee = self.robot.ee(state.chart(), state.rates()).pose
            p = pose_ee.translation.copy()
            self._rot_start = (yaw_matrix(state.psi) @ pose_ee.rotation if win.frame == "world"
                               else pose_ee.rotation.copy())  # fmt: skip
            prev = self._last if self._window == i - 1 else None
            start = window_start(windows, i, prev, motion) if i > 0 else None
            _, v0, a0 = start if start is not None else (None, None, None)
            self._start = (to_world(pose, R, p) if win.frame == "world" else p, v0, a0)
            self._window = i
        pos, vel, acc = self._last = win.target(t, *self._start)
        out.window, out.frame = i, win.frame
        out.position, out.velocity, out.acceleration = pos, vel, acc
        if win.orientation is not None:
            rot = win.rotation(t, self._rot_start)
            out.orientation, out.angular_velocity, out.angular_acceleration = rot
        if win.frame == "world":  # the target and its rate relative to the turning frame
            out.vehicle, out.vehicle_rate, _ = motion[1](pos, vel, acc)
        else:
            out.vehicle, out.vehicle_rate = pos, vel
