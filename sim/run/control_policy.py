"""The 3D whole-body controller as a :data:`~.policy.Policy`, and the metrics of its runs.

:class:`ControlPolicy3D` wraps :class:`~twmm_wbc.Controller` and a controlled
3D scenario's commands (:class:`~twmm_wbc.sim.scenario.controlled.Control3D`): each tick it
evaluates the command signals at t, moves the end-effector target of the window t is in (with the
CoG
targets planned along the windows: :class:`~twmm_wbc.planning.reach.Reach`), steps the
controller and keeps the log values worth having as the extra trajectory columns
:attr:`ControlPolicy3D.extra_columns` (:func:`~.policy.log_columns3d`). :class:`ControlMetrics3D`
gathers the tracking figures from the streamed rows.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Sequence

import numpy as np

from twmm_wbc.control.config import ControllerConfig
from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.planning.ee_windows import to_world
from twmm_wbc.planning.reach import Reach, ReachTarget
from twmm_wbc.planning.waypoints import WaypointFollower, closest_approach
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State

from ..scenario.controlled import Control3D, reads_cog
from ..scenario.signals import ABOUT_EQUILIBRIUM, ABOUT_START
from .driver import FIRST_TICKS
from .sensors import PitchSensor, SpeedSensor

__all__ = [
    "CONTROL_COLUMNS",
    "EE_COLUMNS",
    "SPEED_COLUMNS",
    "TRACTION_COLUMNS",
    "ControlMetrics3D",
    "ControlPolicy3D",
]

_clock = time.perf_counter

#: the controller's columns: the commands (v_cmd NaN in pitch mode), the pitch command, the
#: heading loop's reference, the lateral margin, the arm CoG and its command (vehicle frame)
CONTROL_COLUMNS = ("v_cmd", "w_cmd", "q0_cmd", "w_ref", "margin", "x_cog", "y_cog", "z_cog",
                   "x_cog_cmd", "y_cog_cmd", "z_cog_cmd")  # fmt: skip
#: with end-effector windows: the window's index (-1: none), the end effector and its target
#: in the world frame [m] (NaN outside a window), the controller's position error [m] and
#: orientation error [rad] (NaN in a window without an orientation)
#: with a measured base speed ([sensors.v]): the speed the controller read, the encoders'
#: speed [m/s] and whether the estimator distrusted the encoders (1) or not (0)
SPEED_COLUMNS = ("v_meas", "v_enc", "slip_flag")
#: with the traction cap ([controller] traction_mu): the wheels it limited this tick (0, 1,
#: 2) and the normal forces it assumed [N]
TRACTION_COLUMNS = ("traction_limited", "n_est_r", "n_est_l")
EE_COLUMNS = ("ee_window", "ee_x", "ee_y", "ee_z", "ee_x_ref", "ee_y_ref", "ee_z_ref", "ee_err",
              "ee_rot_err")  # fmt: skip
#: the controller's log entries behind CONTROL_COLUMNS (all but v_cmd, the command's) and the
#: end-effector errors of EE_COLUMNS
_LOGGED = CONTROL_COLUMNS[1:]
_EE_LOGGED = ("ee_err", "ee_rot_err")


class ControlPolicy3D:
    """A controlled 3D scenario's closed loop as a policy ``(t, state) -> torques``.

    The controller is reset with the first state it is called with (the run's initial one).

    Args:
        control: the scenario's controlled form. robot: the controller's model (the plant's).
        dt: the tick [s]. fall_limit: [rad].
        sensor: what the controller measures of each state (None: the state as it is).
        speed: the base speed it reads (:class:`~.sensors.SpeedSensor`: the encoders, fused
            with an accelerometer by :class:`~twmm_wbc.control.traction.SpeedEstimator`; None: the
            true speed), in place of the state's ``v`` before the controller's step.
        config: the controller's configuration (None: the scenario's,
            ``control.config(dt, fall_limit)``).

    Attributes:
        config: the configuration the controller was built with.
        controller_time, first_ticks_time: wall time in the controller's step [s], all calls
            and the first :data:`~.driver.FIRST_TICKS` (as a planar run's driver times it).
        calls: the steps made.
    """

    def __init__(self, control: Control3D, robot: Robot, dt: float, fall_limit: float,
                 sensor: PitchSensor | None = None, speed: SpeedSensor | None = None,
                 config: ControllerConfig | None = None):  # fmt: skip
        self.control = control
        self.sensor = sensor
        self.speed = speed
        self.robot = robot
        self.config = control.config(dt, fall_limit) if config is None else config
        self.ctrl = Controller(robot, self.config)
        self._terms = self.ctrl.parts()["terms"]  # the tick's model terms (the end effector's)
        self.extra_columns: tuple[str, ...] = CONTROL_COLUMNS + (EE_COLUMNS if control.ee else ())
        self._speed_at = len(self.extra_columns)  # the speed columns' index
        if speed is not None:
            self.extra_columns += SPEED_COLUMNS
        self._traction_at = len(self.extra_columns)  # the traction cap's columns' index
        if self.ctrl.traction is not None:
            self.extra_columns += TRACTION_COLUMNS
        self.values = np.full(len(self.extra_columns), math.nan)
        #: the controller's log entries the columns take, read in place (no dict a tick)
        self._logged = self.values[1 : len(CONTROL_COLUMNS)]
        self._traction_logged = self.values[self._traction_at : self._traction_at + 3]
        self._ee_logged = np.full(2, math.nan)  # ee_err, ee_rot_err
        self._ready = False
        self.controller_time = self.first_ticks_time = 0.0
        self.calls = 0
        self.cog0 = np.zeros(3)
        self.q0_eq = 0.0
        self._q0_offset = 0.0  # the pitch target's reference [rad], set at reset
        self._cog_offset = [0.0, 0.0, 0.0]  # the CoG targets' references [m]
        #: the end-effector windows' targets and the CoG plan (with windows), made at reset
        self.reach = Reach(robot, self.ctrl.config.velocity) if control.ee else None
        self._target = ReachTarget()
        self.follower = None  # the base's waypoint follower (with [commands] waypoints)
        if control.waypoints:
            self.follower = WaypointFollower(control.waypoints, dt, control.waypoint_gains)

    def traction_record(self) -> dict:
        """What the run's controller knew of traction: ``speed_source`` (the base speed it
        read, :data:`~.sensors.SPEED_SOURCES`), ``slip_ticks`` (the ticks the speed estimator
        distrusted the encoders; None without one), ``traction_limited_ticks`` (the ticks the
        traction cap limited a wheel; None without the cap)."""
        speed, cap = self.speed, self.ctrl.traction
        est = None if speed is None else speed.estimator
        return {
            "speed_source": "truth" if speed is None else speed.source,
            "slip_ticks": None if est is None else est.slip_ticks,
            "traction_limited_ticks": None if cap is None else cap.limited_ticks,
        }

    @property
    def planned(self):
        """The CoG plan (:class:`~twmm_wbc.planning.reach.PlannedPath`; None unless cog_targets =
        "plan")."""
        return None if self.reach is None else self.reach.planned

    def _reset(self, state: State) -> None:
        r, k = self.robot, self.control
        self.ctrl.reset(state)
        self.controller_time = self.first_ticks_time = 0.0
        self.calls = 0
        if self.sensor is not None:  # a held sample is not a frozen sensor
            self.ctrl.guard.expect_hold(self.sensor.hold_ticks)
        self.cog0 = r.arm_cog(state.chart(), state.rates()).pos.copy()
        self.q0_eq = r.static_equilibrium_pitch(state.q)
        # what each relative target (``about``) is measured from
        self._q0_offset = (
            0.0
            if k.q0 is None
            else k.q0.offset({ABOUT_START: state.q0, ABOUT_EQUILIBRIUM: self.q0_eq})
        )
        self._cog_offset = [0.0 if k.cog[a] is None else k.cog[a].offset(
            {ABOUT_START: float(self.cog0[i])}) for i, a in enumerate("xyz")]  # fmt: skip
        if self.follower is not None:
            self.follower.reset(state.v, state.dpsi)
        if self.reach is not None:
            plan = k.settings.get("cog_targets") == "plan"
            self.reach.plan(k.ee, state, v=k.v, w=k.w, cog=plan)
        self._ready = True

    def _command(self, t: float) -> Command:
        k = self.control
        cmd = Command(w=k.w(t)[0])
        if k.v is not None:
            cmd.v = k.v(t)[0]
        else:
            q0, dq0, ddq0 = k.q0(t)
            cmd.q0, cmd.dq0, cmd.ddq0 = q0 + self._q0_offset, dq0, ddq0
        self._target.apply(cmd, self.ctrl)
        if self._target.cog is not None:
            return cmd
        for i, a in enumerate("xyz"):
            sig = k.cog[a]
            if sig is not None:
                val, rate, acc = sig(t)
                setattr(cmd, f"{a}_cog", float(val + self._cog_offset[i]))
                setattr(cmd, f"d{a}_cog", rate)
                setattr(cmd, f"dd{a}_cog", acc)
        return cmd

    def __call__(self, t: float, state: State) -> tuple[float, float, np.ndarray]:
        true = state
        if self.sensor is not None:
            if not self._ready:
                self.sensor.reset()
            state = self.sensor.measure(t, state)
        if self.speed is not None:
            if not self._ready:
                self.speed.reset()
            if state is true:
                state = copy.copy(true)
            state.v = self.speed.measure(true)
        if not self._ready:
            self._reset(state)
        if self.reach is not None:  # the base pose as odometry gives it (the sensor's
            # faults are in the pitch: a NaN sample must not reach the targets)
            self._target = self.reach.command(t, true)
        window = self._target.window
        cmd = self._command(t)
        if self.follower is not None:
            cmd.v, cmd.w = self.follower.update(state.x, state.y, state.psi)
        t0 = _clock()
        tau = self.ctrl.step(state, cmd)
        elapsed = self.controller_time = self.controller_time + (_clock() - t0)
        self.calls += 1
        if self.calls == FIRST_TICKS:
            self.first_ticks_time = elapsed
        out = self.values
        out[0] = math.nan if cmd.v is None else cmd.v
        self.ctrl.log_values(_LOGGED, self._logged)
        if self.control.ee:
            out[11] = window
            if window >= 0 and not self.ctrl.fallen:
                win = self.control.ee[window]
                pose = (state.x, state.y, state.psi)
                actual = to_world(pose, self.robot.R, self._terms.ee_pos)
                ref = self._target.position
                if win.frame == "vehicle":
                    ref = to_world(pose, self.robot.R, ref)
                out[12:15], out[15:18] = actual, ref
                err = self._ee_logged
                self.ctrl.log_values(_EE_LOGGED, err)
                out[18] = err[0]
                out[19] = math.nan if win.orientation is None else err[1]
            else:
                out[12:] = math.nan
        if self.speed is not None:
            k = self._speed_at
            out[k : k + 3] = (state.v, self.speed.v_enc, float(self.speed.slipping))
        if self.ctrl.traction is not None:
            self.ctrl.log_values(TRACTION_COLUMNS, self._traction_logged)
        return tau.tau_r, tau.tau_l, tau.tau_arm


class ControlMetrics3D:
    """A sink of a controlled 3D run's tracking figures, as its rows stream by.

    Args:
        names: the log's columns (with :attr:`ControlPolicy3D.extra_columns`).
        control: the scenario's controlled form (its windows).
        n_static: each wheel's static normal force, half the robot's weight [N].
        after: the start of the speed and heading-rate figures [s] (the first second is the
            start-up).
        q0_eq: the static-equilibrium pitch of the initial posture [rad] (the waypoint
            figures' pitch deviation is from it).
    """

    def __init__(self, names: Sequence[str], control: Control3D, n_static: float,
                 after: float = 1.0, q0_eq: float = 0.0):  # fmt: skip
        self.col = {n: i for i, n in enumerate(names)}
        self.control = control
        self.n_static = n_static
        self.after = after
        self.sq = {"w": 0.0, "v": 0.0, "cog": 0.0}
        self.count = {"w": 0, "v": 0, "cog": 0}
        self.max_pitch = 0.0
        self.min_n = math.inf
        self.ee_sq = [0.0] * len(control.ee)
        self.ee_n = [0] * len(control.ee)
        self.ee_max = [0.0] * len(control.ee)
        self.rot_sq = [0.0] * len(control.ee)
        self.rot_max = [0.0] * len(control.ee)
        self.q0_eq = q0_eq
        self.wp_closest = np.full(len(control.waypoints), math.inf)
        self.wp_final = math.nan
        self.wp_pitch = 0.0

    def _add(self, key: str, err: np.ndarray) -> None:
        err = err[np.isfinite(err)]
        self.sq[key] += float(np.sum(err * err))
        self.count[key] += err.size

    def __call__(self, block: np.ndarray) -> None:
        c = self.col
        t = block[:, c["t"]]
        late = block[t > self.after]
        self._add("w", late[:, c["dpsi"]] - late[:, c["w_cmd"]])
        if self.control.v is not None:
            self._add("v", late[:, c["v"]] - late[:, c["v_cmd"]])
        dq = np.abs(block[:, c["q0"]] - block[:, c["q0_cmd"]])
        dq = dq[np.isfinite(dq)]
        if dq.size:
            self.max_pitch = max(self.max_pitch, float(np.max(dq)))
        self.min_n = min(self.min_n, float(np.min(block[:, [c["N_r"], c["N_l"]]])))
        if reads_cog(self.control.settings["arm_task"]):
            sq = np.zeros(len(block))
            for a in "xyz":
                e = block[:, c[f"{a}_cog"]] - block[:, c[f"{a}_cog_cmd"]]
                sq += np.where(np.isfinite(e), e * e, 0.0)
            self._add("cog", np.sqrt(sq))
        if self.control.waypoints and len(block):
            self._waypoints(block)
        if self.control.ee:
            win, err = block[:, c["ee_window"]], block[:, c["ee_err"]]
            rot = block[:, c["ee_rot_err"]]
            for i, w in enumerate(self.control.ee):
                ok = (win == i) & (t >= w.settled) & np.isfinite(err)
                e = err[ok]
                self.ee_sq[i] += float(np.sum(e * e))
                self.ee_n[i] += e.size
                if e.size:
                    self.ee_max[i] = max(self.ee_max[i], float(np.max(e)))
                    if w.orientation is not None:
                        r = rot[ok]
                        self.rot_sq[i] += float(np.sum(r * r))
                        self.rot_max[i] = max(self.rot_max[i], float(np.max(r)))

    def _waypoints(self, block: np.ndarray) -> None:
        """The closest approach to each waypoint, the last distance to the last one and the
        pitch's deviation from equilibrium, so far."""
        c, pts = self.col, self.control.waypoints
        x, y = block[:, c["x"]], block[:, c["y"]]
        self.wp_closest = np.minimum(self.wp_closest, closest_approach(pts, x, y))
        self.wp_final = math.hypot(x[-1] - pts[-1][0], y[-1] - pts[-1][1])
        dev = np.abs(block[:, c["q0"]] - self.q0_eq)
        self.wp_pitch = max(self.wp_pitch, float(np.max(dev)))

    def _rms(self, key: str) -> float | None:
        n = self.count[key]
        return math.sqrt(self.sq[key] / n) if n else None

    def result(self) -> dict:
        """The figures: w_err_rms [rad/s] and v_err_rms [m/s] (after ``after``; v None in
        pitch mode), pitch_err_max_deg (max |q0 - q0_cmd|), N_min_share_of_static,
        cog_err_rms_mm (None with the posture hold), and per end-effector window its start,
        stop, frame, settled (the blend's end [s]) and the error's RMS and max from then [mm]
        (None if the run ended before), and the orientation error's rot_err_rms_deg and
        rot_err_max_deg (None without an orientation); with waypoints, ``waypoints``: each
        one's closest approach closest_mm, the final distance to the last one final_mm and the
        pitch's largest deviation from the initial posture's static equilibrium
        pitch_dev_max_deg."""
        ee = []
        for i, w in enumerate(self.control.ee):
            n = self.ee_n[i]
            rot = n and w.orientation is not None
            ee.append({"start": w.start, "stop": w.stop, "frame": w.frame, "settled": w.settled,
                       "err_rms_mm": 1e3 * math.sqrt(self.ee_sq[i] / n) if n else None,
                       "err_max_mm": 1e3 * self.ee_max[i] if n else None,
                       "rot_err_rms_deg": (math.degrees(math.sqrt(self.rot_sq[i] / n))
                                           if rot else None),
                       "rot_err_max_deg": (math.degrees(self.rot_max[i])
                                           if rot else None)})  # fmt: skip
        cog = self._rms("cog")
        out = {
            "mode": self.control.mode,
            "after_s": self.after,
            "w_err_rms": self._rms("w"),
            "v_err_rms": self._rms("v"),
            "pitch_err_max_deg": math.degrees(self.max_pitch),
            "N_min_share_of_static": self.min_n / self.n_static,
            "cog_err_rms_mm": None if cog is None else 1e3 * cog,
            "ee_windows": ee,
        }
        if self.control.waypoints:
            out["waypoints"] = {
                "points": [list(p) for p in self.control.waypoints],
                "closest_mm": [1e3 * float(d) for d in self.wp_closest],
                "final_mm": 1e3 * self.wp_final,
                "pitch_dev_max_deg": math.degrees(self.wp_pitch),
            }
        return out
