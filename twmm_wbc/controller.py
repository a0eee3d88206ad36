"""The whole-body controller: one ``step(measurement, command) -> torques`` per control tick.

It composes parts behind the interfaces of :mod:`twmm_wbc.interfaces` (see
``docs/architecture.md`` for the data flow): the model terms once per tick; the arm task's joint
accelerations; the pitch model (eq. 32); the balancer's wheel acceleration (eq. 36); the wheel
DOB (eq. 5-6) and the joint DOB (eq. 45) that make both real. The parts are chosen by name from
:mod:`twmm_wbc.registry` or passed as objects, and built once in ``__init__``.
"""

from __future__ import annotations

import math

import numpy as np

# the built-in parts register themselves on import (in this order)
from . import (  # noqa: F401
    balance,
    baselines,
    cog_task,
    estimation,
    inertial_estimation,
    joint_hold,
    pitch_model,
    qp,
)
from .balance import BacksteppingBalancer
from .command import ARM_COMMAND_FIELDS, Command, Torques
from .config import ARM_TORQUES, AUTO_ESTIMATOR, ESTIMATOR_AUTO, WHEEL_NOMINALS, ControllerConfig
from .errors import TwmmError, TwmmInputError
from .interfaces import ArmTask, Balancer, Estimator, EstimatorInput, PitchModelSource
from .measurement_guard import MeasurementGuard
from .model import Robot
from .observers import JointDOB, WheelDOB, wheel_nominal_inertia
from .posture import check_posture
from .registry import ARM_TASKS, BALANCERS, ESTIMATORS, PITCH_MODELS
from .state import PhysicalState
from .tick_log import TickLog, pitch_entries
from .validation import as_scalar, positive_vector, replace_fields
from .velocity import VelocityGains, VelocityLoop

__all__ = [
    "ARM_TORQUES",
    "WHEEL_NOMINALS",
    "BacksteppingBalancer",
    "Command",
    "ControllerConfig",
    "Torques",
    "VelocityGains",
    "WholeBodyController",
]


def _build(value, registry, robot: Robot, config: ControllerConfig, field_name: str):
    """A part from a registered name (built by its factory) or the object itself."""
    return registry.build(value, robot, config, field=field_name)


