"""A scenario's run, set up: the one function from a scenario to its plant, driver (the controller
or a policy), initial state, sinks and result, for every robot and plant (:func:`setup_run`).

The steps are the same for every scenario; what a plant needs at a step is its entry of
:data:`PLANTS` (a :class:`PlantSetup`, by ``Scenario.kind``): the sagittal plant's
(:mod:`.sagittal_setup`) and the 3D plants' (:mod:`.plant3d_setup`). Controller options become
the scenario's ``[controller]`` keys first, for every robot, as the command line's flags do
(:func:`~twmm_wbc.sim.scenario.overrides.with_controller`).
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from twmm_wbc.control.config import ControllerConfig
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State
from twmm_wbc.validation import replace_fields

from ..plant.protocol import PlantBackend
from ..scenario.overrides import with_controller
from ..scenario.parse import Scenario
from ..scenario.tables import CONTROLLER_TABLE
from .driver import Driver
from .logio import TrajectoryWriter
from .plant3d_setup import PLANT3D
from .runner import KEEP_ROWS, RunLog, Sink, run
from .sagittal_setup import SAGITTAL
from .sensors import PitchSensor

__all__ = ["PLANTS", "PlantSetup", "RunSetup", "config_record", "scenario_config", "setup_run"]


class PlantSetup(Protocol):
    """What a plant's entry of :data:`PLANTS` does at each step of :func:`setup_run`.

    Attributes:
        policies: whether a policy ``(t, state) -> torques`` given to the run can drive it.
        controller_name: what run.json's ``policy`` calls the scenario's controller on it
            (:func:`~.record.run_record`).
        compile_time: how long numba takes to compile its run's kernels on a cold cache, for
            people (the progress line's "compiling the numba kernels, about ...").
        sweep_columns: the run columns ((name, kind), kind "int" | "float" | "bool" | "str")
            a sweep's rows have on it beside every plant's
            (:data:`~twmm_wbc.sim.sweep.run_point.RUN_COLUMNS`).
        sweep_metrics: the float metrics a sweep's rows have on it (run.json's ``metrics``
            and ``metrics.control``'s numbers, by name).
    """

    policies: bool
    controller_name: str
    compile_time: str
    sweep_columns: tuple[tuple[str, str], ...]
    sweep_metrics: tuple[str, ...]

    def plant(self, sc: Scenario) -> tuple[PlantBackend, object]:
        """The scenario's plant (its robot as built, payloads, disturbances) and its robot as
        the result has it (:attr:`RunSetup.robot`)."""

    def initial(self, sc: Scenario, plant: PlantBackend) -> State:
        """The run's initial state."""

    def controller_robot(self, sc: Scenario, plant: PlantBackend, robot):
        """The robot the controller believes (with the ``[model_errors]``; ``robot``: the
        plant's, as :meth:`plant` gave it)."""

    def config(self, sc: Scenario) -> ControllerConfig:
        """The configuration of the scenario's ``[controller]``."""

    def driver(self, sc: Scenario, plant: PlantBackend, robot, initial: State,
               sensor: PitchSensor, config: ControllerConfig | None) -> Driver:  # fmt: skip
        """The controller on ``robot`` (``config``; None: the scenario's) with its commands."""

    def policy_driver(self, sc: Scenario, plant: PlantBackend, policy) -> Driver:
        """A given policy, or (None) the scenario's own torques without a controller."""

    def columns(self, plant: PlantBackend, driver: Driver) -> list[str]:
        """The log's columns."""

    def sinks(self, sc: Scenario, plant: PlantBackend, driver: Driver, names) -> list[Sink]:
        """The metrics' sinks, the one :class:`~.metrics.MetricsAccumulator` first."""

    def weight(self, plant: PlantBackend) -> float | None:
        """The robot's weight at the start [N] (None: no ground forces to share it)."""

    def result(self, setup: RunSetup, log: RunLog):
        """The :class:`~.experiments.RunResult` of the run's log."""


#: the fields of :class:`~twmm_wbc.control.config.ControllerConfig` that no ``[controller]`` key
#: (:data:`~twmm_wbc.sim.scenario.tables.CONTROLLER_TABLE`, either plant's) sets: a run's options
#: of these names (``joint_upper``, ``inertial_rls``, ``fall_limit`` [rad], ...) change its
#: configuration (the ``[controller]`` table's, or the one given)
_FIELDS_ONLY = frozenset(f.name for f in dataclasses.fields(ControllerConfig)) - (
    CONTROLLER_TABLE)  # fmt: skip

#: each plant's entry, by ``Scenario.kind``: the sagittal plant, a 3D one (exact or MuJoCo)
PLANTS: dict[str, PlantSetup] = {"planar": SAGITTAL, "3d": PLANT3D}


@dataclass
class RunSetup:
    """A scenario's run, ready to run (:func:`setup_run`).

    Attributes:
        scenario: the scenario with the controller options given to the setup.
        plant: the plant. robot: the plant's robot as the result has it (the sagittal plant's
            as built, without the payload it carries; a 3D plant's own).
        driver: what gives each tick's torques (the controller with its sensor and commands,
            or a policy). initial: the initial state.
        names: the log's columns (those of trajectory.csv).
        sinks: the metrics' sinks (the one metrics accumulator first).
        weight: the robot's weight at the start [N] (None: the sagittal plant's).
        entry: the plant's entry of :data:`PLANTS`.
    """

    scenario: Scenario
    plant: PlantBackend
    robot: object
    driver: Driver
    initial: State
    names: list[str]
    sinks: list[Sink]
    weight: float | None
    entry: PlantSetup

    def run(self, progress: Callable[[float], None] | None = None,
            on_tick: Callable[[dict], None] | None = None,
            trajectory: str | Path | None = None, keep_rows: int | None = KEEP_ROWS):  # fmt: skip
        """Run it by the one runner (:func:`~.runner.run`); a :class:`~.experiments.RunResult`.

        Args:
            progress, on_tick, keep_rows: as :func:`~.runner.run`.
            trajectory: stream every row into this CSV file (:class:`~.logio.TrajectoryWriter`).
        """
        with contextlib.ExitStack() as stack:
            sinks = list(self.sinks)
            if trajectory is not None:
                sinks.append(stack.enter_context(TrajectoryWriter(trajectory, self.names)).write)
            log = run(self.plant, self.driver, self.initial, self.scenario.duration,
                      progress=progress, on_tick=on_tick, sinks=sinks,
                      keep_rows=keep_rows)  # fmt: skip
        return self.entry.result(self, log)


def setup_run(sc: Scenario, sensor: PitchSensor | None = None, policy=None,
              config: ControllerConfig | None = None, *, controller_robot: Robot | None = None,
              **controller_keys) -> RunSetup:  # fmt: skip
    """Set up a scenario's run, of any robot on any plant: the plant, the driver, the initial
    state, the log's columns and the metrics' sinks.

    Args:
        sc: the scenario.
        sensor: the controller's pitch sensor (None: the scenario's [sensors]).
        policy: torques ``(t, state) -> (tau_r, tau_l, tau_arm)`` instead of the scenario's
            (a 3D plant's; :data:`~.policy.Policy`). None: the scenario's controller, or its
            open-loop schedule.
        config: the controller's configuration instead of the ``[controller]`` table's
            (:func:`scenario_config` gives that one, to change with ``dataclasses.replace``;
            None: the table's).
        controller_robot: the robot the controller believes instead of the scenario's (the
            shipped robot with its ``[model_errors]``): a model of the same robot, changed as
            a study needs (e.g. :func:`~twmm_wbc.robot.identifiability.with_arm_mass`). None:
            the scenario's.
        **controller_keys: ``[controller]`` keys to set first (the same for every robot, as
            the command line's flags: ``balancer="pd"``, ``arm_task="cog-qp"``,
            ``estimator=None`` for ``"none"``; see
            :func:`~twmm_wbc.sim.scenario.overrides.with_controller`); a field of
            :class:`~twmm_wbc.control.config.ControllerConfig` that no key sets
            (``joint_upper``, ``inertial_rls``, ...) changes the configuration, on every
            robot.

    Raises:
        ScenarioError: the scenario does not fit its robot (a posture's length, a link), a
            key or value its ``[controller]`` cannot take (naming ``scenario.controller.<key>``).
        TwmmInputError: ``policy`` on the sagittal plant, controller keys on an open-loop
            schedule, ``config``, ``controller_robot`` or a configuration's field with a
            policy or an open-loop schedule, a ``controller_robot`` of another robot.
    """
    fields = {k: v for k, v in controller_keys.items() if k in _FIELDS_ONLY}
    sc = with_controller(sc, {k: v for k, v in controller_keys.items() if k not in fields})
    entry = PLANTS[sc.kind]
    if policy is not None and not entry.policies:
        raise TwmmInputError(f"run_scenario: policy: a {sc.kind} scenario runs its controller")
    given = "config" if config is not None else next(iter(fields), None)
    if controller_robot is not None:
        given = given or "controller_robot"
    if given is not None and (policy is not None or not sc.controlled):
        raise TwmmInputError(f"run_scenario: {given}: the run has no controller (a policy, or "
                             "an open-loop torque schedule)")  # fmt: skip
    if fields:
        config = replace_fields(config or entry.config(sc), fields, "controller option")
    plant, robot = entry.plant(sc)
    initial = entry.initial(sc, plant)
    if policy is None and sc.controlled:
        sensor = PitchSensor.of_scenario(sc) if sensor is None else sensor
        if controller_robot is None:
            believed = entry.controller_robot(sc, plant, robot)
        else:
            believed = _same_robot(controller_robot, robot)
        driver = entry.driver(sc, plant, believed, initial, sensor, config)
    else:
        driver = entry.policy_driver(sc, plant, policy)
    names = entry.columns(plant, driver)
    sinks = entry.sinks(sc, plant, driver, names)
    return RunSetup(sc, plant, robot, driver, initial, names, sinks, entry.weight(plant), entry)


def _same_robot(given, robot: Robot) -> Robot:
    """``given``, a model of the plant's ``robot`` (the same joints, by name), for the
    controller to believe."""
    if not isinstance(given, Robot):
        raise TwmmInputError(
            f"run_scenario: controller_robot: a twmm_wbc Robot, got {type(given).__name__}"
        )
    names, want = list(given.model.names), list(robot.model.names)
    if names != want:
        raise TwmmInputError(
            f"run_scenario: controller_robot: a model of the scenario's robot ({robot.name}: "
            f"joints {', '.join(want[1:])}), got joints {', '.join(names[1:])}"
        )
    return given


def scenario_config(sc: Scenario) -> ControllerConfig:
    """The controller configuration of a scenario's ``[controller]``, for every robot (what
    :func:`setup_run` builds the controller with, unless given another).

    Raises:
        TwmmInputError: an open-loop torque schedule (it has no controller).
    """
    if not sc.controlled:
        raise TwmmInputError("scenario: an open-loop torque schedule has no controller")
    return PLANTS[sc.kind].config(sc)


def config_record(config) -> dict:
    """A controller configuration for run.json (planar or 3D): every field, the gains as
    their fields, the parts by their registered name."""
    out = {f.name: getattr(config, f.name) for f in dataclasses.fields(config)}
    if hasattr(config, "part_names"):
        out.update(config.part_names())
    return {k: dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v for k, v in out.items()}
