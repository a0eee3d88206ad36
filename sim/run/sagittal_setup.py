"""The sagittal plant's entry of the run setup (:data:`~.setup.PLANTS`): what a scenario on the
paper robot's exact sagittal plant (``Scenario.kind == "planar"``) is built of, the steps of
:func:`~.setup.setup_run` for it.

The plant is the shipped robot with the scenario's ``[plant]`` parameters, the controller's model
the shipped robot with its ``[model_errors]`` (:func:`build_robots`: both
:class:`~twmm_wbc.robot.robot.Robot` objects, the plant's reduced model the first's ``planar``); the
controller, driven through its sagittal view (``sagittal=True``, which the sagittal plant implies),
is driven by a :class:`~.driver.ControllerDriver` with the scenario's commands
(:func:`scenario_command`, their relative targets measured by :func:`command_references`).
"""

from __future__ import annotations

import math

import numpy as np

from twmm_wbc.control.command import Command
from twmm_wbc.control.config import ControllerConfig
from twmm_wbc.control.controller import Controller
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.loading import load_robot, robot_from_params
from twmm_wbc.robot.params import RobotParams
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State

from ..plant.payloads import PayloadEvent
from ..plant.sagittal import ExternalForce, Plant
from ..plant.sagittal_model import PlanarRobot, sagittal_model
from ..scenario.parse import ESTIMATOR_OFF, MODEL_ERROR_KEYS, Scenario, ScenarioError
from ..scenario.signals import ABOUT_EQUILIBRIUM, ABOUT_START
from .driver import ControllerDriver, estimator_columns
from .log_schema import log_columns
from .metrics import MetricsAccumulator

__all__ = ["SAGITTAL", "build_robots", "command_references", "controller_options",
           "controller_record", "scenario_command"]  # fmt: skip


def controller_options(sc: Scenario) -> dict:
    """Controller options of a scenario's [controller] table (the same names, but
    ``fall_limit_deg`` becomes ``fall_limit`` in rad and ``estimator = "none"`` None), with
    ``sagittal=True``: the sagittal plant's controller drives the robot through its sagittal
    view."""
    c = sc.controller
    options = {k: v for k, v in c.items() if k != "fall_limit_deg"}
    options["fall_limit"] = math.radians(c["fall_limit_deg"])
    if options.get("estimator") == ESTIMATOR_OFF:
        options["estimator"] = None
    options["dt"] = sc.dt
    options["sagittal"] = True
    return options


def command_references(robot: Robot | PlanarRobot, init: State) -> dict[str, dict[str, float]]:
    """What a relative target (``about``) of a planar scenario is measured from, per command:
    ``q0``: the initial pitch (``"start"``) and the static-equilibrium pitch of the initial arm
    posture (``"equilibrium"``) [rad]; ``x_cog``, ``z_cog``: the arm CoG at t = 0 in the
    vehicle frame [m] (``"start"``), by ``robot``'s model (the controller's; its planar
    model's figures).

    Args:
        robot: the model the targets are meant in; init: the run's initial state.
    """
    if isinstance(robot, Robot):
        robot = sagittal_model(robot)
    cog = robot.arm_cog(*init.reduced(robot.R)).pos
    pitch = {ABOUT_START: init.q0, ABOUT_EQUILIBRIUM: robot.static_equilibrium_pitch(init.q)}
    return {"q0": pitch, "x_cog": {ABOUT_START: float(cog[0])},
            "z_cog": {ABOUT_START: float(cog[1])}}  # fmt: skip


