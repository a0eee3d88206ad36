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

from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.control.rotations import rotation_log, yaw_matrix
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State
from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.plant.wrenches import ExternalWrench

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
        """|CoG - command| over the named rows the task holds per tick [m] (a row it does
        not hold logs a NaN command)."""
        sq = 0.0
        for a in rows:
            e = self.log[f"{a}_cog"] - self.log[f"{a}_cog_cmd"]
            sq = sq + np.where(np.isnan(self.log[f"{a}_cog_cmd"]), 0.0, e * e)
        return np.sqrt(sq)


def robot_and_posture(name: str) -> tuple[Robot, np.ndarray]:
    """The robot ``name`` and the posture the tests start from (Table 4 for the paper's arm,
    mid-range for the others, the Panda's elbow bent at -1.5 rad inside its range)."""
    robot = spatial_robot(name)
    q = arm_posture(robot)
    if name == "panda":
        q[3] = -1.5
    return robot, q


def run(robot: Robot, state0: State, command: Callable[[float], Command],
        duration: float, plant: Plant3D | None = None, **options) -> Run:  # fmt: skip
    """Run the controller with ``options`` on the exact plant from ``state0`` for
    ``duration`` [s] with the command ``command(t)``."""
    plant = plant or Plant3D(robot, mu=None)
    plant.reset(state0)
    ctrl = Controller(robot, **options)
    ctrl.reset(state0)
    n = round(duration / plant.dt)
    rows = np.empty((n, 9))
    logs = np.empty((n, len(KEYS)))
    for k in range(n):
        t = k * plant.dt
        s = plant.state
        tau = ctrl.step(s, command(t))
        info = plant.step(tau)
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
    state0 = State(q0=q0, q=q, dq=np.zeros(robot.n_arm))
    x0 = float(robot.arm_cog(state0.chart(), state0.rates()).pos[0])
    a, w = 0.048, 2.0 * math.pi * 0.1

    def command(t: float) -> Command:
        if start <= t <= start + 5.0:
            s = t - start
            return Command(q0=q0, x_cog=x0 + a * math.sin(w * s),
                                  dx_cog=a * w * math.cos(w * s),
                                  ddx_cog=-a * w * w * math.sin(w * s))  # fmt: skip
        return Command(q0=q0, x_cog=x0)

    return run(robot, state0, command, duration, **options)


def exp2_like(name: str, duration: float = 12.0, start: float = 1.0, **options) -> Run:
    """exp2 in 3D: a 6 deg pitch sine at 0.1 Hz (one period from ``start`` [s]) about the
    static equilibrium, the arm's posture held (``arm_task="hold"``)."""
    robot, q = robot_and_posture(name)
    q0 = robot.static_equilibrium_pitch(q)
    state0 = State(q0=q0, q=q, dq=np.zeros(robot.n_arm))
    a, w = math.radians(6.0), 2.0 * math.pi * 0.1

    def command(t: float) -> Command:
        if start <= t <= start + 10.0:
            s = t - start
            return Command(q0=q0 + a * math.sin(w * s), dq0=a * w * math.cos(w * s),
                                  ddq0=-a * w * w * math.sin(w * s))  # fmt: skip
        return Command(q0=q0)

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
    state0 = State(q0=q0, q=q, dq=np.zeros(robot.n_arm), v=v, dpsi=w0)

    def w_of(t: float) -> float:
        return w0 if int((t + 0.5 * lap) // lap) % 2 == 0 else -w0

    def command(t: float) -> Command:
        return Command(v=v, w=w_of(t))

    return run(robot, state0, command, laps * lap, **options), w_of


#: A posture of the Panda where its end effector moves freely in the CoG task's null space
#: (the smallest singular value of J_ee P_cog is 0.14 m/rad; at mid-range it is 2e-4).
PANDA_REACH = np.array([0.0, -0.78, -0.94, -2.71, 1.36, 0.95, 0.98])


def reach_while_driving(v: float = 0.5, radius: float = 1.5, duration: float = 6.0,
                        offset=(0.05, 0.03, -0.04), ramp: float = 1.0, push: float = 0.0,
                        **options) -> tuple[Run, np.ndarray, np.ndarray]:  # fmt: skip
    """The Panda drives a circle at ``v`` [m/s] (radius [m]; v = 0: stands still) holding
    its CoG, its end effector on a world-frame path: the point its start position plus
    ``offset`` [m] (in the vehicle frame, reached along a smooth ``ramp`` [s]) would trace
    on the planned circle; ``push`` [N]: a forward push on the body from 2 s for 0.2 s.
    Returns the run, the end-effector error per tick [m] and how far the end effector moved
    in the vehicle frame [m]."""
    robot = spatial_robot("panda")
    q = PANDA_REACH.copy()
    q0 = robot.static_equilibrium_pitch(q)
    w = v / radius
    state0 = State(q0=q0, q=q, dq=np.zeros(robot.n_arm), v=v, dpsi=w)
    p0 = robot.ee(state0.chart(), state0.rates()).pose.translation.copy()
    off = np.asarray(offset, dtype=float)

    def planned(t: float):
        """The planned path: base (x, y), heading, and the ee point in the vehicle frame with
        its vehicle-frame rates (the ramp)."""
        if t < ramp:  # smooth step 3 s^2 - 2 s^3
            s = t / ramp
            k, dk, ddk = 3 * s * s - 2 * s**3, (6 * s - 6 * s * s) / ramp, (6 - 12 * s) / ramp**2
        else:
            k, dk, ddk = 1.0, 0.0, 0.0
        p, dp, ddp = p0 + k * off, dk * off, ddk * off
        psi = w * t
        if w == 0.0:
            base, dbase, ddbase = np.array([v * t, 0.0]), np.array([v, 0.0]), np.zeros(2)
        else:
            base = np.array([radius * math.sin(psi), radius * (1.0 - math.cos(psi))])
            dbase = v * np.array([math.cos(psi), math.sin(psi)])
            ddbase = v * w * np.array([-math.sin(psi), math.cos(psi)])
        return base, dbase, ddbase, psi, p, dp, ddp

    def world_target(t: float):
        base, dbase, ddbase, psi, p, dp, ddp = planned(t)
        c, s = math.cos(psi), math.sin(psi)
        Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        om = np.array([0.0, 0.0, w])
        pw = np.append(base, robot.R) + Rz @ p
        vw = np.append(dbase, 0.0) + Rz @ (dp + np.cross(om, p))
        aw = np.append(ddbase, 0.0) + Rz @ (ddp + 2 * np.cross(om, dp)
                                            + np.cross(om, np.cross(om, p)))  # fmt: skip
        return pw, vw, aw

    holder = {}

    def command(t: float) -> Command:
        pw, vw, aw = world_target(t)
        holder["ctrl"].ee_task.set_target(pw, vw, aw, frame="world")
        return Command(v=v, w=w)

    plant = Plant3D(robot)
    if push:
        plant.add_force(ExternalWrench("body", (push, 0.0, 0.0), start=2.0, duration=0.2,
                                       point=(0.0, 0.0, 0.25)))  # fmt: skip
    r = closed_loop(robot, state0, command, duration, plant, holder, **options)
    moved = robot.ee(plant.c, plant.nu).pose.translation - p0
    return r, r.log["ee_err"], moved


def closed_loop(robot: Robot, state0: State,
                command: Callable[[float], Command], duration: float, plant: Plant3D,
                holder: dict, keys: tuple[str, ...] = ("ee_err",), **options) -> Run:  # fmt: skip
    """A run like :func:`run` whose ``command`` reaches the controller through
    ``holder["ctrl"]`` (to move its end-effector target), logging ``keys`` too."""
    plant.reset(state0)
    ctrl = Controller(robot, **options)
    ctrl.reset(state0)
    holder["ctrl"] = ctrl
    names = KEYS + keys
    n = round(duration / plant.dt)
    rows = np.empty((n, 9))
    logs = np.empty((n, len(names)))
    for k in range(n):
        t = k * plant.dt
        s = plant.state
        tau = ctrl.step(s, command(t))
        info = plant.step(tau)
        if ctrl.fallen:
            rows, logs = rows[:k], logs[:k]
            break
        lg = ctrl.log()
        rows[k] = (t, s.x, s.y, s.psi, s.v, s.dpsi, s.q0, info.contact.N_r, info.contact.N_l)
        logs[k] = [lg[key] for key in names]
    return Run(*rows.T, log=dict(zip(names, logs.T, strict=True)), fallen=ctrl.fallen,
               contact_event=plant.contact_event,
               N_static=0.5 * robot.total_mass * robot.gravity)  # fmt: skip


#: Postures with the tool axis pointing down (the Z1's tool x, the Panda's flange z), where a
#: turn of the gripper about the vertical is the last joint's roll: the arm has the joints for
#: the whole pose and the CoG at once.
Z1_DOWN = np.array([0.0, 1.5, -0.8, 0.9, 0.0, 0.0])
PANDA_DOWN = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.82, 0.785])


