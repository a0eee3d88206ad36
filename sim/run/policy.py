# Long file: the 3D plant's policies, scenario glue and its metrics' assembly, with old names.
"""Runs of the 3D plant: a :class:`~twmm_wbc.sim.plant.exact.Plant3D` driven by a policy, with a log
of every tick.

A **policy** is any callable ``(t, state) -> (tau_r, tau_l, tau_arm)`` (time [s], the
:class:`~twmm_wbc.robot.state.State`, torques [N m]); the open-loop torque schedule of
a 3D scenario is one (:class:`OpenLoopPolicy`), the 3D controller another
(:class:`~.control_policy.ControlPolicy3D`). A run ends early, without raising and without a
NaN, when the plant reports ``slip`` or ``lift-off`` (its first contact event: the status,
time and wheel are in the log) or when the robot falls (|q0| beyond the fall limit); on a plant
that simulates slip and lift-off (``simulates_contact``: MuJoCo's) only a fall ends it, the
first contact event still logged. The loop is the one runner's (:func:`~.runner.run`), the
log its :class:`~.runner.RunLog` (status ``balanced`` for a run that ran its duration), the
result the one :class:`~.experiments.RunResult` (:func:`run_on_3d_plant` is what
:func:`~.experiments.run_scenario`, the one entry point, runs a 3D scenario by); rows
go in blocks to the ``sinks`` (a :class:`~.logio.TrajectoryWriter`, the one
:class:`~.metrics.MetricsAccumulator`) and a
bounded copy stays in memory. Columns: :func:`log_columns3d` (docs/conventions.md §9).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from twmm_wbc.deprecated import warn_renamed
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State

from ..plant.exact import Plant3D
from ..plant.protocol import PlantBackend
from .driver import PolicyDriver
from .log_schema import CONTACT_CODES, log_columns3d  # noqa: F401 (their home was here)
from .runner import KEEP_ROWS, STATUSES, RunLog, Sink, fault_records, run

#: A policy: (t [s], state) -> (tau_r, tau_l [N m], tau_arm [N m], one per arm joint).
Policy = Callable[[float, State], tuple[float, float, np.ndarray]]


def run_policy(
    plant: PlantBackend,
    policy: Policy,
    initial: State,
    duration: float,
    fall_limit: float = math.radians(30.0),
    progress: Callable[[float], None] | None = None,
    on_tick: Callable[[dict], None] | None = None,
    sinks: Sequence[Sink] = (),
    keep_rows: int | None = KEEP_ROWS,
) -> RunLog:
    """Deprecated (removed after 0.3): ``run(plant, PolicyDriver(policy, fall_limit),
    initial, duration, ...)``, which this calls.

    Run ``duration`` [s] at the plant's dt; ``policy(t, state)`` gives each tick's torques.

    Each row holds the state at t, the torques applied from t (after the plant's clipping)
    and the ground forces at t under them. The run stops at the first row whose contact is
    not ``ok`` (that row is logged: status, time and wheel; not on a plant whose
    ``simulates_contact`` is true) or whose |q0| exceeds ``fall_limit`` [rad]; neither raises.

    Args:
        plant: the plant (a :class:`~twmm_wbc.sim.plant.protocol.PlantBackend`:
            :class:`~twmm_wbc.sim.plant.exact.Plant3D` or
            :class:`~twmm_wbc.sim.plant.mujoco_plant.MujocoPlant`; reset to ``initial`` here).
        policy: see :data:`Policy`.
        initial: the initial state. duration: [s]. fall_limit: [rad].
        progress: called with the fraction done every 100 ticks and at the end.
        on_tick: called every tick with the row as a dict (a live viewer).
            A policy with ``extra_columns`` (names) and ``values`` (an array of as many,
            the last call's) adds them to every row.
        sinks: each gets every block of rows (at most :data:`~.runner.BLOCK_ROWS`).
        keep_rows: the most rows kept in memory (None: all).
    """
    warn_renamed("sim.runner3d.run_policy", "sim.run.runner.run with a sim.run.driver.PolicyDriver")
    return run(plant, PolicyDriver(policy, fall_limit), initial, duration, progress, on_tick,
               sinks, keep_rows)  # fmt: skip


class OpenLoopPolicy:
    """The torque schedule of a 3D scenario as a :data:`Policy`.

    Args:
        commands: a :class:`~twmm_wbc.sim.scenario.parse.Scenario`'s commands: ``tau_r``, ``tau_l``
            (signals [N m]) and ``arm`` (``"gravity-hold"`` or one signal per joint).
        robot: the robot whose gravity torques hold the arm (the plant's).
    """

    def __init__(self, commands: dict, robot: Robot):
        from ..scenario.deprecated import ARM_GRAVITY_HOLD

        self.tau_r, self.tau_l = commands["tau_r"], commands["tau_l"]
        self.arm = commands["arm"]
        self.hold = self.arm == ARM_GRAVITY_HOLD
        self.robot = robot

    def __call__(self, t: float, state: State) -> tuple[float, float, np.ndarray]:
        if self.hold:
            arm = self.robot.generalized_gravity(state.chart())[3:]
        else:
            arm = np.array([s(t)[0] for s in self.arm])
        return self.tau_r(t)[0], self.tau_l(t)[0], arm


def __getattr__(name: str):
    """The deprecated ``Result3D`` (now :class:`~.experiments.RunResult`, one result for
    every robot), ``RunLog3D`` (now :class:`~.runner.RunLog`, one log for every robot),
    ``STATUSES_3D`` (:data:`~.runner.STATUSES`: a 3D run that ran its duration is
    ``balanced``, ``ok`` before) and ``Metrics3D`` (:class:`~.metrics.MetricsAccumulator`,
    one metrics record), each with a :class:`DeprecationWarning`."""
    if name == "Result3D":
        from .experiments import RunResult

        warn_renamed("sim.runner3d.Result3D", "sim.run.experiments.RunResult")
        return RunResult
    if name == "RunLog3D":
        warn_renamed("sim.runner3d.RunLog3D", "sim.run.runner.RunLog")
        return RunLog
    if name == "STATUSES_3D":
        warn_renamed("sim.runner3d.STATUSES_3D", "sim.run.runner.STATUSES (ok -> balanced)")
        return STATUSES
    if name == "Metrics3D":
        from .metrics import MetricsAccumulator

        warn_renamed("sim.runner3d.Metrics3D", "sim.run.metrics.MetricsAccumulator")
        return MetricsAccumulator
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def build_plant(sc) -> Plant3D:
    """The plant of a 3D :class:`~twmm_wbc.sim.scenario.parse.Scenario` on its engine (``[plant]
    engine``, :mod:`twmm_wbc.sim.plant.engines`): the robot with the ``[plant]`` masses, its
    payloads and the ``[[disturbances]]`` as external wrenches.

    Raises:
        ScenarioError: a disturbance the plant refuses (naming its key path).
    """
    from ..plant.engines import make_plant
    from ..plant.payloads import PayloadEvent
    from ..plant.wrenches import ExternalWrench
    from ..scenario.ranges import ScenarioError
    from ..scenario.robots import MASS_KEYS, load_robot3d, with_masses

    p = sc.plant
    robot = load_robot3d(sc.robot)
    masses = {k: p[k] for k in MASS_KEYS if k in p}
    if masses:
        robot = with_masses(robot, masses)
    payloads = [PayloadEvent(e.mass, e.offset, e.start, e.stop) for e in sc.payloads]
    events = {"payloads": payloads} if payloads else {}  # (MuJoCo's plant takes none)
    terrain = {k: p[k] for k in ("slope_deg", "slope_x", "bumps") if k in p}
    plant = make_plant(sc.engine, robot, dt=sc.dt, payload=sc.payload, mu=p["mu"],
                       arm_damping=p["arm_damping"], wheel_damping=p["wheel_damping"],
                       **events, **terrain)  # fmt: skip
    for i, d in enumerate(sc.disturbances):
        try:
            plant.add_force(ExternalWrench(d.link, d.force, d.start, d.duration))
        except TwmmInputError as exc:
            raise ScenarioError(f"scenario.disturbances[{i}]: {exc}") from None
    return plant


def controller_robot(sc, plant: Plant3D) -> Robot:
    """The robot the 3D controller believes, as in a planar run: the shipped robot with the
    scenario's ``[model_errors]`` (so ``[plant]`` masses alone are a robot built otherwise
    than the controller thinks), carrying the ``[plant] payload`` it carries throughout. It
    is the plant's robot itself when the two are the same and the plant's does not change
    during the run (no ``[[plant.payloads]]``: the controller is not told of those, its
    estimator has to find them)."""
    from ..scenario.robots import MASS_KEYS, load_robot3d, with_masses

    errors = sc.model_errors
    built = any(k in sc.plant for k in MASS_KEYS)
    if not (errors or built or sc.payloads):
        return plant.robot
    robot = with_masses(load_robot3d(sc.robot), errors)
    if sc.payload > 0.0:
        robot.set_payload(sc.payload)
    return robot


def initial_state(sc) -> State:
    """The initial :class:`~twmm_wbc.robot.state.State` of a 3D scenario."""
    i = sc.initial
    n = len(i["q"])
    return State(x=i["x"], y=i["y"], psi=i["psi"], q0=i["q0"], q=np.array(i["q"]),
                        v=i["v"], dpsi=i["dpsi"], dq0=i["dq0"], dq=np.zeros(n))  # fmt: skip


def run_scenario3d(
    sc,
    policy: Policy | None = None,
    progress: Callable[[float], None] | None = None,
    on_tick: Callable[[dict], None] | None = None,
    trajectory: str | Path | None = None,
    keep_rows: int | None = KEEP_ROWS,
):
    """Deprecated (removed after 0.3): :func:`~.experiments.run_scenario`, the one entry point
    for every scenario, which this calls."""
    from .experiments import run_scenario

    warn_renamed("sim.runner3d.run_scenario3d", "sim.run.experiments.run_scenario")
    return run_scenario(sc, progress=progress, on_tick=on_tick, trajectory=trajectory,
                        keep_rows=keep_rows, policy=policy)  # fmt: skip


def run_on_3d_plant(sc, policy: Policy | None = None, sensor=None,
                    progress: Callable[[float], None] | None = None,
                    on_tick: Callable[[dict], None] | None = None,
                    trajectory: str | Path | None = None,
                    keep_rows: int | None = KEEP_ROWS):  # fmt: skip
    """Run a 3D :class:`~twmm_wbc.sim.scenario.parse.Scenario` on its 3D plant (what
    :func:`~.experiments.run_scenario` does with one); a :class:`~.experiments.RunResult`.

    Args:
        sc: the scenario. policy: the torques (None: the scenario's: the 3D controller for a
            controlled one, :class:`~.control_policy.ControlPolicy3D`, with the tracking
            figures in ``metrics["control"]``; else its open-loop schedule).
        sensor: the controller's pitch sensor (None: the scenario's [sensors]).
        progress, on_tick, keep_rows: as :func:`~.runner.run`.
        trajectory: stream every row into this CSV file (:class:`~.logio.TrajectoryWriter`).
    """
    from ..plant.payloads import PayloadEvent
    from .control_policy import ControlMetrics3D, ControlPolicy3D
    from .experiments import RunResult, config_record
    from .logio import TrajectoryWriter
    from .metrics import MetricsAccumulator, TrueCoG3D
    from .sensors import PitchSensor, SpeedSensor

    plant = build_plant(sc)
    weight = plant.robot.total_mass * plant.robot.gravity
    control = None
    if policy is None and sc.control is not None:
        sensor = PitchSensor.of_scenario(sc) if sensor is None else sensor
        speed = SpeedSensor.of_scenario(sc, plant.robot.R)
        policy = ControlPolicy3D(sc.control, controller_robot(sc, plant), sc.dt,
                                 sc.fall_limit, sensor, speed)  # fmt: skip
    elif policy is None:
        policy = OpenLoopPolicy(sc.commands, plant.robot)
    names = log_columns3d(plant.robot.n_arm, tuple(getattr(policy, "extra_columns", ())))
    metrics = MetricsAccumulator(
        names, fall_limit_deg=math.degrees(sc.fall_limit), tracking=False
    )  # (its tracking: ControlMetrics3D's)
    sinks: list = [metrics]
    if sc.control is not None and "q0_cmd" in names:
        q0_eq = plant.robot.static_equilibrium_pitch(np.asarray(sc.initial["q"], dtype=float))
        control = ControlMetrics3D(names, sc.control, 0.5 * weight, q0_eq=q0_eq)
        sinks.append(control)
    true_cog = None
    if control is not None and sc.control.cog["x"] is not None:  # the CoG the robot has
        events = [PayloadEvent(e.mass, e.offset, e.start, e.stop) for e in sc.payloads]
        true_cog = TrueCoG3D(names, plant.robot, sc.payload, events)
        sinks.append(true_cog)
    driver = PolicyDriver(policy, sc.fall_limit)
    args = dict(progress=progress, on_tick=on_tick, keep_rows=keep_rows)
    if trajectory is None:
        log = run(plant, driver, initial_state(sc), sc.duration, sinks=sinks, **args)
    else:
        with TrajectoryWriter(trajectory, names) as w:
            log = run(plant, driver, initial_state(sc), sc.duration,
                      sinks=[w.write, *sinks], **args)  # fmt: skip
    result = metrics.result(log, weight)
    if control is not None:
        result["control"] = control.result()
        if true_cog is not None:
            result["control"].update(true_cog.result())
        if isinstance(policy, ControlPolicy3D):  # the speed read and the traction cap
            result["control"].update(policy.traction_record())
        est = getattr(getattr(policy, "ctrl", None), "estimator", None)
        if est is not None:  # its final values and variances (the sweep's est.* columns)
            result["control"]["estimate"] = est.log()
        guard = getattr(getattr(policy, "ctrl", None), "guard", None)
        if guard is not None:  # the measurement guard's dropouts, as in a planar run
            result["control"]["sensor_fault_count"] = guard.fault_count
            result["control"]["sensor_faults"] = fault_records(guard)
    record = None
    if sc.control is not None:  # the scenario's choices and the configuration that ran
        record = sc.control.settings | config_record(sc.control.config(sc.dt, sc.fall_limit))
    return RunResult(log, result, getattr(policy, "ctrl", None), plant.robot, sc.plant["mu"],
                     names, record)  # fmt: skip