def scenario_command(sc: Scenario, references: dict[str, dict[str, float]] | None = None):
    """The per-tick command function of a scenario.

    Args:
        sc: the scenario; references: :func:`command_references` of the run (needed when a
            target has ``about``; None: every target absolute).

    Raises:
        ScenarioError: a relative target without ``references``.
    """
    cmds = sc.commands
    refs = references or {}
    q0 = cmds.get("q0")
    v = cmds.get("v")
    xs, zs = cmds.get("x_cog"), cmds.get("z_cog")
    x_sig = None if xs is None or xs.kind == "hold" else xs
    z_sig = None if zs is None or zs.kind == "hold" else zs
    q_off, x_off, z_off = (0.0 if s is None else s.offset(refs.get(k, {}))
                           for k, s in (("q0", q0), ("x_cog", x_sig),
                                        ("z_cog", z_sig)))  # fmt: skip

    def command(t: float) -> Command:
        cmd = Command()
        if q0 is not None:
            q, dq, ddq = q0(t)
            cmd.q0, cmd.dq0, cmd.ddq0 = q + q_off, dq, ddq
        if v is not None:
            cmd.v = v(t)[0]
        if x_sig is not None:
            x, dx, ddx = x_sig(t)
            cmd.x_cog, cmd.dx_cog, cmd.ddx_cog = x + x_off, dx, ddx
        if z_sig is not None:
            z, dz, ddz = z_sig(t)
            cmd.z_cog, cmd.dz_cog, cmd.ddz_cog = z + z_off, dz, ddz
        return cmd

    return command


def build_robots(sc: Scenario) -> tuple[Robot, Robot]:
    """(plant's robot, controller's robot). The plant is the shipped robot with the
    scenario's ``[plant]`` parameters; the controller believes the shipped robot with its
    ``[model_errors]`` (so ``[plant]`` alone is a robot built otherwise than the controller
    thinks, and ``[model_errors]`` alone a controller that thinks wrongly of the shipped one).

    Raises:
        ScenarioError: a parameter of the wrong shape or value (:func:`load_scenario`
            refuses those already; this guards a :class:`Scenario` built otherwise).
    """
    plant_robot = _plant_robot(sc)
    return plant_robot, SAGITTAL.controller_robot(sc, None, plant_robot)


def _plant_robot(sc: Scenario) -> Robot:
    """The shipped robot with the scenario's ``[plant]`` parameters."""
    built = {k: v for k, v in sc.plant.items() if k in MODEL_ERROR_KEYS}
    shipped = load_robot()
    return _robot_with(shipped, built, "plant") if built else shipped


def _robot_with(shipped: Robot, params: dict, table: str) -> Robot:
    """The shipped robot with ``params`` (RobotParams field names) changed (``shipped``: a
    robot with the shipped robot's number of arm joints)."""
    n = shipped.n_arm
    for key, value in params.items():
        per_link = key in ("link_masses", "link_lengths")
        if per_link and not (isinstance(value, tuple) and len(value) == n):
            raise ScenarioError(f"scenario.{table}.{key}: expected {n} values, one per link")
        if not per_link and isinstance(value, tuple):
            raise ScenarioError(f"scenario.{table}.{key}: expected one number")
    try:
        return robot_from_params(RobotParams().replace(**params))
    except TwmmInputError as exc:
        raise ScenarioError(f"scenario.{table}: {exc}") from None


def controller_record(ctrl: Controller) -> dict:
    """What run.json says about the controller that ran a planar scenario: its configuration
    (:func:`~.setup.config_record`) and ``arm_task_solver``, the QP solver its arm task used
    (None: none)."""
    from .setup import config_record

    record = config_record(ctrl.config)
    record["arm_task_solver"] = getattr(ctrl.arm_task, "solver", None)
    return record


