"""Runs of a scenario: :func:`run_scenario`, the one entry point for every robot and plant,
and its result (:class:`RunResult`); the paper's experiments (its section 4.2;
docs/experiments.md) and the velocity-mode runs.

A scenario on the sagittal plant (the paper's planar robot, ``kind == "planar"``) runs here; one
on a 3D plant (``robot = NAME``, ``kind == "3d"``) by :mod:`.policy`'s glue. Either way the
result is one :class:`RunResult`: the log, the metrics, the controller and what run.json says
about it, the plant's robot. Each experiment is a function ``t -> Command`` plus a CoG command;
:func:`run_experiment` builds the plant, the controller and runs it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.deprecated import warn_renamed
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.loading import load_robot
from twmm_wbc.robot.params import TABLE4_POSTURE_DEG, RobotParams
from twmm_wbc.robot.planar import PlanarRobot
from twmm_wbc.robot.state import State

from ..plant.payloads import PayloadEvent
from ..plant.sagittal import ExternalForce, Plant
from ..scenario.parse import ESTIMATOR_OFF, MODEL_ERROR_KEYS, Scenario, ScenarioError, load_scenario
from ..scenario.signals import ABOUT_EQUILIBRIUM, ABOUT_START
from .driver import ControllerDriver
from .logio import TrajectoryWriter
from .metrics import MetricsAccumulator
from .runner import KEEP_ROWS, RunLog, estimator_columns, log_columns, run
from .sensors import PitchSensor, SignalSpec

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


def controller_options(sc: Scenario) -> dict:
    """Controller options of a scenario's [controller] table (the same names, but
    ``fall_limit_deg`` becomes ``fall_limit`` in rad and ``estimator = "none"`` None)."""
    c = sc.controller
    options = {k: v for k, v in c.items() if k != "fall_limit_deg"}
    options["fall_limit"] = math.radians(c["fall_limit_deg"])
    if options.get("estimator") == ESTIMATOR_OFF:
        options["estimator"] = None
    options["dt"] = sc.dt
    return options


def command_references(robot: PlanarRobot, init: State) -> dict[str, dict[str, float]]:
    """What a relative target (``about``) of a planar scenario is measured from, per command:
    ``q0``: the initial pitch (``"start"``) and the static-equilibrium pitch of the initial arm
    posture (``"equilibrium"``) [rad]; ``x_cog``, ``z_cog``: the arm CoG at t = 0 in the
    vehicle frame [m] (``"start"``), by ``robot``'s model (the controller's).

    Args:
        robot: the model the targets are meant in; init: the run's initial state.
    """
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


def build_robots(sc: Scenario) -> tuple[PlanarRobot, PlanarRobot]:
    """(plant's robot, controller's robot). The plant is the shipped robot with the
    scenario's ``[plant]`` parameters; the controller believes the shipped robot with its
    ``[model_errors]`` (so ``[plant]`` alone is a robot built otherwise than the controller
    thinks, and ``[model_errors]`` alone a controller that thinks wrongly of the shipped one).

    Raises:
        ScenarioError: a parameter of the wrong shape or value (:func:`load_scenario`
            refuses those already; this guards a :class:`Scenario` built otherwise).
    """
    shipped = load_robot().planar
    built = {k: v for k, v in sc.plant.items() if k in MODEL_ERROR_KEYS}
    plant_robot = _robot_with(shipped, built, "plant") if built else shipped
    ctrl_robot = _robot_with(shipped, sc.model_errors, "model_errors") if sc.model_errors else (
        shipped)  # fmt: skip
    return plant_robot, ctrl_robot


def _robot_with(shipped: PlanarRobot, params: dict, table: str) -> PlanarRobot:
    """The shipped robot with ``params`` (RobotParams field names) changed."""
    n = shipped.n_arm
    for key, value in params.items():
        per_link = key in ("link_masses", "link_lengths")
        if per_link and not (isinstance(value, tuple) and len(value) == n):
            raise ScenarioError(f"scenario.{table}.{key}: expected {n} values, one per link")
        if not per_link and isinstance(value, tuple):
            raise ScenarioError(f"scenario.{table}.{key}: expected one number")
    try:
        return PlanarRobot.from_params(RobotParams().replace(**params))
    except TwmmInputError as exc:
        raise ScenarioError(f"scenario.{table}: {exc}") from None


def run_scenario(sc: Scenario, sensor: PitchSensor | None = None, progress=None, on_tick=None,
                 trajectory: str | Path | None = None, keep_rows: int | None = KEEP_ROWS,
                 policy=None, **controller_overrides) -> RunResult:  # fmt: skip
    """Run a validated scenario, of any robot, on its plant: the one entry point.

    A planar scenario (``sc.kind == "planar"``) runs on the exact sagittal plant, a 3D one on
    its ``[plant] engine`` (:mod:`.policy`); both return a :class:`RunResult`.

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
        **controller_overrides: a planar scenario's controller options that override its
            [controller] table (see :class:`~twmm_wbc.control.controller.ControllerConfig`);
            a 3D scenario's controller is set by its [controller] keys alone.

    Raises:
        ScenarioError: the scenario does not fit its robot (a posture's length, a link).
        TwmmInputError: ``policy`` with a planar scenario, controller options with a 3D one.
    """
    if sc.kind == "3d":
        if controller_overrides:
            raise TwmmInputError(
                f"run_scenario: {', '.join(sorted(controller_overrides))}: a 3D scenario's "
                "controller is set by its [controller] keys (the flags of twmm run set them: "
                "twmm_wbc.sim.cli.run.apply_controller_flags), not by controller options"
            )
        from .policy import run_on_3d_plant

        return run_on_3d_plant(sc, policy, sensor, progress, on_tick, trajectory, keep_rows)
    if policy is not None:
        raise TwmmInputError("run_scenario: policy: a planar scenario runs its controller")
    return _run_sagittal(sc, sensor, progress, on_tick, trajectory, keep_rows,
                         controller_overrides)  # fmt: skip


def _run_sagittal(sc: Scenario, sensor, progress, on_tick, trajectory, keep_rows,
                  controller_overrides: dict) -> RunResult:  # fmt: skip
    """:func:`run_scenario` of a planar scenario: the exact sagittal plant."""
    plant_robot, ctrl_robot = build_robots(sc)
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
    if sensor is None:
        sensor = PitchSensor.of_scenario(sc)
    init = State.planar(
        x=sc.initial["x"], theta_w=sc.initial["x"] / plant_robot.R, q0=sc.initial["q0"],
        q=np.array(sc.initial["q"]), dx=sc.initial["dx"], dq0=sc.initial["dq0"], dq=np.zeros(n),
    )  # fmt: skip
    options = controller_options(sc)
    options.update(controller_overrides)
    ctrl = Controller(ctrl_robot, **options)
    # "hold": the controller keeps its own estimate from reset; the log's command is where the
    # (true) CoG started, so the error measures how far the real CoG moved.
    hold = tuple(key for key in ("x_cog", "z_cog")
                 if (spec := sc.commands.get(key)) is not None and spec.kind == "hold")  # fmt: skip
    names = log_columns(n, estimator_columns(ctrl))
    # "fallen" by the fall limit the controller judges by (the scenario's, or an override)
    metrics = MetricsAccumulator(names, fall_limit_deg=math.degrees(ctrl.config.fall_limit))
    with contextlib.ExitStack() as stack:
        sinks = [metrics]
        if trajectory is not None:
            sinks.append(stack.enter_context(TrajectoryWriter(trajectory, names)).write)
        command = scenario_command(sc, command_references(ctrl_robot, init))
        driver = ControllerDriver(ctrl, command, sensor, hold_cog=hold)
        log = run(plant, driver, init, sc.duration, progress=progress, on_tick=on_tick,
                  sinks=sinks, keep_rows=keep_rows)  # fmt: skip
    return RunResult(log, metrics.result(log), ctrl, plant_robot, columns=names,
                     controller_record=controller_record(ctrl))  # fmt: skip


def config_record(config) -> dict:
    """A controller configuration for run.json (planar or 3D): every field, the gains as
    their fields, the parts by their registered name."""
    out = {f.name: getattr(config, f.name) for f in dataclasses.fields(config)}
    if hasattr(config, "part_names"):
        out.update(config.part_names())
    return {k: dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v for k, v in out.items()}


def controller_record(ctrl: Controller) -> dict:
    """What run.json says about the controller that ran a planar scenario: its configuration
    (:func:`config_record`) and ``arm_task_solver``, the QP solver its arm task used (None:
    none)."""
    record = config_record(ctrl.config)
    record["arm_task_solver"] = getattr(ctrl.arm_task, "solver", None)
    return record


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
        robot: the plant's robot (a :class:`~twmm_wbc.robot.planar.PlanarRobot` on the
            sagittal plant, a :class:`~twmm_wbc.robot.robot.Robot` on a 3D plant).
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
    robot: PlanarRobot | None = None,
    plant_robot: PlanarRobot | None = None,
    sensor: PitchSensor | None = None,
    initial: State | None = None,
    **controller_options,
) -> RunResult:
    """Run a command on the exact plant with the Table-4 arm posture held."""
    robot = robot or load_robot().planar
    plant = Plant(plant_robot or robot)
    init = initial or State.planar(q=TABLE4_POSTURE.copy(), dq=np.zeros(3))
    ctrl = Controller(robot, **controller_options)
    names = log_columns(plant.robot.n_arm, estimator_columns(ctrl))
    metrics = MetricsAccumulator(names)
    log = run(plant, ControllerDriver(ctrl, command, sensor), init, duration, sinks=[metrics])
    return RunResult(log, metrics.result(log), ctrl, plant.robot, columns=names)
