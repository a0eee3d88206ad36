"""Runs of a scenario: :func:`run_scenario`, the one entry point for every robot and plant,
and its result (:class:`RunResult`); the paper's experiments (its section 4.2;
docs/experiments.md) and the velocity-mode runs.

Every scenario is set up by the same steps (:func:`~.setup.setup_run`: its plant's entry of
:data:`~.setup.PLANTS` does what differs) and run by the one runner; the result is one
:class:`RunResult`: the log, the metrics, the controller and what run.json says about it, the
plant's robot. Each experiment is a function ``t -> Command`` plus a CoG command;
:func:`run_experiment` builds the plant, the controller and runs it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from twmm_wbc.control.config import ControllerConfig
from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.deprecated import warn_renamed
from twmm_wbc.robot.loading import load_robot
from twmm_wbc.robot.params import TABLE4_POSTURE_DEG
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State

from ..plant.sagittal import Plant
from ..scenario.parse import Scenario, load_scenario
from .driver import ControllerDriver
from .metrics import MetricsAccumulator
from .runner import KEEP_ROWS, RunLog, estimator_columns, log_columns, run

# (their home was here: the sagittal plant's setup and the run.json record of a controller)
from .sagittal_setup import (  # noqa: F401
    build_robots,
    command_references,
    controller_options,
    controller_record,
    scenario_command,
)
from .sensors import PitchSensor, SignalSpec
from .setup import config_record, setup_run  # noqa: F401

TABLE4_POSTURE = np.radians(TABLE4_POSTURE_DEG)


def exp1(**options) -> RunResult:
    """Experiment 1 (built-in scenario ``exp1``): CoG x half-sine of 48 mm, pitch held at 0."""
    return run_scenario(load_scenario("exp1"), **options)


def exp2(**options) -> RunResult:
    """Experiment 2 (built-in scenario ``exp2``): 6 deg pitch sine, arm held at Table 4."""
    return run_scenario(load_scenario("exp2"), **options)


def exp3(**options) -> RunResult:
    """Experiment 3 (built-in scenario ``exp3``): as exp1 with 35 mm; the controller believes
    l0 = 0.09 m."""
    return run_scenario(load_scenario("exp3"), **options)


def run_scenario(sc: Scenario, sensor: PitchSensor | None = None, progress=None, on_tick=None,
                 trajectory: str | Path | None = None, keep_rows: int | None = KEEP_ROWS,
                 policy=None, config: ControllerConfig | None = None, *,
                 controller_robot: Robot | None = None,
                 **controller_keys) -> RunResult:  # fmt: skip
    """Run a validated scenario, of any robot, on its plant: the one entry point.

    The run is set up by :func:`~.setup.setup_run` (the same steps for every plant: a planar
    scenario, ``sc.kind == "planar"``, on the exact sagittal plant, a 3D one on its
    ``[plant] engine``) and run by the one runner; a :class:`RunResult` either way.

    Args:
        sc: the scenario.
        sensor: the pitch sensor (default: the scenario's [sensors], else exact).
        progress, on_tick: see :func:`~twmm_wbc.sim.run.runner.run`.
        trajectory: a CSV file to stream every row into as the run goes (see
            :class:`~twmm_wbc.sim.run.logio.TrajectoryWriter`); None: none.
        keep_rows: the most rows the result's log keeps in memory (None: all); the metrics
            always cover every row.
        policy: a 3D scenario's torques instead of its own (a
            :data:`~.policy.Policy`; None: the scenario's controller, or its open-loop
            schedule); a planar scenario takes none.
        config: the controller's configuration instead of the scenario's ``[controller]``
            (:func:`~.setup.scenario_config` gives that one; None: the scenario's).
        controller_robot: the robot the controller believes instead of the scenario's (a
            model of the same robot; see :func:`~.setup.setup_run`). None: the scenario's.
        **controller_keys: ``[controller]`` keys of the scenario to set, the same for every
            robot (as ``twmm run``'s flags set them): ``balancer="pd"``,
            ``arm_task="cog-qp"``, ``estimator=None`` (``"none"``), ... (see
            :func:`~twmm_wbc.sim.scenario.overrides.with_controller`).

    Raises:
        ScenarioError: the scenario does not fit its robot (a posture's length, a link), a
            controller key its plant does not take or a value not allowed (naming
            ``scenario.controller.<key>``).
        TwmmInputError: ``policy`` with a planar scenario, controller keys with an open-loop
            torque schedule, ``config`` or ``controller_robot`` without a controller, a
            ``controller_robot`` of another robot.
    """
    setup = setup_run(sc, sensor, policy, config, controller_robot=controller_robot,
                      **controller_keys)  # fmt: skip
    return setup.run(progress=progress, on_tick=on_tick, trajectory=trajectory, keep_rows=keep_rows)


def velocity_step_command(v: float = 0.5, start: float = 1.0, stop: float = 6.0):
    """Velocity mode: v_cmd = v on [start, stop), else 0 [m/s]."""

    def command(t: float) -> Command:
        return Command(v=v if start <= t < stop else 0.0)

    return command


@dataclass
class RunResult:
    """A run of a scenario, of any robot (:func:`run_scenario`).

    Attributes:
        log: the :class:`~twmm_wbc.sim.run.runner.RunLog` (its in-memory columns, how it ended).
        metrics: the one metrics record (:func:`~twmm_wbc.sim.run.metrics.compute_metrics`'s
            keys, over every row; a controlled 3D run's tracking figures in ``control``).
        controller: the controller that ran (None: an open-loop schedule or a given policy
            without one).
        robot: the plant's robot (a :class:`~twmm_wbc.robot.robot.Robot`, on every plant).
        mu: the ground's friction coefficient (None: the sagittal plant has none).
        columns: the log's column names (those of trajectory.csv).
        controller_record: what run.json says about the controller (None: there is none).
    """

    log: RunLog
    metrics: dict
    controller: Controller | None = None
    robot: object = None
    mu: float | None = None
    columns: list[str] = field(default_factory=list)
    controller_record: dict | None = None

    @property
    def plant_robot(self):
        """Deprecated (removed after 0.3): :attr:`robot`, the plant's robot of every run."""
        warn_renamed(
            "sim.experiments.ExperimentResult.plant_robot", "sim.run.experiments.RunResult.robot"
        )
        return self.robot


def __getattr__(name: str):
    """The deprecated ``ExperimentResult`` (now :class:`RunResult`, one result for every
    robot), with a :class:`DeprecationWarning`."""
    if name == "ExperimentResult":
        warn_renamed("sim.experiments.ExperimentResult", "sim.run.experiments.RunResult")
        return RunResult
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
    initial: State | None = None,
    **options,
) -> RunResult:
    """Run a command on the exact sagittal plant with the Table-4 arm posture held.

    Args:
        command: ``t -> Command``. duration: [s].
        robot: the controller's robot (default: the shipped one), driven through its sagittal
            view; plant_robot: the plant's (default: ``robot``).
        sensor: the pitch sensor (None: exact). initial: the initial state (None: at rest,
            the Table-4 posture).
        **options: the controller's, :class:`~twmm_wbc.control.config.ControllerConfig` fields.
    """
    robot = load_robot() if robot is None else robot
    plant_robot = robot if plant_robot is None else plant_robot
    plant = Plant(plant_robot)
    init = initial or State.planar(q=TABLE4_POSTURE.copy(), dq=np.zeros(3))
    ctrl = Controller(robot, sagittal=True, **options)
    names = log_columns(plant.robot.n_arm, estimator_columns(ctrl))
    metrics = MetricsAccumulator(names)
    log = run(plant, ControllerDriver(ctrl, command, sensor), init, duration, sinks=[metrics])
    return RunResult(log, metrics.result(log), ctrl, plant_robot, columns=names)