class _Sagittal:
    """The steps of :func:`~.setup.setup_run` on the sagittal plant (see
    :class:`~.setup.PlantSetup`)."""

    #: a given policy: none (the sagittal plant runs its controller)
    policies = False
    #: run.json's ``policy``
    controller_name = "sagittal whole-body controller"
    #: numba's compile time of its kernels on a cold cache
    compile_time = "about 10 s"
    #: a sweep row's run columns beside every plant's: none
    sweep_columns = ()
    #: a sweep row's float metrics: the metrics accumulator's (whatever it reports)
    sweep_metrics = tuple(k for k, v in MetricsAccumulator(log_columns(3)).result().items()
                          if isinstance(v, float))  # fmt: skip

    def plant(self, sc: Scenario) -> tuple[Plant, Robot]:
        """The exact sagittal plant with the ``[plant]`` robot, payloads, damping and pushes,
        and that robot as built (without the payload the plant carries)."""
        plant_robot = _plant_robot(sc)
        n = plant_robot.n_arm
        if len(sc.initial["q"]) != n:
            raise ScenarioError(f"scenario.initial.q_deg: expected {n} angles, one per arm joint")
        events = [PayloadEvent(e.mass, e.offset, e.start, e.stop) for e in sc.payloads]
        damping = {k: sc.plant[k] for k in ("arm_damping", "wheel_damping") if k in sc.plant}
        plant = Plant(plant_robot, dt=sc.dt, payload=sc.payload, payloads=events, **damping)
        for i, d in enumerate(sc.disturbances):
            if not plant.model.existFrame(d.link):
                raise ScenarioError(f"scenario.disturbances[{i}].link: unknown link {d.link!r}")
            plant.add_force(ExternalForce(d.link, d.force, d.start, d.duration))
        return plant, plant_robot

    def initial(self, sc: Scenario, plant: Plant) -> State:
        """The planar initial state (the wheel angle rolled to ``x``)."""
        i, n = sc.initial, plant.robot.n_arm
        return State.planar(x=i["x"], theta_w=i["x"] / plant.robot.R, q0=i["q0"],
                            q=np.array(i["q"]), dx=i["dx"], dq0=i["dq0"],
                            dq=np.zeros(n))  # fmt: skip

    def controller_robot(self, sc: Scenario, plant: Plant | None, robot: Robot) -> Robot:
        """The shipped robot with the ``[model_errors]`` (:func:`build_robots`'s second): the
        plant's robot as built, ``robot``, when neither ``[plant]`` nor ``[model_errors]``
        changes it."""
        if sc.model_errors:
            return _robot_with(robot, sc.model_errors, "model_errors")
        built = any(k in MODEL_ERROR_KEYS for k in sc.plant)
        return load_robot() if built else robot

    def config(self, sc: Scenario) -> ControllerConfig:
        """The ``[controller]`` table's configuration (:func:`controller_options`: driven
        through the sagittal view)."""
        return ControllerConfig(**controller_options(sc))

    def driver(self, sc: Scenario, plant: Plant, robot: Robot, initial: State, sensor,
               config: ControllerConfig | None) -> ControllerDriver:  # fmt: skip
        """The controller with its sensor and the scenario's commands; a ``"hold"`` CoG command
        logs where the true CoG started (the controller keeps its own estimate from reset).
        A given ``config`` is driven through the sagittal view too (the plant does not turn;
        its ``sagittal = False`` is refused)."""
        if config is not None and config.sagittal is False:
            raise TwmmInputError(
                "run_scenario: config.sagittal: a planar scenario's controller drives the robot "
                "through its sagittal view (the sagittal plant does not turn); leave sagittal "
                "unset or True, or run a 3D scenario (robot = ...) for a 3D controller"
            )
        ctrl = Controller(robot, config, sagittal=True) if config is not None else (
            Controller(robot, **controller_options(sc)))  # fmt: skip
        hold = tuple(key for key in ("x_cog", "z_cog")
                     if (spec := sc.commands.get(key)) is not None
                     and spec.kind == "hold")  # fmt: skip
        command = scenario_command(sc, command_references(robot, initial))
        return ControllerDriver(ctrl, command, sensor, hold_cog=hold)

    def policy_driver(self, sc: Scenario, plant: Plant, policy):
        """Refused: the sagittal plant runs its controller."""
        raise TwmmInputError("run_scenario: policy: a planar scenario runs its controller")

    def columns(self, plant: Plant, driver: ControllerDriver) -> list[str]:
        """The planar log's columns, with the controller's estimator's."""
        return log_columns(plant.robot.n_arm, estimator_columns(driver.controller))

    def sinks(self, sc: Scenario, plant: Plant, driver: ControllerDriver, names) -> list:
        """The one metrics record, "fallen" by the fall limit the controller judges by."""
        fall_limit = driver.controller.config.fall_limit
        return [MetricsAccumulator(names, fall_limit_deg=math.degrees(fall_limit))]

    def weight(self, plant: Plant) -> None:
        """None: the sagittal plant reports no ground forces."""
        return None

    def result(self, setup, log):
        """The :class:`~.experiments.RunResult`: the metrics, the controller and its record."""
        from .experiments import RunResult

        ctrl = setup.driver.controller
        return RunResult(log, setup.sinks[0].result(log), ctrl, setup.robot, columns=setup.names,
                         controller_record=controller_record(ctrl))  # fmt: skip


#: the sagittal plant's entry of :data:`~.setup.PLANTS`
SAGITTAL = _Sagittal()
