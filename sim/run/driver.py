"""The driver protocol: what the one runner (:func:`~.runner.run`) asks of whatever gives the
torques of each tick.

A driver is reset with the run's initial state, then called once a tick with the time and the
plant's true state and returns :class:`~twmm_wbc.control.command.Torques`; ``values`` holds that
tick's extra log columns (``columns``), and ``stop`` says the driver ended the run (a fall it saw, a
latched sensor fault). It also says what the run is: its tick (``dt``), the fall limit the
loop stops at (``fall_limit``), its rows (``rows(robot)``, a layout of :mod:`.log_schema`) and
the log it returns (``log(record, plant)``). Two drivers ship: :class:`ControllerDriver` (the
controller with its sensor and command, the planar closed loop) and :class:`PolicyDriver`
(a 3D policy: the open-loop schedule or :class:`~.control_policy.ControlPolicy3D`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from twmm_wbc.control.command import Command, Torques
from twmm_wbc.control.controller import Controller
from twmm_wbc.robot.state import State

from .log_schema import PlanarRows, SpatialRows
from .sensors import PitchSensor

__all__ = ["FIRST_TICKS", "ControllerDriver", "Driver", "PolicyDriver", "estimator_columns"]

_clock = time.perf_counter

#: controller steps timed apart from the mean step time: the first calls compile numba's
#: kernels on a cold cache (seconds), and warm the caches
FIRST_TICKS = 100


@runtime_checkable
class Driver(Protocol):
    """What gives the torques of each tick of a run.

    Attributes:
        columns: the names of the extra log columns the driver adds to every row.
        values: this tick's values of ``columns`` (an array or a list as long, refilled by
            ``step``).
        stop: True once the driver ends the run (checked after each ``step``).
        dt: the run's tick [s] (None: the plant's).
        fall_limit: the |q0| [rad] at which the loop ends the run (None: the driver decides).
    """

    columns: tuple[str, ...]
    values: np.ndarray | list[float]
    stop: bool
    dt: float | None
    fall_limit: float | None

    def rows(self, robot):
        """The run's row layout (:mod:`.log_schema`) for the plant's ``robot``."""

    def log(self, record, plant):
        """The run's log from the loop's :class:`~.runner.RunRecord`."""

    def reset(self, state: State) -> None:
        """Start a run from the plant's initial ``state``."""

    def step(self, t: float, state: State) -> Torques:
        """The torques [N m] to apply from ``t`` [s] in the plant's true ``state``."""


def estimator_columns(controller) -> tuple[str, ...]:
    """The columns a controller's estimator adds to the log: the keys of its ``log()``
    (e.g. payload_mass, payload_converged), then ``payload_true``, the payload the plant
    carries [kg], to compare with; none without an estimator."""
    est = getattr(controller, "estimator", None)
    return () if est is None else (*est.log(), "payload_true")


