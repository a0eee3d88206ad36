"""The 3D plants' entry of the run setup (:data:`~.setup.PLANTS`): what a scenario on a 3D plant
(``Scenario.kind == "3d"``: ``[plant] engine`` ``"exact"`` or ``"mujoco"``) is built of, the
steps of :func:`~.setup.setup_run` for it.

The plant is the scenario's robot with its ``[plant]`` masses on its engine (:func:`build_plant`),
the controller's model the robot with its ``[model_errors]`` (:func:`controller_robot`); the
torques come from a :class:`~.driver.PolicyDriver`: the controller as a policy
(:class:`~.control_policy.ControlPolicy3D`), the open-loop schedule
(:class:`~.policy.OpenLoopPolicy`) or a policy given to the run. A controlled run adds its
tracking figures (``metrics["control"]``: :class:`~.control_policy.ControlMetrics3D`, the true
CoG error :class:`~.metrics.TrueCoG3D`, the speed read, the estimator, the guard's dropouts).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from twmm_wbc.control.config import ControllerConfig
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State

from ..plant.payloads import PayloadEvent
from ..plant.protocol import PlantBackend
from ..scenario.parse import Scenario
from .control_policy import ControlMetrics3D, ControlPolicy3D
from .driver import FIRST_TICKS, PolicyDriver
from .log_schema import log_columns3d
from .metrics import MetricsAccumulator, TrueCoG3D
from .runner import RunLog, fault_records
from .sensors import SpeedSensor

__all__ = ["PLANT3D", "build_plant", "built_robot", "controller_robot", "initial_state"]


def build_plant(sc: Scenario) -> PlantBackend:
    """The plant of a 3D :class:`~twmm_wbc.sim.scenario.parse.Scenario` on its engine (``[plant]
    engine``, :mod:`twmm_wbc.sim.plant.engines`): the robot with the ``[plant]`` masses, its
    payloads and the ``[[disturbances]]`` as external wrenches.

    Raises:
        ScenarioError: a disturbance the plant refuses (naming its key path).
    """
    from ..plant.engines import make_plant
    from ..plant.wrenches import ExternalWrench
    from ..scenario.ranges import ScenarioError

    p = sc.plant
    robot = built_robot(sc)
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


def built_robot(sc: Scenario) -> Robot:
    """The 3D scenario's robot as built: the shipped one with the ``[plant]`` masses and link
    CoMs, without the loads it carries (the plant's robot, :func:`build_plant`)."""
    from ..scenario.robots import MASS_KEYS, load_robot3d, with_masses

    robot = load_robot3d(sc.robot)
    masses = {k: sc.plant[k] for k in MASS_KEYS if k in sc.plant}
    return with_masses(robot, masses) if masses else robot


def controller_robot(sc: Scenario, plant: PlantBackend) -> Robot:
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


def initial_state(sc: Scenario) -> State:
    """The initial :class:`~twmm_wbc.robot.state.State` of a 3D scenario."""
    i = sc.initial
    n = len(i["q"])
    return State(x=i["x"], y=i["y"], psi=i["psi"], q0=i["q0"], q=np.array(i["q"]),
                 v=i["v"], dpsi=i["dpsi"], dq0=i["dq0"], dq=np.zeros(n))  # fmt: skip


class _Plant3D:
    """The steps of :func:`~.setup.setup_run` on a 3D plant (see :class:`~.setup.PlantSetup`)."""

    #: a given policy ``(t, state) -> (tau_r, tau_l, tau_arm)`` runs in place of the scenario's
    policies = True
    #: run.json's ``policy``
    controller_name = "3D whole-body controller"
    #: numba's compile time of its kernels on a cold cache
    compile_time = "about 1-2 min"
    #: a sweep row's run columns beside every plant's: the plant's first contact event
    #: (``slip`` | ``lift-off``; None: none) and its wheel; on the exact plant the run ends
    #: there (its status says so), on MuJoCo's it goes on
    sweep_columns = (("contact_event", "str"), ("contact_wheel", "str"))
    #: a sweep row's float metrics: the run's ``metrics``, a controlled run's
    #: ``metrics.control``, and the contact event's time [s]
    sweep_metrics = ("q0_max_abs_deg", "N_r_min", "N_l_min", "N_min_share_of_weight",
                     "tau_wheel_peak", "dpsi_max_abs_deg_s", "base_travel_m", "path_length_m",
                     "pitch_err_max_deg", "v_err_rms", "w_err_rms", "cog_err_rms_mm",
                     "cog_x_err_rms_mm", "cog_x_err_rms_after3_mm",
                     "contact_event_t")  # fmt: skip

    def plant(self, sc: Scenario) -> tuple[PlantBackend, Robot]:
        """:func:`build_plant`, and its own robot."""
        plant = build_plant(sc)
        return plant, plant.robot

    def initial(self, sc: Scenario, plant: PlantBackend) -> State:
        """:func:`initial_state`."""
        return initial_state(sc)

    def controller_robot(self, sc: Scenario, plant: PlantBackend, robot: Robot) -> Robot:
        """:func:`controller_robot`."""
        return controller_robot(sc, plant)

    def config(self, sc: Scenario) -> ControllerConfig:
        """The configuration of the scenario's controlled form
        (:meth:`~twmm_wbc.sim.scenario.controlled.Control3D.config`)."""
        return sc.control.config(sc.dt, sc.fall_limit)

    def driver(self, sc: Scenario, plant: PlantBackend, robot: Robot, initial: State, sensor,
               config: ControllerConfig | None) -> PolicyDriver:  # fmt: skip
        """The controller as a policy, with its pitch sensor and the base speed it reads."""
        speed = SpeedSensor.of_scenario(sc, plant.robot.R)
        policy = ControlPolicy3D(sc.control, robot, sc.dt, sc.fall_limit, sensor, speed,
                                 config=config)  # fmt: skip
        return PolicyDriver(policy, sc.fall_limit)

    def policy_driver(self, sc: Scenario, plant: PlantBackend, policy) -> PolicyDriver:
        """A given policy, or (None) the scenario's open-loop torque schedule."""
        if policy is None:
            from .policy import OpenLoopPolicy  # (policy.py serves this module's old names)

            policy = OpenLoopPolicy(sc.commands, plant.robot)
        return PolicyDriver(policy, sc.fall_limit)

    def columns(self, plant: PlantBackend, driver: PolicyDriver) -> list[str]:
        """The 3D log's columns, with the policy's."""
        return log_columns3d(plant.robot.n_arm, driver.columns)

    def sinks(self, sc: Scenario, plant: PlantBackend, driver: PolicyDriver, names) -> list:
        """The one metrics record (its tracking figures are the controlled run's), and with a
        controller's columns its tracking figures and the true CoG error."""
        sinks: list = [MetricsAccumulator(names, fall_limit_deg=math.degrees(sc.fall_limit),
                                          tracking=False)]  # fmt: skip
        if sc.control is not None and "q0_cmd" in names:
            q0_eq = plant.robot.static_equilibrium_pitch(np.asarray(sc.initial["q"], dtype=float))
            n_static = 0.5 * self.weight(plant)
            sinks.append(ControlMetrics3D(names, sc.control, n_static, q0_eq=q0_eq))
            if sc.control.cog["x"] is not None:  # the CoG the robot has
                events = [PayloadEvent(e.mass, e.offset, e.start, e.stop) for e in sc.payloads]
                sinks.append(TrueCoG3D(names, plant.robot, sc.payload, events))
        return sinks

    def weight(self, plant: PlantBackend) -> float:
        """The robot's weight at the start [N] (``N_min_share_of_weight``)."""
        return plant.robot.total_mass * plant.robot.gravity

    def result(self, setup, log):
        """The :class:`~.experiments.RunResult`: the metrics (a controlled run's tracking figures
        in ``control``), the controller and the scenario's choices with its configuration; the
        log with the controller's step times and the measurement guard's dropouts, as a
        planar run's (:meth:`~.runner.RunLog.of_controller`)."""
        from .experiments import RunResult
        from .setup import config_record

        sc, sinks = setup.scenario, setup.sinks
        policy = setup.driver.policy
        ctrl = getattr(policy, "ctrl", None)
        log = _with_controller(log, policy, getattr(ctrl, "guard", None))
        result = sinks[0].result(log, setup.weight)
        if len(sinks) > 1:
            control = result["control"] = sinks[1].result()
            if len(sinks) > 2:
                control.update(sinks[2].result())
            if isinstance(policy, ControlPolicy3D):  # the speed read and the traction cap
                control.update(policy.traction_record())
            est = getattr(ctrl, "estimator", None)
            if est is not None:  # its final values and variances (the sweep's est.* columns)
                control["estimate"] = est.log()
            guard = getattr(ctrl, "guard", None)
            if guard is not None:  # the measurement guard's dropouts, as in a planar run
                control["sensor_fault_count"] = guard.fault_count
                control["sensor_faults"] = fault_records(guard)
        record = None
        if sc.control is not None:  # the scenario's choices and the configuration that ran
            config = policy.config if isinstance(policy, ControlPolicy3D) else (
                sc.control.config(sc.dt, sc.fall_limit))  # fmt: skip
            record = sc.control.settings | config_record(config)
        return RunResult(log, result, ctrl, setup.robot, sc.plant["mu"], setup.names, record)


def _with_controller(log: RunLog, policy, guard) -> RunLog:
    """``log`` with the step times of ``policy``'s controller (a
    :class:`~.control_policy.ControlPolicy3D`; another policy is not timed) and ``guard``'s
    dropouts (None: no guard)."""
    changes: dict = {}
    if isinstance(policy, ControlPolicy3D) and policy.calls:
        calls = policy.calls
        changes.update(controller_time=policy.controller_time, controller_calls=calls,
                       first_ticks=min(FIRST_TICKS, calls),
                       first_ticks_time=policy.first_ticks_time if calls >= FIRST_TICKS
                       else policy.controller_time)  # fmt: skip
    if guard is not None:
        changes.update(faults=fault_records(guard), fault_count=guard.fault_count)
    return dataclasses.replace(log, **changes) if changes else log


#: the 3D plants' entry of :data:`~.setup.PLANTS`
PLANT3D = _Plant3D()