class WholeBodyController:
    """Balance + arm control of a two-wheeled mobile manipulator.

    Args:
        robot: the controller's model of the robot (may differ from the plant's).
        config: settings; keyword arguments override its fields (e.g. ``balancer="lqr"``,
            ``arm_task="cog"``, or part objects: ``balancer=MyBalancer()``).

    The parts are built here; call :meth:`reset` with the initial measurement, then
    :meth:`step` every ``dt``.
    """

    def __init__(self, robot: Robot, config: ControllerConfig | None = None, **overrides):
        base = config or ControllerConfig()
        if overrides:
            base = replace_fields(base, overrides, "controller option")
        self.config = c = base
        self.estimator: Estimator | None = None
        self._nominal_robot = robot  # as given (without an estimate)
        est = c.estimator
        auto = est == ESTIMATOR_AUTO
        if auto:
            est = AUTO_ESTIMATOR if robot.ee_frame is not None else None
        if est is not None:  # the estimate goes into the model: the controller's own
            robot = robot.copy()
            self.estimator = _build(est, ESTIMATORS, robot, c, "estimator")
            self.estimator.bind(robot)
        self.robot = robot
        self.dt = c.dt
        r = robot
        self.balancer: Balancer = _build(c.balancer, BALANCERS, r, c, "balancer")
        self.arm_task: ArmTask = _build(c.arm_task, ARM_TASKS, r, c, "arm_task")
        #: "auto" with a task that holds no CoG: the estimator learns only in velocity mode
        self._estimate_in_velocity_mode_only = auto and "x_cog" not in self.arm_task.command_fields
        self.pitch_model: PitchModelSource = _build(c.coupling, PITCH_MODELS, r, c, "coupling")
        # nominal inertias depend on the posture: placeholders here, the values at reset
        self.wheel_dob = WheelDOB(r.R, r.tread, 1.0, 1.0, c.cutoff_translational,
                                  c.cutoff_rotational, c.dt)  # fmt: skip
        self.joint_dob = JointDOB(np.ones(r.n_arm), c.cutoff_joint, r.arm_effort, c.dt)
        self.arm_task.attach_joint_observer(self.joint_dob, r.arm_effort)
        self.velocity_loop = VelocityLoop(c.velocity, c.dt, r.gravity)
        self.guard = MeasurementGuard(r, c.guard, c.dt)
        self._stopping = False  # making a controlled stop (bad measurements)
        self._handover = False  # after one: the pitch reference filtered back to the command
        # M and h are read only by the exact coupling and the inverse-dynamics arm torque;
        # otherwise the tick skips CRBA and RNEA
        self._inverse_dynamics = c.arm_torque == "id"
        self._need_dynamics = self.pitch_model.needs_dynamics or self._inverse_dynamics
        self._foreign = tuple(
            f for f in ARM_COMMAND_FIELDS if f not in self.arm_task.command_fields
        )
        # per-tick buffers (the hot path allocates only its outputs)
        n = r.n
        self._qr = np.zeros(n)
        self._vr = np.zeros(n)
        self._dq_arm = self._vr[2:]  # arm rates (a view)
        self._terms = r.new_terms()
        self._ref = np.zeros(3)  # pitch reference (q0, dq0, ddq0)
        self._pm = np.zeros(3)  # pitch model (gamma, beta, eta)
        self._ddq_full = np.zeros(n)
        self._tau_ff = np.zeros(r.n_arm)
        self._half_wheel_effort = 0.5 * r.wheel_effort
        self._default_cmd = Command()
        self._ready = False
        self.fallen = False
        self._log: dict[str, float] | None = {}
        self._tick_log = self._define_log()
        self._ddqw = 0.0  # the last wheel acceleration reference [rad/s^2]
        self._est_in = EstimatorInput(self.joint_dob.d_hat, self._tau_ff, r.n_arm)
        # velocity mode leans about the static equilibrium the arm task implies; a task whose
        # equilibrium moves with its command (the CoG tasks) is read every tick
        self._eq_follows = bool(self.arm_task.equilibrium_follows_command)
        self.q0_eq = 0.0  # the static-equilibrium pitch of the last update [rad]

    # ------------------------------------------------------------------ setup
    def reset(self, meas: PhysicalState) -> None:
        """Put every part at the measured state: observers, integrators, the posture and CoG
        the arm task holds, the nominal inertias of the DOBs at this posture."""
        r = self.robot
        qr, vr = r.reduced(meas)
        if "x_cog" in getattr(self.arm_task, "command_fields", ()):  # a singular start: refused
            check_posture(r, qr[2:], key="measurement.q", limits=False)
        if self.estimator is not None:  # from the prior: the model without a payload
            self.estimator.reset(None, meas)
            self._terms.cog.mass = r.arm_mass
            self._est_in.ddq_arm = np.zeros(r.n_arm)
            self._est_in.ddqw = 0.0
            self._est_in.tau_arm = np.zeros(r.n_arm)
            self._tau_ff[:] = 0.0
        terms = r.terms(qr, vr)
        rot = (
            2.0 * r.model.inertias[r.wheel_ids[0]].inertia[1, 1]
            + r.yaw_inertia(qr) * (2.0 * r.R / r.tread) ** 2
        )
        self._set_nominal_inertias(terms.M, rot)
        self.wheel_dob.reset(vr[0], 0.0)
        self.joint_dob.reset(vr[2:])
        self.balancer.reset(terms, meas)
        self.arm_task.reset(terms, meas)
        self.q0_eq = self.arm_task.equilibrium_pitch(r, qr)
        self.velocity_loop.reset(meas.x, meas.dx, meas.q0, self.q0_eq)
        self.guard.reset(meas)
        self._stopping = False
        self._handover = False
        self.fallen = False
        self._ready = True
        self._log = {}

    def _set_nominal_inertias(self, M: np.ndarray, rot: float) -> None:
        """The DOBs' nominal inertias from the reduced inertia matrix ``M`` at the current
        posture: the wheels' effective translational inertia (or the paper's
        (M + m0 + m_d) R^2), the rotational channel's ``rot`` [kg m^2], the arm's diagonal."""
        r = self.robot
        j_eff, self.beta_true = wheel_nominal_inertia(M)
        if self.config.wheel_nominal == "paper":
            j_eff = (r.wheel_mass + r.body_mass + r.arm_mass) * r.R**2
        self.wheel_nominal_inertia = j_eff
        self.wheel_dob.dob.set_nominal([j_eff, rot])
        self.arm_nominal = positive_vector("arm nominal inertia", np.diag(M)[2:].copy())
        self.joint_dob.set_nominal(self.arm_nominal)

    # ------------------------------------------------------------------ per tick
    def _check_command(self, cmd: Command) -> None:
        """Refuse fields the current mode or arm task does not read."""
        if cmd.v is not None and (cmd.q0 is not None or cmd.dq0 is not None
                                  or cmd.ddq0 is not None):  # fmt: skip
            set_ = [n for n in ("q0", "dq0", "ddq0") if getattr(cmd, n) is not None]
            raise TwmmInputError(
                f"command.{set_[0]}: velocity mode (command.v set) makes its own pitch "
                f"reference; leave {', '.join(set_)} unset or drop v for pitch mode"
            )
        if cmd.w is not None and cmd.w != 0.0:
            raise TwmmInputError(
                f"command.w: the planar robot does not turn; leave w unset or 0, got {cmd.w!r}"
            )
        for name in self._foreign:
            if getattr(cmd, name) is not None:
                task = self.arm_task.name or type(self.arm_task).__name__
                reads = ", ".join(sorted(self.arm_task.command_fields)) or "none"
                raise TwmmInputError(
                    f"command.{name}: the arm task {task!r} does not read it (it reads: {reads})"
                )

    def _pitch_reference(self, cmd: Command, vr: np.ndarray) -> None:
        """Fill the pitch reference (q0, dq0, ddq0) from the command (pitch mode) or from the
        velocity loop (velocity mode)."""
        ref = self._ref
        if self._eq_follows and (self._stopping or cmd.v is not None):
            self.q0_eq = self.velocity_loop.q0_eq = self.arm_task.equilibrium_pitch(
                self.robot, self._qr
            )
        if self._stopping:  # controlled stop: brake the base to rest, keep balancing
            self.velocity_loop.pitch_reference(self.guard.x, self.guard.dx, 0.0, ref)
            return
        if cmd.v is None:
            q0, dq0, ddq0 = cmd.q0, cmd.dq0, cmd.ddq0
            q0 = 0.0 if q0 is None else q0
            dq0 = 0.0 if dq0 is None else dq0
            ddq0 = 0.0 if ddq0 is None else ddq0
            try:
                ok = math.isfinite(q0 + dq0 + ddq0)
            except TypeError:
                ok = False
            if not ok:  # name the bad field
                for n, x in (("q0", q0), ("dq0", dq0), ("ddq0", ddq0)):
                    as_scalar(f"command.{n}", x)
            if self._handover:  # back from a controlled stop: smoothly to the command
                self._handover = not self.velocity_loop.follow(q0, ref)
                return
            ref[0] = q0
            ref[1] = dq0
            ref[2] = ddq0
            return
        v_cmd = as_scalar("command.v", cmd.v)
        self.velocity_loop.pitch_reference(self.guard.x, self.guard.dx, v_cmd, ref)

    def step(self, meas: PhysicalState, cmd: Command | None = None) -> Torques:
        """Torques for one tick from the measured state and the command."""
        if not self._ready:
            raise TwmmError(
                "WholeBodyController.step: call reset(measurement) first; it puts the "
                "observers, integrators and the arm task at the initial state"
            )
        r = self.robot
        if cmd is None:
            cmd = self._default_cmd
        else:
            self._check_command(cmd)
        # the measurement into the reduced state; a rejected sample is replaced by a prediction
        qr, vr = self._qr, self._vr
        guard = self.guard
        guard.load(meas, qr, vr)
        q0, dq0 = qr[1], vr[1]
        if guard.stopping:
            if not self._stopping and cmd.v is None:  # the loop starts from pitch mode
                self.velocity_loop.reset(guard.x, guard.dx, float(self._ref[0]), self.q0_eq)
            self._stopping = True
        elif self._stopping:  # the samples are good again: hand back to the command
            self._stopping = False
            self._handover = cmd.v is None
        if self.fallen or abs(q0) > self.config.fall_limit:
            self.fallen = True
            self._log = {"fallen": 1.0}
            return Torques(0.0, 0.0, 0.0, np.zeros(r.n_arm))
        if (
            self.estimator is not None
            and (not self._estimate_in_velocity_mode_only or cmd.v is not None or self._stopping)
            and self.estimator.update(qr, vr, self._est_in)
        ):
            self._model_changed(qr)
        terms = r._terms_into(qr, vr, self._terms, self._need_dynamics)
        # arm: accelerations over (q0, arm); the q0 entry is what the arm's solution implies
        # for the passive pitch (~0 with w11 large)
        ddq_arm = self.arm_task.accelerations(terms, qr, vr, cmd)[1:]
        # balance layer: pitch reference, pitch model (eq. 32), wheel acceleration (eq. 36)
        self._pitch_reference(cmd, vr)
        pm = self._pm
        self.pitch_model.compute(terms, q0, ddq_arm, pm)
        ddqw = self.balancer.wheel_acceleration(q0, dq0, self._ref, pm)
        # wheel DOB (eq. 5-6): (dv, dw) -> per-wheel torques, clipped
        dth = vr[0]
        tau_r, tau_l = self.wheel_dob.clipped_torques(r.R * ddqw, 0.0, dth, dth,
                                                      self._half_wheel_effort)  # fmt: skip
        # arm joint-space DOB (eq. 45), alone (the paper) or on the residual of inverse dynamics
        tau_ff = self._tau_ff
        if self._inverse_dynamics:
            ddq_full = self._ddq_full
            ddq_full[0] = ddqw
            ddq_full[1] = pm[0] - pm[1] * ddqw - pm[2]  # predicted pitch (eq. 32)
            ddq_full[2:] = ddq_arm
            tau_ff[:] = terms.M[2:] @ ddq_full + terms.h[2:] - self.arm_nominal * ddq_arm
        tau_arm = np.empty(r.n_arm)
        self.joint_dob.torques(self._dq_arm, ddq_arm, tau_ff, tau_arm)
        self._ddqw = ddqw
        est_in = self._est_in
        est_in.ddq_arm = ddq_arm
        est_in.ddqw = ddqw
        est_in.tau_arm = tau_arm
        est_in.tau_w = tau_r + tau_l
        self._log = None  # log() builds the dict from the buffers of this tick
        return guard.applied(Torques(tau_r + tau_l, tau_r, tau_l, tau_arm))

    def _model_changed(self, qr: np.ndarray) -> None:
        """The estimator wrote a new estimate into the model: refresh what was read from the
        model outside the tick's terms: the arm mass m_d of the terms (the VDIP, eq. 9), the
        DOBs' nominal inertias and the static-equilibrium lean of velocity mode."""
        r = self.robot
        self._terms.cog.mass = r.arm_mass
        # the DOBs' nominal inertias: as at reset, with the payload (a load at the end effector
        # can multiply the last joint's inertia, which a DOB designed without it does not
        # tolerate); the rotational channel's is kept
        self._set_nominal_inertias(r.mass_matrix(qr), float(self.wheel_dob.dob.nominal[1]))
        if not self._eq_follows:  # (one that follows its command is read every tick)
            self.q0_eq = self.velocity_loop.q0_eq = self.arm_task.equilibrium_pitch(r, qr)

    @property
    def status(self) -> str:
        """``"ok"``, ``"fallen"``, or the measurement guard's ``"predicting"``, ``"stopping"``,
        ``"sensor-fault"`` (see :mod:`twmm_wbc.measurement_guard`)."""
        return "fallen" if self.fallen else self.guard.status

    def _define_log(self) -> TickLog:
        """The log's entries: the pitch command and model, the arm CoG and its command, the
        guard's state, then the balancer's, the arm task's and the estimator's."""
        return TickLog(
            {
                **pitch_entries(self._ref, self._pm, lambda: float(self._ddqw)),
                "x_cog": lambda: float(self._terms.cog.pos[0]),
                "z_cog": lambda: float(self._terms.cog.pos[1]),
                "x_cog_cmd": lambda: float(self.arm_task.cog_command()[0]),
                "z_cog_cmd": lambda: float(self.arm_task.cog_command()[1]),
                "fallen": lambda: 0.0,
                "sensor_status": lambda: float(self.guard.severity),
                "rejected": lambda: float(self.guard.rejected),
            },
            lambda: (self.balancer, self.arm_task, self.estimator),
        )

    def log(self) -> dict[str, float]:
        """Internals of the last tick (pitch command, pitch model, z1, sigma, V2, arm CoG)."""
        if self._log is None:
            self._log = self._tick_log.build()
        return dict(self._log)

    def log_values(self, names: tuple[str, ...], out: np.ndarray | list[float]) -> None:
        """The entries ``names`` of :meth:`log` into ``out`` (an array or a list of as many
        floats; NaN for a name the log has not), without building the dict: a runner's
        per-tick columns."""
        self._tick_log.read(names, out, self._log)  # (a fallen tick's, or built: from it)