class ControllerDriver:
    """The controller, its sensor and its command as a driver: the planar closed loop.

    Each tick the sensor measures the true state (the initial measurement serves tick 0, as
    the controller was reset with it), ``command(t)`` gives the command and the controller's
    step, timed, the torques. ``columns`` are q0_cmd, x_cog_cmd, z_cog_cmd, the estimator's
    columns (:func:`estimator_columns`; ``payload_true`` NaN in ``values``: the rows log the
    plant's) and v_cmd.

    Args:
        controller: the controller (its ``dt`` is the run's tick).
        command: ``command(t)`` [s] -> :class:`~twmm_wbc.control.command.Command`.
        sensor: the pitch sensor (None: a noiseless one at the controller's dt).
        hold_cog: "x_cog" and/or "z_cog": that command column logs the plant's true CoG at
            t = 0 (:class:`~.log_schema.PlanarRows`).

    Attributes:
        fallen: the controller reported a fall or the true |q0| passed its fall limit.
        controller_time, first_ticks_time: wall time in ``controller.step`` [s], all calls and
            the first :data:`FIRST_TICKS`. calls: the steps made.
    """

    #: the loop does not stop at a fall limit: the controller's fall does (``stop``)
    fall_limit = None

    def __init__(self, controller: Controller, command: Callable[[float], Command],
                 sensor: PitchSensor | None = None, hold_cog: Sequence[str] = ()):  # fmt: skip
        self.controller = controller
        self.dt = controller.dt
        self.hold_cog = tuple(hold_cog)
        self.command = command
        self.sensor = sensor or PitchSensor(dt=controller.dt)
        extra = estimator_columns(controller)
        self.columns = ("q0_cmd", "x_cog_cmd", "z_cog_cmd", *extra, "v_cmd")
        #: the values, a list: the controller's log entries are read into it in place (a
        #: list takes them faster than an array); payload_true is not the controller's (NaN:
        #: the rows log the plant's), v_cmd is the command's
        self.values = [math.nan] * len(self.columns)
        self._log_names = self.columns[:-1]
        self._meas: State | None = None
        self._fall_limit = controller.config.fall_limit
        self._calls: tuple = ()
        self.stop = False
        self.fallen = False
        self.controller_time = 0.0
        self.first_ticks_time = 0.0
        self.calls = 0

    def rows(self, robot) -> PlanarRows:
        """The planar rows, the plant's true CoG from ``robot``."""
        return PlanarRows(robot, self.columns, self.hold_cog)

    def log(self, record, plant):
        """The planar :class:`~.runner.RunLog`: the record, this driver's fall and timings."""
        from .runner import RunLog

        return RunLog.of_controller(record, self)

    def reset(self, state: State) -> None:
        """Reset the sensor and the controller with the sensor's first measurement."""
        sensor, ctrl = self.sensor, self.controller
        sensor.reset()
        self._meas = sensor.measure(0.0, state)
        ctrl.reset(self._meas)
        guard = getattr(ctrl, "guard", None)
        if guard is not None:  # a held sample is not a frozen sensor
            guard.expect_hold(sensor.hold_ticks)
        self._fall_limit = ctrl.config.fall_limit
        #: the run's calls, bound once: the sensor, the command, the step, the log's entries
        self._calls = (sensor.measure, self.command, ctrl.step, ctrl.log_values)
        self.stop = self.fallen = False
        self.controller_time = self.first_ticks_time = 0.0
        self.calls = 0

    def step(self, t: float, state: State) -> Torques:
        """Measure, command and step the controller; see the class docstring."""
        measure, command, ctrl_step, log_values = self._calls
        meas = self._meas
        if meas is None:
            meas = measure(t, state)
        else:  # tick 0 takes the reset's measurement
            self._meas = None
        cmd = command(t)
        t0 = _clock()
        tau = ctrl_step(meas, cmd)
        elapsed = self.controller_time = self.controller_time + (_clock() - t0)
        calls = self.calls = self.calls + 1
        if calls == FIRST_TICKS:
            self.first_ticks_time = elapsed
        values = self.values
        log_values(self._log_names, values)
        v = cmd.v
        values[-1] = math.nan if v is None else v
        ctrl = self.controller
        if ctrl.fallen:  # (its status is "fallen": the run stops here)
            self.fallen = self.stop = True
            return tau
        if abs(state.q0) > self._fall_limit:
            self.fallen = True
        if ctrl.status == "sensor-fault":  # (latched, as a fall)
            self.stop = True
        return tau


class PolicyDriver:
    """A 3D policy ``(t, state) -> (tau_r, tau_l, tau_arm)`` as a driver.

    Args:
        policy: the policy; with ``extra_columns`` (names) and ``values`` (that tick's array),
            as :class:`~.control_policy.ControlPolicy3D`, those are the driver's columns.
        fall_limit: the |q0| [rad] at which the run ends, "fallen".
    """

    #: the plant's tick
    dt = None

    def __init__(self, policy: Callable[[float, State], tuple],
                 fall_limit: float = math.radians(30.0)):  # fmt: skip
        self.policy = policy
        self.fall_limit = fall_limit
        self.columns = tuple(getattr(policy, "extra_columns", ()))
        self._none = np.empty(0)
        self.stop = False

    @property
    def values(self) -> np.ndarray:
        """The policy's values of this tick (none without columns)."""
        return self.policy.values if self.columns else self._none

    def rows(self, robot) -> SpatialRows:
        """The 3D rows, with the policy's columns."""
        return SpatialRows(robot, self.columns)

    def log(self, record, plant):
        """The :class:`~.runner.RunLog` of the record and the plant's contact event."""
        from .runner import RunLog

        return RunLog.of_record(record, plant, self.fall_limit)

    def reset(self, state: State) -> None:
        """Nothing to reset: a policy resets itself on its first call."""
        self.stop = False

    def step(self, t: float, state: State) -> Torques:
        """The policy's torques as :class:`~twmm_wbc.control.command.Torques`."""
        return Torques.per_wheel(*self.policy(t, state))
