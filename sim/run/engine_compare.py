"""Sim-to-sim: another 3D plant (MuJoCo's) against the exact plant on the same torques.

:func:`record_exact` drives the exact plant (:class:`~twmm_wbc.sim.plant.exact.Plant3D`, rolling
without slip) with the 3D controller and keeps its torques, states and normal forces; :func:`replay`
plays those torques open loop on another plant from the same start and returns the largest
differences (:class:`Agreement`). docs/mujoco.md's tolerance study and the MuJoCo acceptance
tests are these two calls. :func:`speed_step` asks the controller for a step in speed on any
plant and records how the wheels slip (docs/mujoco.md's slip figure). :func:`rest_posture` is
the arm posture such runs start from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from twmm_wbc.control.command import Torques
from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.robot.params import TABLE4_POSTURE_DEG
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State

from ..plant.exact import Plant3D

__all__ = ["Agreement", "ExactRun", "record_exact", "replay", "rest_posture", "speed_step"]


def rest_posture(robot: Robot) -> np.ndarray:
    """A posture inside the limits [rad]: Table 4 for the paper's arm, else mid-range (each
    range cut at +-pi)."""
    if robot.n_arm == 3 and robot.name.endswith("twmm.urdf"):
        return np.radians(TABLE4_POSTURE_DEG)
    return 0.5 * (np.maximum(robot.lower, -np.pi) + np.minimum(robot.upper, np.pi))


@dataclass
class ExactRun:
    """A closed-loop run of the exact plant.

    Attributes:
        robot: the model. start: the initial state.
        torques: per step, the controller's (:class:`~twmm_wbc.control.command.Torques`) [N m].
        states: the state after each step. forces: per step (N_r, N_l) at its start [N].
    """

    robot: Robot
    start: State
    torques: list[Torques]
    states: list[State]
    forces: np.ndarray


@dataclass
class Agreement:
    """The largest differences of a replay from the exact run.

    Attributes:
        angles: of psi, q0, the wheel and arm angles [rad]. position: of the axle midpoint
            [m]. rates: of v, dpsi, dq0, dq [m/s, rad/s]. forces: of N_r, N_l from step
            ``settle`` on [N].
    """

    angles: float
    position: float
    rates: float
    forces: float


def record_exact(robot: Robot, steps: int = 500, v: float = 0.3, w: float = 0.2,
                 pitch_offset: float = math.radians(1.0)) -> ExactRun:  # fmt: skip
    """The exact plant (dt = 1 ms) driven by the 3D controller asked for ``v`` [m/s] and
    ``w`` [rad/s], from the rest posture, driving at them, the pitch ``pitch_offset`` [rad]
    off its static equilibrium, for ``steps`` steps."""
    q = rest_posture(robot)
    q0 = robot.static_equilibrium_pitch(q) + pitch_offset
    start = State(q0=q0, q=q, dq=np.zeros(robot.n_arm), v=v, dpsi=w)
    plant = Plant3D(robot, mu=None)
    plant.reset(start)
    ctrl = Controller(robot)
    ctrl.reset(start)
    torques, states, forces = [], [], []
    for _ in range(steps):
        tau = ctrl.step(plant.state, Command(v=v, w=w))
        torques.append(Torques.per_wheel(tau.tau_r, tau.tau_l, np.array(tau.tau_arm)))
        info = plant.step(torques[-1])
        states.append(plant.state)
        forces.append((info.contact.N_r, info.contact.N_l))
    return ExactRun(robot, start, torques, states, np.array(forces))


def replay(plant, run: ExactRun, settle: int = 5) -> Agreement:
    """Play ``run``'s torques open loop on ``plant`` (reset to its start; the same dt).

    Args:
        plant: a 3D plant (:class:`~twmm_wbc.sim.plant.mujoco_plant.MujocoPlant`). run: the exact
            run.
        settle: the steps after which the normal forces compare (a soft contact's settling).

    Returns:
        The largest differences over the run.
    """
    plant.reset(run.start)
    worst = np.zeros(4)
    for k, tau in enumerate(run.torques):
        info = plant.step(tau)
        got, want = plant.state, run.states[k]
        n = np.abs(np.array([info.contact.N_r, info.contact.N_l]) - run.forces[k])
        worst = np.maximum(worst, [np.max(np.abs(got.chart()[2:] - want.chart()[2:])),
                                   math.hypot(got.x - want.x, got.y - want.y),
                                   np.max(np.abs(got.rates() - want.rates())),
                                   np.max(n) if k >= settle else 0.0])  # fmt: skip
    return Agreement(*(float(v) for v in worst))


def speed_step(plant, v: float = 1.0, at: float = 0.5, duration: float = 4.0) -> dict:
    """The 3D controller, balanced at rest, asked for ``v`` [m/s] from ``at`` [s] (a step) on
    ``plant`` (one with ``wheel_rates`` and ``rolling_residual``: MuJoCo's), for ``duration``
    [s] or until it falls.

    Returns:
        Per tick before its step: ``t`` [s], ``v`` (the base's speed) and ``rim`` (R times the
        mean wheel rate) [m/s], ``slip`` (the contact points' largest sliding speed [m/s]),
        ``q0`` [rad]; and ``fallen``.
    """
    robot = plant.robot
    q = rest_posture(robot)
    start = State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm))
    plant.reset(start)
    ctrl = Controller(robot)
    ctrl.reset(start)
    rows = []
    for k in range(round(duration / plant.dt)):
        t = k * plant.dt
        s = plant.state
        rows.append((t, s.v, robot.R * float(np.mean(plant.wheel_rates())),
                     plant.rolling_residual(), s.q0))  # fmt: skip
        tau = ctrl.step(s, Command(v=v if t >= at else 0.0))
        plant.step(tau)
        if ctrl.fallen:
            break
    out: dict = dict(zip(("t", "v", "rim", "slip", "q0"), np.array(rows).T, strict=True))
    out["fallen"] = ctrl.fallen
    return out
