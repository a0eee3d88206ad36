"""The paper's experiments (section 4.2, DESIGN.md section 5) and the velocity-mode runs.

Each experiment is a function ``t -> Command`` plus a CoG command; :func:`run_experiment`
builds the plant, the controller and runs it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from twmm_wbc.controller import Command, WholeBodyController
from twmm_wbc.model import Robot, load_robot
from twmm_wbc.params import TABLE4_POSTURE_DEG
from twmm_wbc.state import PhysicalState

from .metrics import compute_metrics
from .plant import Plant
from .runner import RunLog, run_closed_loop
from .sensors import PitchSensor, SignalSpec

TABLE4_POSTURE = np.radians(TABLE4_POSTURE_DEG)


def windowed_sine(amplitude: float, freq_hz: float, start: float, stop: float):
    """f(t) = A sin(2 pi f (t - start)) on [start, stop), else 0; returns (f, df, ddf)."""
    w = 2.0 * math.pi * freq_hz

    def f(t: float) -> tuple[float, float, float]:
        if start <= t < stop:
            s, c = math.sin(w * (t - start)), math.cos(w * (t - start))
            return amplitude * s, amplitude * w * c, -amplitude * w * w * s
        return 0.0, 0.0, 0.0

    return f


def exp2_command():
    """Experiment 2: q0_cmd = 6 deg sin(0.2 pi (t - 3)) on 3 <= t < 18 s (eq. 56)."""
    f = windowed_sine(math.radians(6.0), 0.1, 3.0, 18.0)

    def command(t: float) -> Command:
        q, dq, ddq = f(t)
        return Command(q0=q, dq0=dq, ddq0=ddq)

    return command


def cog_sine_command(amplitude: float, robot: Robot | None = None, initial=None):
    """Experiments 1 and 3: x_cog_cmd = A sin(0.2 pi (t - 3)) on 3 <= t < 8 s (eq. 55, 57).

    z_cog_cmd holds the initial arm CoG height of the (true) robot.
    """
    robot = robot or load_robot()
    init = initial or PhysicalState(q=TABLE4_POSTURE.copy(), dq=np.zeros(3))
    z0 = float(robot.arm_cog(*robot.reduced(init)).pos[1])
    f = windowed_sine(amplitude, 0.1, 3.0, 8.0)

    def command(t: float) -> Command:
        x, dx, ddx = f(t)
        return Command(x_cog=x, dx_cog=dx, ddx_cog=ddx, z_cog=z0)

    return command


def exp1(**options) -> ExperimentResult:
    """Experiment 1: pitch held at 0, CoG x sine of 48 mm, exact model (12 s)."""
    return run_experiment(cog_sine_command(0.048), 12.0, arm_mode="cog", **options)


def exp3(**options) -> ExperimentResult:
    """Experiment 3: as exp1 with 35 mm, and the controller believes l0 = 0.09 m."""
    from twmm_wbc.model import robot_from_params
    from twmm_wbc.params import RobotParams

    plant_robot = load_robot()
    wrong = robot_from_params(RobotParams(l0=0.09))
    return run_experiment(
        cog_sine_command(0.035, plant_robot), 12.0, robot=wrong, plant_robot=plant_robot,
        arm_mode="cog", **options,
    )  # fmt: skip


def exp2(**options) -> ExperimentResult:
    """Experiment 2: 6 deg pitch sine, arm held at Table 4 (25 s)."""
    return run_experiment(exp2_command(), 25.0, **options)


def velocity_step_command(v: float = 0.5, start: float = 1.0, stop: float = 6.0):
    """Velocity mode: v_cmd = v on [start, stop), else 0 [m/s]."""

    def command(t: float) -> Command:
        return Command(v=v if start <= t < stop else 0.0)

    return command


@dataclass
class ExperimentResult:
    """A run's log and its metrics."""

    log: RunLog
    metrics: dict


def pitch_sensor(rate_hz: float | None, noise_deg: float = 0.0, seed: int = 0) -> PitchSensor:
    """The pitch sensor: sampled at ``rate_hz`` (None = 1 kHz) with white noise [deg]."""
    spec = SignalSpec(rate=rate_hz, noise=math.radians(noise_deg))
    return PitchSensor(q0=spec, dq0=SignalSpec(rate=rate_hz), seed=seed)


def run_experiment(
    command,
    duration: float,
    robot: Robot | None = None,
    plant_robot: Robot | None = None,
    sensor: PitchSensor | None = None,
    initial: PhysicalState | None = None,
    **controller_options,
) -> ExperimentResult:
    """Run a command on the exact plant with the Table-4 arm posture held."""
    robot = robot or load_robot()
    plant = Plant(plant_robot or robot)
    init = initial or PhysicalState(q=TABLE4_POSTURE.copy(), dq=np.zeros(3))
    ctrl = WholeBodyController(robot, **controller_options)
    log = run_closed_loop(plant, ctrl, init, duration, command, sensor=sensor)
    return ExperimentResult(log, compute_metrics(log))
