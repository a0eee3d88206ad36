"""The controller: one ``step(measurement, command) -> torques`` per tick, for every robot.

:class:`Controller` balances, drives, turns and holds the arm of a
:class:`~twmm_wbc.robot.robot.Robot` (a mounted arm, the paper robot in 3D), and, with
``sagittal=True`` (the paper's controller, the sagittal plant's), drives a robot whose arm moves in
its sagittal plane through its sagittal view: it reads the :class:`~twmm_wbc.robot.state.State` of
the robot driving straight as it reads any, and keeps the base loops a robot that does not turn has
no use for off: ``w`` other than 0 is refused, so the heading loop and the lateral margin see a
heading that stays 0 and ask nothing (the wheels get equal torques); the velocity loop is the
planar one (on the axle's position and speed, no lever, no equilibrium feed-forward) and the
backstepping integral starts at zero, as the paper's controller did. ``Controller(PlanarRobot)`` is
the deprecated shorthand of ``Controller(robot, sagittal=True)`` (it builds the 3D model of the
planar robot's URDF).
Its parts:

- the arm task: :class:`~twmm_wbc.control.cog_task.SpatialCoGTask` (the CoG x, y, z; x, z for an arm
  that cannot move it sideways) or a task on the robot's sagittal view (the joint hold,
  ``"hold"``, or a plugin's; a planar-only plugin task is built on that view);
- the balance layer, from the registries and built from the robot's sagittal view: the pitch
  model of the **sagittal projection** (the VDIP of the x, z rows of the arm CoG, eq. 33-35, or
  ``coupling="model"``: the exact rows of the 3D reduced dynamics with the yaw column dropped)
  and the balancer (backstepping, eq. 14-36, 44; pd, lqr or a plugin's);
- the measurement guard (:mod:`twmm_wbc.control.measurement_guard`): a rejected sample is replaced
  by its prediction, and a controlled stop while the samples stay bad;
- the pitch reference: the command's (pitch mode) or the :class:`VelocityLoop` on the path
  length s = R theta_w and the forward speed v (velocity mode);
- the heading: :class:`~twmm_wbc.control.yaw.YawLoop`, w or a held heading;
- the wheel DOB of eq. 5-6 with both channels: (R qw_ddot, dw_ref) -> (tau_r, tau_l), clipped
  at the per-wheel limit, and the joint DOB of eq. 45 (optionally on the residual of the 3D
  inverse dynamics, ``arm_torque="id"``).

A tick runs one of two ways: the parts' own methods (any parts: a user's subclass, a plugin,
another arm task or pitch model), or, when the parts are exactly the classes of one of
:data:`~twmm_wbc.compiled.tick.COMPILED_CONFIGURATIONS` (the CoG task or the joint hold with
the other parts built in), the same parts' kernels in one compiled call on one packed buffer
(:mod:`twmm_wbc.compiled.tick`, the only module that knows its layout); both give the same
torques to the last bit. ``WholeBodyController`` and
``SpatialWholeBodyController`` are this class's deprecated names (:mod:`twmm_wbc.deprecated`).

This module keeps the constructor, the tick's entry (:meth:`Controller.step`: the measurement
and the command checked and loaded) and the log; the class's bases hold the rest, one idea
each: building the parts (:mod:`twmm_wbc.control.controller_parts`), reset and a changed model
(:mod:`twmm_wbc.control.controller_reset`), the pitch reference
(:mod:`twmm_wbc.control.pitch_reference`) and the general and compiled paths of the tick
(:mod:`twmm_wbc.control.tick_paths`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from functools import partial
from operator import attrgetter

import numpy as np

from ..compiled.kernels import load_measurement
from ..compiled.tick import TickBuffer, load_inputs, screen_and_load
from ..errors import TwmmError, TwmmInputError
from ..robot.robot import Robot, spatial_robot_of
from ..robot.sagittal import check_sagittal
from ..robot.state import State
from ..validation import as_scalar, as_vector, replace_fields
from .command import Command, Torques
from .config import ESTIMATOR_AUTO, ControllerConfig
from .controller_parts import ControllerParts
from .controller_reset import ControllerReset
from .interfaces import EstimatorInput
from .measurement_guard import MeasurementGuard
from .pitch_reference import PitchReference
from .tick_log import TickLog, pitch_entries
from .tick_paths import TickPaths
from .traction import TractionLimit

__all__ = [
    "Command",
    "Controller",
    "ControllerConfig",
    "Torques",
]


#: the float64 dtype (the fast path of the measurement's check compares it by identity)
_F64 = np.dtype(np.float64)


#: the parts whose log follows the controller's own entries, in order (read every tick)
_PARTS = attrgetter("balancer", "lateral", "arm_task", "ee_task", "estimator", "traction")


def _nan() -> float:
    """NaN: the getter of a log entry the controller does not hold."""
    return math.nan


class Controller(ControllerParts, ControllerReset, PitchReference, TickPaths):
    """Balance, drive, turn and arm control of a two-wheeled mobile manipulator.

    Args:
        robot: the controller's model of the robot, a :class:`~twmm_wbc.robot.robot.Robot`
            (a :class:`~twmm_wbc.sim.plant.sagittal_model.PlanarRobot`: deprecated,
            ``sagittal=True`` on the robot of its URDF; see the module docstring).
        config: settings (:class:`~twmm_wbc.control.config.ControllerConfig`; its None fields take
            the robot's defaults); keyword arguments override its fields (e.g.
            ``balancer="lqr"``, ``arm_task="cog"``, ``sagittal=True``, or part objects:
            ``balancer=MyBalancer()``).

    Call :meth:`reset` with the initial measurement (a :class:`~twmm_wbc.robot.state.State`;
    driven through the sagittal view, one driving straight,
    :meth:`~twmm_wbc.robot.state.State.planar`), then
    :meth:`step` every ``dt``. The parts are built by :meth:`_build_parts` (a subclass may
    override it to use its own parts); when they are exactly the classes of a configuration of
    :data:`~twmm_wbc.compiled.tick.COMPILED_CONFIGURATIONS` a tick is one compiled call
    (:attr:`compiled`), else each part's own methods run.

    Attributes:
        robot: the controller's own model (a :class:`Robot`; a copy with the estimate
            when there is an estimator). planar_robot: the planar robot it was given (the
            deprecated form), or None.
        sagittal: whether the robot is driven through its sagittal view (``config.sagittal``).
    """

    def __init__(self, robot: Robot, config: ControllerConfig | None = None,
                 **overrides):  # fmt: skip
        base = config or ControllerConfig()
        if overrides:
            base = replace_fields(base, overrides, "controller option")
        #: the planar model given (the deprecated shorthand of ``sagittal=True``), or None
        self.planar_robot = None
        if getattr(robot, "robot_kind", None) == "planar":  # (a robot's planar model)
            warnings.warn(
                "Controller(PlanarRobot) is deprecated (removed after 0.3): use "
                "Controller(robot, sagittal=True) with the Robot (load_robot(), "
                "robot_from_params(params))",
                DeprecationWarning,
                stacklevel=2,
            )
            self.planar_robot = robot
            robot = spatial_robot_of(robot)
            if base.sagittal is False:  # (asked for in so many words: not overridden)
                raise TwmmInputError(
                    "sagittal: a PlanarRobot is driven through its sagittal view; for a 3D "
                    "controller give the Robot (load_robot(), robot_from_params(params))"
                )
            base = replace_fields(base, {"sagittal": True}, "controller option")
        elif base.sagittal:
            check_sagittal(robot)
        #: driven through its sagittal view (the config's ``sagittal``)
        self.sagittal = bool(base.sagittal)
        self.config = c = base.for_robot()
        #: the robot as given (without an estimate); :attr:`robot` is the controller's model
        self._nominal_robot = robot
        if self._estimator_name() is not None:  # the estimate goes into the model: its own
            robot = robot.copy()
        self.robot = r = robot
        self.dt = c.dt
        self.n_arm = n = r.n_arm
        self._build_parts()
        task = self._task
        self.command_fields = self.arm_task.command_fields
        arm_fields = (*(f"{p}{a}_cog" for a in "xyz" for p in ("", "d", "dd")), "q_arm")
        #: the arm fields this robot's task does not read (a command that sets one raises)
        self._unread = tuple(f for f in arm_fields if f not in self.command_fields)
        #: the task has the y row, which the lateral margin's lean drives
        self._y_row = task is not None and 1 in task.rows
        self._use_id = c.arm_torque == "id"
        self._need_dynamics = self.pitch_model.needs_dynamics or self._use_id
        #: a task on the sagittal view that reads its terms (filled for it every tick)
        self._sag_task = task is None and getattr(self.arm_task, "reads_terms", True)
        #: the general tick's sagittal M, h: for the exact pitch model and such a task
        self._sag_dynamics = self.pitch_model.needs_dynamics or (
            self._sag_task and self._need_dynamics
        )
        self._stopping = False  # making a controlled stop (bad measurements)
        self._handover = False  # back from a stop in pitch mode: filtering to the command
        self._wheel_limit = float(np.min(r.wheel_effort))
        lever = r.model.inertias[r.pitch_id].lever
        self._body_com = (float(lever[0]), float(lever[2]))
        #: the wheel torques' cap by the floor's friction (None: none; config traction_mu)
        self.traction = (
            None if c.traction_mu is None else TractionLimit(r, c.traction_mu, self._body_com)
        )
        self._eq_key: tuple[float, float, float] | None = None  # _equilibrium_pitch's inputs
        self._eq_pitch = 0.0
        parts = self.parts()
        self._buf = buf = TickBuffer(r, parts)
        #: the compiled tick's guard (exactly the shipped one: a subclass's own check runs)
        #: screens the sample and loads an accepted one in one call (screen_and_load)
        self._screen_loads = buf.compiled and type(self.guard) is MeasurementGuard
        #: the compiled CoG tick of a planar chain that reads no M, h hands the kernel the
        #: subtree CoM and its Jacobian alone (chain_tail)
        self._chain_tail = self._terms.planar_chain and not self._need_dynamics
        t = buf.own
        self._sag = self._terms.sagittal  # the tick on the sagittal view (the terms' arrays)
        self._c, self._nu, self._q = t.c, t.nu, t.q  # the chart, its rates, (q0, arm)
        self._ref, self._pm = t.ref, t.pm
        self._ref_mv = memoryview(self._ref)  # (the pitch reference's writes)
        self._tau_ff, self._ddnu = t.tau_ff, t.ddnu
        self._eq_follow, self._eq_out = t.eq_follow, t.eq_out
        self.arm_nominal = t.nominal
        self._nu_task, self._nu_arm = self._nu[2:], self._nu[3:]  # views: (dq0, dq), dq
        #: load_measurement's trailing arguments: R, then the chart, rates and planar buffers
        self._load_out = (r.R, self._c, self._nu, self._sag.qr, self._sag.vr, self._q)
        #: the estimator's state arguments: the chart and its rates
        self._est_args = (self._c, self._nu)
        self._posture = np.zeros(n)
        self._default_cmd = Command()
        self._arm_shape = (n,)
        self._ready = False
        self.fallen = False
        self.q0_eq = 0.0
        self._log: dict[str, float] | None = {}
        self._tick_log = self._define_log()
        self._ddqw = self._dw = self._w_cmd = 0.0
        #: the estimator's inputs: the last tick's applied arm torques
        self._est_in = EstimatorInput(self.joint_dob.d_hat, self._tau_ff, n)
        #: "auto" with a task that holds no CoG: the estimator learns only in velocity mode
        self._estimate_in_velocity_mode_only = (
            c.estimator == ESTIMATOR_AUTO and "x_cog" not in self.command_fields
        )
        if self._qp:  # torque bounds by the joint DOB's model, with the ID's feed-forward
            task.attach_joint_observer(self.joint_dob, r.arm_effort,
                                       self._tau_ff if self._use_id else None)  # fmt: skip

    def _load(self, meas: State) -> tuple[np.ndarray, np.ndarray]:
        q, dq = self._arm_arrays(meas)
        if not load_measurement(meas.x, meas.y, meas.psi, meas.q0, meas.theta_r, meas.theta_l,
                                q, meas.v, meas.dpsi, meas.dq0, dq, *self._load_out):  # fmt: skip
            raise TwmmInputError("measurement: values must be finite")
        return self._c, self._nu

    def _arm_arrays(self, meas: State) -> tuple[np.ndarray, np.ndarray]:
        """The measurement's arm angles and rates as float arrays of the arm's size (checked:
        a State of this robot)."""
        if not isinstance(meas, State):
            raise TwmmInputError(f"measurement: expected a State, got {type(meas)}")
        q, dq = meas.q, meas.dq
        shape = self._arm_shape
        if not (type(q) is np.ndarray and type(dq) is np.ndarray and q.dtype is _F64
                and dq.dtype is _F64 and q.shape == shape and dq.shape == shape):  # fmt: skip
            if meas.n_arm != self.n_arm:
                raise TwmmInputError(
                    f"measurement.q: the robot has {self.n_arm} arm joints, got {meas.n_arm}"
                )
            q = as_vector("measurement.q", q, self.n_arm)
            dq = as_vector("measurement.dq", dq, self.n_arm)
        return q, dq

    def _check_command(self, cmd: Command) -> None:
        if cmd.v is not None and (cmd.q0 is not None or cmd.dq0 is not None
                                  or cmd.ddq0 is not None):  # fmt: skip
            set_ = [n for n in ("q0", "dq0", "ddq0") if getattr(cmd, n) is not None]
            raise TwmmInputError(
                f"command.{set_[0]}: velocity mode (command.v set) makes its own pitch "
                f"reference; leave {', '.join(set_)} unset or drop v for pitch mode"
            )
        if self.sagittal and cmd.w is not None and cmd.w != 0.0:
            raise TwmmInputError(
                f"command.w: a robot driven through its sagittal view (sagittal=True) does "
                f"not turn; leave w unset or 0, got {cmd.w!r}"
            )
        for name in self._unread:
            if getattr(cmd, name, None) is not None:
                reads = ", ".join(sorted(self.command_fields))
                raise TwmmInputError(
                    f"command.{name}: the arm task {self.config.arm_task!r} of this robot does "
                    f"not read it (it reads: {reads})"
                )

    def step(self, meas: State, cmd: Command | None = None) -> Torques:
        """Torques for one tick from the measured state and the command (a
        :class:`~twmm_wbc.control.command.Command`)."""
        if not self._ready:
            raise TwmmError(
                f"{type(self).__name__}.step: call reset(measurement) first; it puts the "
                "observers, integrators and the arm task at the initial state"
            )
        if cmd is None:
            cmd = self._default_cmd
        else:
            self._check_command(cmd)
        q, dq = self._arm_arrays(meas)
        buf, guard = self._buf, self.guard
        # a rejected sample is replaced by the guard's prediction (a new state); the compiled
        # tick's guard screens an accepted one into the buffer in the same call
        if self._screen_loads:
            checked = guard.check_by(screen_and_load, meas, (meas.x, meas.y, meas.psi, meas.q0,
                                     meas.theta_r, meas.theta_l, q, meas.v, meas.dpsi, meas.dq0,
                                     dq, buf.f, buf.lay))  # fmt: skip
        else:
            checked = guard.check(meas, q, dq)
        loaded = checked is meas and self._screen_loads
        if checked is not meas:
            meas = checked
            q, dq = self._arm_arrays(meas)
        if guard.stopping or self._stopping:
            cmd = self._stop_command(meas, cmd)
        ee = self.ee_task
        with_ee = ee is not None and ee.active
        if buf.compiled:  # the measurement and Pinocchio's inputs in one call
            if not loaded and not load_inputs(meas.x, meas.y, meas.psi, meas.q0, meas.theta_r,
                                              meas.theta_l, q, meas.v, meas.dpsi, meas.dq0, dq,
                                              buf.f, buf.lay):  # fmt: skip
                raise TwmmInputError("measurement: values must be finite")
            c, nu = self._c, self._nu
        else:
            c, nu = self._load(meas)
        if self.fallen or abs(c.item(3)) > self.config.fall_limit:
            self.fallen = True
            self._log = {"fallen": 1.0}
            return Torques(0.0, 0.0, 0.0, np.zeros(self.n_arm))
        w = cmd.w  # the yaw rate [rad/s]; unset: hold the heading
        if w is None:
            w = 0.0
        elif not (isinstance(w, float) and math.isfinite(w)):
            w = as_scalar("command.w", w)
        self._w_cmd = w
        est = self.estimator
        if (
            est is not None
            and (not self._estimate_in_velocity_mode_only or cmd.v is not None or self._stopping)
            and est.update(*self._est_args, self._est_in)
        ):
            self._model_changed(c)
        if buf.compiled:
            return self._compiled_step(cmd, c, nu, w, with_ee)
        return self._general_step(cmd, c, nu, w, with_ee)

    @property
    def status(self) -> str:
        """``"ok"``, ``"fallen"``, or the measurement guard's ``"predicting"``, ``"stopping"``,
        ``"sensor-fault"`` (see :mod:`twmm_wbc.control.measurement_guard`)."""
        return "fallen" if self.fallen else self.guard.status

    def _cog_cmd(self, axis: int) -> Callable[[], float]:
        """The getter of the CoG task's command on ``axis`` (0 x, 1 y, 2 z) [m]; NaN for a
        row it does not hold (the task and its rows are the controller's from its build)."""
        if axis not in self._task_rows:
            return _nan
        # (a C call, no Python frame a tick: cog3 is the task's buffer view from the build)
        return partial(self._task.cog3.item, axis)

    def _define_log(self) -> TickLog:
        """The log's entries: the pitch command and model, the heading loop, the arm CoG and
        its command, the guard's state, then the balancer's, the lateral margin's, the arm
        task's, the end-effector task's, the estimator's and the traction cap's."""
        return TickLog(
            {
                **pitch_entries(self._ref, self._pm, lambda: float(self._ddqw)),
                "w_cmd": lambda: float(self._w_cmd),
                "w_ref": lambda: float(self.yaw_loop.w_ref),
                "psi_ref": lambda: float(self.yaw_loop.psi_ref),
                "dw_ref": lambda: float(self._dw),
                "x_cog": lambda: float(self._cog_pos[0]),
                "y_cog": lambda: float(self._cog_pos[1]),
                "z_cog": lambda: float(self._cog_pos[2]),
                "x_cog_cmd": self._cog_cmd(0),
                "y_cog_cmd": self._cog_cmd(1),
                "z_cog_cmd": self._cog_cmd(2),
                "fallen": lambda: 0.0,
                "sensor_status": lambda: float(self.guard.severity),
                "rejected": lambda: float(self.guard.rejected),
            },
            partial(_PARTS, self),
        )

    def log(self) -> dict[str, float]:
        """Internals of the last tick: pitch command and model, balancer, heading loop, arm
        CoG and its command, the lateral margin."""
        if self._log is None:
            self._log = self._tick_log.build()
        return dict(self._log)

    def log_values(self, names: tuple[str, ...], out: np.ndarray | list[float]) -> None:
        """The entries ``names`` of :meth:`log` into ``out`` (an array or a list of as many
        floats; NaN for a name the log has not), without building the dict: a runner's
        per-tick columns."""
        self._tick_log.read(names, out, self._log)  # (a fallen tick's, or built: from it)


def __getattr__(name: str):
    """The deprecated ``WholeBodyController`` and ``spatial_measurement``
    (:mod:`twmm_wbc.deprecated`), imported on use."""
    if name in ("WholeBodyController", "spatial_measurement"):
        from .. import deprecated

        return getattr(deprecated, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