def turn_gripper(name: str, q: np.ndarray, v: float = 0.0, angle: float = math.radians(45.0),
                 start: float = 0.5, turn: float = 2.0, duration: float = 5.5,
                 **options) -> tuple[Run, np.ndarray, np.ndarray, float]:  # fmt: skip
    """The robot ``name`` from the posture ``q``, its CoG held, its end effector on a world
    pose: the start point (carried along at ``v`` [m/s] while the base drives straight at
    ``v``), the start rotation turned by ``angle`` [rad] about the world vertical over
    ``turn`` [s] from ``start`` [s] (a smooth step), both given as world targets.
    Returns the run, the position [m] and orientation [rad] errors per tick, and the angle
    [rad] the end effector turned about the world vertical by the end (from the plant's
    state)."""
    robot = spatial_robot(name)
    q0 = robot.static_equilibrium_pitch(q)
    state0 = State(q0=q0, q=q, dq=np.zeros(robot.n_arm), v=v)
    pose = robot.ee(state0.chart(), state0.rates()).pose
    p0, R0 = pose.translation.copy(), pose.rotation.copy()
    p0[2] += robot.R  # the vehicle frame's origin is on the axle
    holder = {}

    def command(t: float) -> Command:
        s = min(max((t - start) / turn, 0.0), 1.0)
        k, dk, ddk = 3 * s * s - 2 * s**3, (6 * s - 6 * s * s) / turn, (6 - 12 * s) / turn**2
        if not 0.0 < s < 1.0:
            dk = ddk = 0.0
        Rz = yaw_matrix(angle * k)  # the turn about the world vertical
        holder["ctrl"].ee_task.set_target(
            p0 + np.array((v * t, 0.0, 0.0)),
            (v, 0.0, 0.0),
            frame="world",
            orientation=Rz @ R0,
            angular_velocity=(0.0, 0.0, angle * dk),
            angular_acceleration=(0.0, 0.0, angle * ddk),
        )
        return Command(v=v, w=0.0)

    plant = Plant3D(robot)
    r = closed_loop(robot, state0, command, duration, plant, holder, ("ee_err", "ee_rot_err"),
                    **options)  # fmt: skip
    turned = np.empty(3)
    rotation_log(yaw_matrix(plant.c[2]) @ robot.ee(plant.c, plant.nu).pose.rotation @ R0.T, turned)
    return r, r.log["ee_err"], r.log["ee_rot_err"], float(turned[2])
