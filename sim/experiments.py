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
