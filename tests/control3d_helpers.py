"""Closed-loop runs of the 3D controller on the exact Plant3D, shared by the 3D control tests.

The experiments mirror the planar ones (``sim/scenarios/exp1.toml``, ``exp2.toml``), shortened
to keep the suite fast: exp1-like moves the arm CoG x by a 48 mm half-sine at 0.1 Hz with the
pitch held at the static equilibrium; exp2-like tracks a 6 deg pitch sine at 0.1 Hz (one
period) about it with the arm's posture held.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from spatial_helpers import arm_posture, spatial_robot

from twmm_wbc.sim.plant3d import Plant3D
from twmm_wbc.spatial_controller import SpatialCommand, SpatialWholeBodyController
from twmm_wbc.spatial_model import SpatialRobot
from twmm_wbc.spatial_state import SpatialState

#: the log keys recorded per tick
KEYS = ("q0_cmd", "x_cog", "y_cog", "z_cog", "x_cog_cmd", "y_cog_cmd", "z_cog_cmd", "w_ref",
        "margin", "w_max")  # fmt: skip


@dataclass
class Run:
    """A closed-loop run's signals, one row per tick (t [s] and the state's names)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    v: np.ndarray
    dpsi: np.ndarray
    q0: np.ndarray
    N_r: np.ndarray
    N_l: np.ndarray
    log: dict[str, np.ndarray]
    fallen: bool
    contact_event: object
    N_static: float

    def after(self, t0: float) -> np.ndarray:
        """The mask of the ticks after ``t0`` [s]."""
        return self.t > t0

    def cog_error(self, rows: str = "xyz") -> np.ndarray:
        """|CoG - command| over the named rows per tick [m]."""
        sq = sum((self.log[f"{a}_cog"] - self.log[f"{a}_cog_cmd"]) ** 2 for a in rows)
        return np.sqrt(sq)


def robot_and_posture(name: str) -> tuple[SpatialRobot, np.ndarray]:
    """The robot ``name`` and the posture the tests start from (Table 4 for the paper's arm,
    mid-range for the others, the Panda's elbow bent at -1.5 rad inside its range)."""
    robot = spatial_robot(name)
    q = arm_posture(robot)
    if name == "panda":
        q[3] = -1.5
    return robot, q


def run(robot: SpatialRobot, state0: SpatialState, command: Callable[[float], SpatialCommand],
        duration: float, plant: Plant3D | None = None, **options) -> Run:  # fmt: skip
    """Run the controller with ``options`` on the exact plant from ``state0`` for
    ``duration`` [s] with the command ``command(t)``."""
    plant = plant or Plant3D(robot, mu=None)
    plant.reset(state0)
    ctrl = SpatialWholeBodyController(robot, **options)
    ctrl.reset(state0)
    n = round(duration / plant.dt)
    rows = np.empty((n, 9))
    logs = np.empty((n, len(KEYS)))
    for k in range(n):
        t = k * plant.dt
        s = plant.state
        tau = ctrl.step(s, command(t))
        info = plant.step(tau.tau_r, tau.tau_l, tau.tau_arm)
        if ctrl.fallen:
            rows, logs = rows[:k], logs[:k]
            break
        lg = ctrl.log()
        rows[k] = (t, s.x, s.y, s.psi, s.v, s.dpsi, s.q0, info.contact.N_r, info.contact.N_l)
        logs[k] = [lg[key] for key in KEYS]
    return Run(*rows.T, log=dict(zip(KEYS, logs.T, strict=True)), fallen=ctrl.fallen,
               contact_event=plant.contact_event,
               N_static=0.5 * robot.total_mass * robot.gravity)  # fmt: skip


def exp1_like(name: str, duration: float = 7.0, start: float = 1.0, **options) -> Run:
    """exp1 in 3D: the arm CoG x moves by a 48 mm half-sine at 0.1 Hz from ``start`` [s],
    the pitch held at the static equilibrium (pitch mode), y and z held."""
    robot, q = robot_and_posture(name)
    q0 = robot.static_equilibrium_pitch(q)
    state0 = SpatialState(q0=q0, q=q, dq=np.zeros(robot.n_arm))
    x0 = float(robot.arm_cog(state0.chart(), state0.rates()).pos[0])
    a, w = 0.048, 2.0 * math.pi * 0.1

    def command(t: float) -> SpatialCommand:
        if start <= t <= start + 5.0:
            s = t - start
            return SpatialCommand(q0=q0, x_cog=x0 + a * math.sin(w * s),
                                  dx_cog=a * w * math.cos(w * s),
                                  ddx_cog=-a * w * w * math.sin(w * s))  # fmt: skip
        return SpatialCommand(q0=q0, x_cog=x0)

    return run(robot, state0, command, duration, **options)


def exp2_like(name: str, duration: float = 12.0, start: float = 1.0, **options) -> Run:
    """exp2 in 3D: a 6 deg pitch sine at 0.1 Hz (one period from ``start`` [s]) about the
    static equilibrium, the arm's posture held (``arm_task="hold"``)."""
    robot, q = robot_and_posture(name)
    q0 = robot.static_equilibrium_pitch(q)
    state0 = SpatialState(q0=q0, q=q, dq=np.zeros(robot.n_arm))
    a, w = math.radians(6.0), 2.0 * math.pi * 0.1

    def command(t: float) -> SpatialCommand:
        if start <= t <= start + 10.0:
            s = t - start
            return SpatialCommand(q0=q0 + a * math.sin(w * s), dq0=a * w * math.cos(w * s),
                                  ddq0=-a * w * w * math.sin(w * s))  # fmt: skip
        return SpatialCommand(q0=q0)

    return run(robot, state0, command, duration, **{"arm_task": "hold", **options})


def figure_eight(name: str = "paper", v: float = 0.5, radius: float = 1.5, laps: float = 1.0,
                 **options) -> tuple[Run, Callable[[float], float]]:  # fmt: skip
    """A figure-eight at ``v`` [m/s] on two circles of ``radius`` [m] (w = +v / radius on the
    left one, -v / radius on the right), ``laps`` circles' worth centred on a crossing: from
    steady driving half-way round the left circle, through the crossing (where w switches) and
    on round the right one; the switches come once a circle as on the whole eight. The CoG is
    held. Returns the run and the commanded w(t)."""
    robot, q = robot_and_posture(name)
    q0 = robot.static_equilibrium_pitch(q)
    w0 = v / radius
    lap = 2.0 * math.pi / w0  # one circle [s]
    state0 = SpatialState(q0=q0, q=q, dq=np.zeros(robot.n_arm), v=v, dpsi=w0)

    def w_of(t: float) -> float:
        return w0 if int((t + 0.5 * lap) // lap) % 2 == 0 else -w0

    def command(t: float) -> SpatialCommand:
        return SpatialCommand(v=v, w=w_of(t))

    return run(robot, state0, command, laps * lap, **options), w_of
