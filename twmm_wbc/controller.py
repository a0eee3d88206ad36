"""The controller: one ``step(measurement, command) -> torques`` per tick, for every robot.

:class:`Controller` balances, drives, turns and holds the arm of a
:class:`~twmm_wbc.spatial_model.Robot` (a mounted arm, the paper robot in 3D), and drives
the paper's planar :class:`~twmm_wbc.model.PlanarRobot` through its sagittal view: given a planar
robot, it builds the 3D model of the same URDF, reads the planar robot's
:class:`~twmm_wbc.state.State` (the state driving straight) as it reads any, and keeps the
base loops a robot that
does not turn has no use for off: ``w`` other than 0 is refused, so the heading loop and the
lateral margin see a heading that stays 0 and ask nothing (the wheels get equal torques); the
velocity loop is the planar one (on the axle's position and speed, no lever, no equilibrium
feed-forward) and the backstepping integral starts at zero, as the paper's controller did.
Its parts:

- the arm task: :class:`~twmm_wbc.cog_task3d.SpatialCoGTask` (the CoG x, y, z; x, z for an arm
  that cannot move it sideways) or a task on the robot's sagittal view (the joint hold,
  ``"hold"``, or a plugin's; a planar-only plugin task runs on the planar robot it was given);
- the balance layer, from the registries and built from the robot's sagittal view: the pitch
  model of the **sagittal projection** (the VDIP of the x, z rows of the arm CoG, eq. 33-35, or
  ``coupling="model"``: the exact rows of the 3D reduced dynamics with the yaw column dropped)
  and the balancer (backstepping, eq. 14-36, 44; pd, lqr or a plugin's);
- the measurement guard (:mod:`twmm_wbc.measurement_guard`): a rejected sample is replaced by
  its prediction, and a controlled stop while the samples stay bad;
- the pitch reference: the command's (pitch mode) or the :class:`VelocityLoop` on the path
  length s = R theta_w and the forward speed v (velocity mode);
- the heading: :class:`~twmm_wbc.yaw.YawLoop`, w or a held heading;
- the wheel DOB of eq. 5-6 with both channels: (R qw_ddot, dw_ref) -> (tau_r, tau_l), clipped
  at the per-wheel limit, and the joint DOB of eq. 45 (optionally on the residual of the 3D
  inverse dynamics, ``arm_torque="id"``).

A tick runs one of two ways: the parts' own methods (any parts: a user's subclass, a plugin,
another arm task or pitch model), or, when the parts are exactly the classes of one of
:data:`~twmm_wbc.compiled_tick.COMPILED_CONFIGURATIONS` (the CoG task or the joint hold with
the other parts built in), the same parts' kernels in one compiled call on one packed buffer
(:mod:`twmm_wbc.compiled_tick`, the only module that knows its layout); both give the same
torques to the last bit. ``WholeBodyController`` and
``SpatialWholeBodyController`` are this class's deprecated names (:mod:`twmm_wbc.deprecated`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

# the built-in parts register themselves on import
from . import (  # noqa: F401
    balance,
    baselines,
    cog_task,
    estimation,
    inertial_estimation,
    joint_hold,
    pitch_model,
    qp,
    spatial_estimation,
)
from .cog_qp3d import SpatialQPCoGTask
from .cog_task import check_solvable
from .cog_task3d import SpatialCoGTask, select_rows
from .command import Command, Torques
from .compiled_tick import (
    TickBuffer,
    hold_tail,
    load_inputs,
    spatial_tail,
    tail_head,
    tail_rest,
)
from .config import AUTO_ESTIMATOR, ESTIMATOR_AUTO, ControllerConfig
from .ee_task import EETask
from .errors import TwmmError, TwmmInputError
from .interfaces import ArmTask, Balancer, Estimator, EstimatorInput, PitchModelSource
from .joint_hold import JointHold
from .lateral import LateralMargin
from .measurement_guard import MeasurementGuard
from .model import PlanarRobot, cog_equilibrium_pitch, cog_equilibrium_rates
from .observers import JointDOB, WheelDOB, wheel_nominal_inertia
from .posture import check_posture
from .registry import ARM_TASKS, BALANCERS, ESTIMATORS, PITCH_MODELS
from .sagittal import sagittal_dynamics
from .spatial_kernels import XZ, id_feedforward, load_measurement, slow_coordinates
from .spatial_model import Robot, spatial_robot_of
from .spatial_terms import SpatialTerms
from .state import State
from .tick_log import TickLog, pitch_entries
from .traction import TractionLimit
from .validation import as_scalar, as_vector, replace_fields
from .velocity import DLEAN, LEAN, VelocityLoop, follow_equilibrium
from .yaw import YawLoop

__all__ = [
    "Command",
    "Controller",
    "ControllerConfig",
    "Torques",
]


class _SagittalTerms:
    """The planar pitch-model sources' view of a 3D tick: ``cog`` (pos, J, mass of the x, z
    rows), ``vr`` (theta_w rate, dq0, dq), and M, h over (theta_w, q0, arm)."""

    class _CoG:
        def __init__(self, mass: float, pos, vel, J, dJdq):
            self.pos, self.vel, self.J, self.dJdq = pos, vel, J, dJdq
            self.mass = mass

    def __init__(self, n_arm: int, mass: float, pos, vel, J, dJdq, vr, qr):
        self.cog = self._CoG(mass, pos, vel, J, dJdq)
        self.vr = vr
        self.qr = qr
        self.M = np.zeros((2 + n_arm, 2 + n_arm))
        self.h = np.zeros(2 + n_arm)


#: the float64 dtype (the fast path of the measurement's check compares it by identity)
_F64 = np.dtype(np.float64)


class Controller:
    """Balance, drive, turn and arm control of a two-wheeled mobile manipulator.

    Args:
        robot: the controller's model of the robot: a
            :class:`~twmm_wbc.spatial_model.Robot`, or the planar
            :class:`~twmm_wbc.model.PlanarRobot`, driven through its sagittal view (see the module
            docstring).
        config: settings (:class:`~twmm_wbc.config.ControllerConfig`; its None fields take the
            robot's defaults); keyword arguments override its fields (e.g.
            ``balancer="lqr"``, ``arm_task="cog"``, or part objects: ``balancer=MyBalancer()``).

    Call :meth:`reset` with the initial measurement (a :class:`~twmm_wbc.state.State`; for
    a planar robot one driving straight, :meth:`~twmm_wbc.state.State.planar`), then
    :meth:`step` every ``dt``. The parts are built by :meth:`_build_parts` (a subclass may
    override it to use its own parts); when they are exactly the classes of a configuration of
    :data:`~twmm_wbc.compiled_tick.COMPILED_CONFIGURATIONS` a tick is one compiled call
    (:attr:`compiled`), else each part's own methods run.

    Attributes:
        robot: the controller's own model (a :class:`Robot`; a copy with the estimate
            when there is an estimator). planar_robot: the planar robot it was given, or None.
        sagittal: whether the robot is driven through its sagittal view (given a planar robot).
    """

    def __init__(self, robot: Robot | PlanarRobot, config: ControllerConfig | None = None,
                 **overrides):  # fmt: skip
        base = config or ControllerConfig()
        if overrides:
            base = replace_fields(base, overrides, "controller option")
        #: driven through its sagittal view: a planar robot, its 3D model built here
        self.sagittal = isinstance(robot, PlanarRobot)
        self.planar_robot: PlanarRobot | None = robot if self.sagittal else None
        if self.sagittal:
            robot = spatial_robot_of(robot)
        self.config = c = base.for_robot(self.sagittal)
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
        t = buf.own
        self._sag = _SagittalTerms(n, r.arm_mass, t.spos, t.svel, t.sJ, t.sdJdq, t.svr, t.qr)
        self._c, self._nu, self._q = t.c, t.nu, t.q  # the chart, its rates, (q0, arm)
        self._ref, self._pm = t.ref, t.pm
        self._tau_ff, self._ddnu = t.tau_ff, t.ddnu
        self._eq_follow, self._eq_out = t.eq_follow, t.eq_out
        self.arm_nominal = t.nominal
        self._nu_task, self._nu_arm = self._nu[2:], self._nu[3:]  # views: (dq0, dq), dq
        #: load_measurement's trailing arguments: R, then the chart, rates and planar buffers
        self._load_out = (r.R, self._c, self._nu, self._sag.qr, self._sag.vr, self._q)
        #: the estimator's state arguments: the sagittal state (theta_w, q0, arm) and rates
        #: for a planar-model one, else the chart and rates
        planar_est = self._estimate_robot is not None
        self._est_args = (self._sag.qr, self._sag.vr) if planar_est else (self._c, self._nu)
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

    def _build_parts(self) -> None:
        """Build the parts from the config: the balancer, the pitch model and the arm task
        from the registries (or the objects the config gives; the balancer and the pitch
        model built from the robot's sagittal view, the arm task the 3D CoG task or a task on
        the sagittal view's reduced state, such as the joint hold; a part that does not run
        on a 3D robot is refused naming its field), the end effector's task below the CoG
        task, the DOBs, the velocity and heading loops, the lateral margin, the measurement
        guard and the model terms (:meth:`parts`)."""
        c, r, n = self.config, self.robot, self.robot.n_arm
        self.balancer: Balancer = BALANCERS.build(c.balancer, r, c, field="balancer")
        self.pitch_model: PitchModelSource = PITCH_MODELS.build(c.coupling, r, c,
                                                                field="coupling")  # fmt: skip
        self.arm_task = self._build_arm_task()
        #: the 3D CoG task (None: the arm task works on the sagittal view)
        self._task: SpatialCoGTask | None = (
            self.arm_task if isinstance(self.arm_task, SpatialCoGTask) else None
        )
        #: "cog-qp": the CoG task's (prioritized) solution through the QP with the limits
        #: the joint hold (None: another arm task)
        self._hold: JointHold | None = (
            self.arm_task if isinstance(self.arm_task, JointHold) else None
        )
        #: the rows (0 x, 1 y, 2 z) the CoG task holds (the log's commands)
        self._task_rows = frozenset(() if self._task is None else self._task.rows.tolist())
        self._qp = isinstance(self.arm_task, SpatialQPCoGTask)
        #: the end-effector task below the CoG task (None: none); idle until set_target
        self.ee_task: EETask | None = None
        if self._task is not None and c.ee is not None and r.ee_frame is not None:
            self.ee_task = EETask(n, self._task.m, c.ee)
        self.wheel_dob = WheelDOB(r.R, r.W, 1.0, 1.0, c.cutoff_translational,
                                  c.cutoff_rotational, c.dt)  # fmt: skip
        self.joint_dob = JointDOB(np.ones(n), c.joint_cutoff, r.arm_effort, c.dt)
        self.velocity_loop = VelocityLoop(c.velocity, c.dt, r.gravity)
        self.yaw_loop = YawLoop(c.yaw, c.dt)
        self.lateral = LateralMargin(r, c.lateral, c.dt)
        self.guard = MeasurementGuard(r, c.guard, c.dt)
        self._terms = SpatialTerms(r)
        #: the payload estimator (None: none), bound to the controller's copy of the robot
        self.estimator: Estimator | None = None
        #: a planar-model estimator's own copy of the planar robot (None: none), whose
        #: estimate the 3D model takes (:meth:`_model_changed`)
        self._estimate_robot: PlanarRobot | None = None
        est = self._estimator_name()
        if est is not None:
            if (
                self.sagittal
                and isinstance(est, str)
                and est in ESTIMATORS
                and ("planar" in ESTIMATORS.robots_of(est))
            ):  # a registered estimator's planar kind (payload-rls, inertial-rls) on the
                # planar robot it was given: the planar controller's estimator, as it was
                r = self._estimate_robot = self.planar_robot.copy()
            self.estimator = ESTIMATORS.build(est, r, c, field="estimator")
            self.estimator.bind(r)

    def _build_arm_task(self) -> ArmTask:
        """The arm task of the config: built for the 3D robot, or, driving a planar robot
        through its sagittal view, a task registered for the planar robot only (a plugin's)
        built for that planar robot (it then runs on the sagittal view's terms)."""
        c = self.config
        name = c.arm_task
        if self.sagittal and isinstance(name, str) and name in ARM_TASKS:
            if "spatial" not in ARM_TASKS.robots_of(name):
                return ARM_TASKS.build(name, self.planar_robot, c, field="arm_task")
        return ARM_TASKS.build(name, self.robot, c, field="arm_task")

    def _estimator_name(self) -> str | Estimator | None:
        """The estimator the config asks for on this robot ("auto": ``"payload-rls"`` on a
        robot with an ``ee`` frame), or None."""
        est = self.config.estimator
        if est == ESTIMATOR_AUTO:
            return AUTO_ESTIMATOR if self._nominal_robot.ee_frame is not None else None
        return est

    def parts(self) -> dict[str, object]:
        """The parts by name: terms, lateral, arm_task, task (the arm task if it is the 3D
        CoG task, else None), hold (the arm task if it is the joint hold, else None),
        velocity_loop, yaw_loop, pitch_model, balancer, wheel_dob, joint_dob, ee_task (or
        None), guard, estimator (or None)."""
        return {"terms": self._terms, "lateral": self.lateral, "arm_task": self.arm_task,
                "task": self._task, "hold": self._hold, "velocity_loop": self.velocity_loop,
                "yaw_loop": self.yaw_loop, "pitch_model": self.pitch_model,
                "balancer": self.balancer, "wheel_dob": self.wheel_dob,
                "joint_dob": self.joint_dob, "ee_task": self.ee_task,
                "guard": self.guard, "estimator": self.estimator}  # fmt: skip

    @property
    def compiled(self) -> bool:
        """Whether a tick is the compiled one (:mod:`twmm_wbc.compiled_tick`; the parts are
        exactly one of its COMPILED_CONFIGURATIONS) or each part's own methods (the general
        path)."""
        return self._buf.compiled

    # ------------------------------------------------------------------ setup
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

    def reset(self, meas: State) -> None:
        """Put every part at the measured state: observers, integrators, the CoG and posture
        the arm holds, the DOBs' nominal inertias at this posture."""
        r = self.robot
        c, nu = self._load(meas)
        if self._task is not None:  # a singular start posture is refused, not a LinAlgError
            check_posture(r, c[6:], key="measurement.q", rows=self._task.rows, limits=False)
        self.guard.reset(meas)
        self._stopping = self._handover = False
        if self.estimator is not None:  # from the prior: the model without a payload
            if self._estimate_robot is not None:  # (on the planar robot's own measurement)
                self.estimator.reset(None, meas)
                self._take_estimate()
            else:
                self.estimator.reset(None, meas)
            self._est_in.tau_arm = np.zeros(self.n_arm)
            self._est_in.tau_w = self._est_in.ddqw = 0.0
        M, h = r.dynamics(c, nu)
        Ms, hs = self._sag.M, self._sag.h
        sagittal_dynamics(M, h, r.R, Ms, hs)
        j_eff, beta = self._wheel_nominal(Ms)
        #: beta of eq. 32 at the reset posture (the exact one, from the model)
        self.beta_true = beta
        #: the lever [m] that makes s + L q0 the balance's slow coordinate (see _pitch_reference)
        self.lever = 0.0 if self.sagittal else r.R / beta
        rot = M[1, 1] * (2.0 * r.R / r.W) ** 2
        self.wheel_dob.dob.set_nominal([j_eff, rot])
        self.wheel_nominal = (j_eff, rot)
        self.arm_nominal[:] = np.diag(M)[3:]
        self.joint_dob.set_nominal(self.arm_nominal)
        dr, dl = meas.wheel_rates(r.R, r.W)
        self.wheel_dob.dob.reset([0.5 * (dr + dl), 0.5 * (dr - dl)])
        self.joint_dob.reset(nu[3:])
        self.balancer.reset(self._sag, meas)
        cog = r.arm_cog(c, nu)
        self._bumpless_start(cog, c, nu, M, h)
        self._posture[:] = c[6:]
        if self._task is not None:
            self._task.reset(cog, c[6:])
        else:
            self.arm_task.reset(self._sag, meas)
        self.q0_eq = self._equilibrium_pitch()
        self._eq_follow[:] = 0.0
        self._eq_follow[LEAN] = self.q0_eq
        self._s0 = self.lever * c[3]
        s_c, v_c = self._slow(c, nu)
        self.velocity_loop.reset(s_c, v_c, c[3], self.q0_eq)
        self.yaw_loop.reset(c[2], nu[1])
        can_lean = self._task is not None and 1 in self._task.rows
        self.lateral.reset(cog, can_lean, c[3], nu[0], nu[1])
        if can_lean:  # the CoG task holds the y the lean starts from
            self._task.hold[1] = self.lateral.y_hold
        task = self._task
        self._buf.set_constants(
            r=r.R, w=r.W, gravity=r.gravity, dt=self.dt, lever=self.lever, s0=self._s0,
            wheel_limit=self._wheel_limit, use_id=float(self._use_id),
            k_posture=task.gains.k_posture if task is not None else 0.0,
            use_posture=float(task is not None and task.uses_posture),
            balance_dt=getattr(self.balancer, "dt", self.dt), dynamics=float(self._need_dynamics),
            iv_pitch=self._terms.iv_pitch,
        )  # fmt: skip
        if self.traction is not None:
            self.traction.reset()
        self.fallen = False
        self._ready = True
        self._log = {}

    def _wheel_nominal(self, Ms: np.ndarray) -> tuple[float, float]:
        """The wheel DOB's nominal translational inertia [kg m^2] and beta from the sagittal
        inertia matrix ``Ms``: the effective one, or with ``wheel_nominal="paper"`` the
        paper's (m_w + m_0 + m_d) R^2."""
        j_eff, beta = wheel_nominal_inertia(Ms)
        if self.config.wheel_nominal == "paper":
            r = self.robot
            j_eff = (r.wheel_mass + r.body_mass + r.arm_mass) * r.R**2
        return j_eff, beta

    def _bumpless_start(self, cog, c: np.ndarray, nu: np.ndarray, M: np.ndarray,
                        h: np.ndarray) -> None:  # fmt: skip
        """The pitch model at the measured state, at rest, and the balancer's start there
        (:meth:`~twmm_wbc.interfaces.Balancer.bumpless_start`: the backstepping law's
        integral starts where it asks no wheel acceleration). Not on a robot driven through
        its sagittal view: the paper's controller starts the integral at zero (exp1-3 are
        pinned so; with the VDIP at q0 = 0 both starts are zero, with the exact coupling
        not)."""
        pm = self._pm
        self.pitch_model.compute(self._sagittal(cog), c[3], np.zeros(self.n_arm), pm)
        if not self.sagittal:
            self.balancer.bumpless_start(pm)

    def _sagittal(self, cog) -> _SagittalTerms:
        """The pitch model's view of this tick: the x, z rows of the arm CoG ``cog`` (the
        sagittal projection) with the arm's mass, and the sagittal state and M, h."""
        sag = self._sag
        select_rows(XZ, cog.pos, cog.vel, cog.J, cog.dJdq, sag.cog.pos, sag.cog.vel,
                    sag.cog.J, sag.cog.dJdq)  # fmt: skip
        sag.cog.mass = self.robot.arm_mass
        return sag

    def _equilibrium_pitch(self, x: float | None = None) -> float:
        """The pitch that balances with zero wheel torque at the arm's current command (its
        CoG x [m] ``x``, default the task's of this tick)."""
        r = self.robot
        if self._task is None:
            return r.static_equilibrium_pitch(self._posture)
        key = (float(self._task.cog3[0]) if x is None else x, r.body_mass, r.arm_mass)
        if key != self._eq_key:  # the x command or a payload moved: recompute
            self._eq_key = key
            self._eq_pitch = cog_equilibrium_pitch(key[1], self._body_com, key[2], key[0])
        return self._eq_pitch

    # ------------------------------------------------------------------ per tick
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
                f"command.w: a robot driven through its sagittal view (a PlanarRobot) does "
                f"not turn; leave w unset or 0, got {cmd.w!r}"
            )
        for name in self._unread:
            if getattr(cmd, name, None) is not None:
                reads = ", ".join(sorted(self.command_fields))
                raise TwmmInputError(
                    f"command.{name}: the arm task {self.config.arm_task!r} of this robot does "
                    f"not read it (it reads: {reads})"
                )

    def _slow(self, c: Sequence[float], nu: Sequence[float]) -> tuple[float, float]:
        """The path length and speed the velocity loop feeds back [m, m/s]: those of the point
        a lever L = R / beta above the axle, s + L q0 and v + L (dq0 - dq0_e), whose
        acceleration by eq. 32 does not depend on the wheel acceleration (docs/robot-3d.md,
        "Velocity mode on a tall robot"); dq0_e is the rate at which the pitch reference
        follows a moving equilibrium alone (:func:`~twmm_wbc.velocity.follow_equilibrium`),
        a planned re-leaning the loop must not damp. ``c``, ``nu``: the chart and rates
        (arrays, or the tick's lists of floats)."""
        return slow_coordinates(self.robot.R, self.lever, self._s0, c, nu,
                                float(self._eq_follow[DLEAN]))  # fmt: skip

    def _equilibrium_rates(self) -> tuple[float, float]:
        """The rate and acceleration of the equilibrium pitch [rad/s, rad/s^2] from the CoG
        task's x command (zero when it has no rate: a held or stepped target)."""
        task = self._task
        dx, ddx = task.x_rates()
        if (dx == 0.0 and ddx == 0.0) or self.sagittal:  # (sagittal: the planar loop's lean)
            return 0.0, 0.0
        r = self.robot
        return cog_equilibrium_rates(r.body_mass, self._body_com, r.arm_mass,
                                     float(task.cog3[0]), dx, ddx)  # fmt: skip

    def _pitch_reference(self, cmd: Command, c, nu) -> None:
        """The pitch reference of this tick into ``_ref``: the command's (pitch mode) or the
        velocity loop's on :meth:`_slow` of the chart ``c`` and rates ``nu``."""
        ref = self._ref
        if cmd.v is None:
            q0, dq0, ddq0 = cmd.q0, cmd.dq0, cmd.ddq0
            q0 = 0.0 if q0 is None else q0
            dq0 = 0.0 if dq0 is None else dq0
            ddq0 = 0.0 if ddq0 is None else ddq0
            if not (isinstance(q0, float) and isinstance(dq0, float)
                    and isinstance(ddq0, float) and math.isfinite(q0 + dq0 + ddq0)):  # fmt: skip
                q0 = as_scalar("command.q0", q0)  # (checked one by one, naming a bad one)
                dq0 = as_scalar("command.dq0", dq0)
                ddq0 = as_scalar("command.ddq0", ddq0)
            if self._handover:  # back from a controlled stop: smoothly to the command
                self._handover = not self.velocity_loop.follow(q0, ref)
                return
            ref[0], ref[1], ref[2] = q0, dq0, ddq0
            return
        loop = self.velocity_loop
        if self._task is not None:
            self.q0_eq = loop.q0_eq = self._equilibrium_pitch()
            loop.dq0_eq, loop.ddq0_eq = self._equilibrium_rates()
            follow_equilibrium(float(loop.gains.omega_f), self.dt, self._eq_follow, loop.q0_eq,
                               loop.dq0_eq, loop.ddq0_eq, self._eq_out)  # fmt: skip
        s, v = self._slow(self._c, self._nu)
        loop.pitch_reference(s, v, self._speed_command(cmd.v), ref)

    @staticmethod
    def _speed_command(v: object) -> float:
        """The command's speed v [m/s], checked finite."""
        if isinstance(v, float) and math.isfinite(v):
            return v
        return as_scalar("command.v", v)

    def step(self, meas: State, cmd: Command | None = None) -> Torques:
        """Torques for one tick from the measured state and the command (a
        :class:`~twmm_wbc.command.Command`)."""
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
        # a rejected sample is replaced by the guard's prediction (a new state)
        checked = self.guard.check(meas, q, dq)
        if checked is not meas:
            meas = checked
            q, dq = self._arm_arrays(meas)
        if self.guard.stopping or self._stopping:
            cmd = self._stop_command(meas, cmd)
        ee = self.ee_task
        with_ee = ee is not None and ee.active
        buf = self._buf
        if buf.compiled:  # the measurement and Pinocchio's inputs in one call
            if not load_inputs(meas.x, meas.y, meas.psi, meas.q0, meas.theta_r, meas.theta_l, q,
                               meas.v, meas.dpsi, meas.dq0, dq, buf.f, buf.lay):  # fmt: skip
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

    def _arm_accelerations(self, cmd: Command, c: np.ndarray, nu: np.ndarray,
                           with_ee: bool) -> np.ndarray:  # fmt: skip
        """The arm task's accelerations over (q0, arm) [rad/s^2] of this tick (the general
        path): the CoG task (with the lateral margin's lean, the end effector's correction in
        its null space and, for "cog-qp", the QP's limits) or a task on the sagittal view (the
        joint hold, a plugin's; with the tick's sagittal terms if it reads them)."""
        task, terms, r = self._task, self._terms, self.robot
        if task is None:
            sag = self._sagittal(terms.cog) if self._sag_task else self._sag
            return self.arm_task.accelerations(sag, sag.qr, sag.vr, cmd)
        task.set_command(cmd)
        if self._y_row and getattr(cmd, "y_cog", None) is None:
            lat = self.lateral
            task.set_lateral(lat.y_cog_cmd, lat.dy_cog_cmd, lat.ddy_cog_cmd)
        limit = with_ee and self._qp  # "cog-qp" with the end effector: the QP limits it
        qdd = (task.target if limit else task.step)(terms.cog, self._q, self._nu_task)
        if with_ee:  # below the CoG task, in its null space
            qdd = self.ee_task.step(terms, c, nu, self._nu_task, r.R * self._ddqw, self._dw,
                                    task.jacobian, task.w_inv, qdd)  # fmt: skip
        if limit:
            qdd = task.limit(self._q, self._nu_task, qdd)
        return qdd

    def _general_step(self, cmd: Command, c: np.ndarray, nu: np.ndarray, w_cmd: float,
                      with_ee: bool) -> Torques:  # fmt: skip
        """One tick through each part's own methods (any parts), at the yaw rate command
        w_cmd [rad/s]."""
        r, sag, terms = self.robot, self._sag, self._terms
        cl, nl = c.tolist(), nu.tolist()  # the scalars as Python floats (faster arithmetic)
        q0, dq0 = cl[3], nl[2]
        terms.update(c, nu, self._need_dynamics, with_ee)
        cog = terms.cog
        if self._sag_dynamics:  # for the exact pitch model and a task on the sagittal view
            sagittal_dynamics(terms.M, terms.h, r.R, sag.M, sag.h)
        # heading and lateral margin: the yaw rate the margin allows, the CoG lean it asks
        w_max = self.lateral.update(cog, q0, nl[0], self.yaw_loop.w_ref)
        ddq_arm = self._arm_accelerations(cmd, c, nu, with_ee)[1:]
        # balance layer on the sagittal projection (eq. 32-36)
        self._pitch_reference(cmd, cl, nl)
        dw = self.yaw_loop.yaw_acceleration(cl[2], nl[1], w_cmd, w_max)
        pm = self._pm
        self.pitch_model.compute(self._sagittal(cog), q0, ddq_arm, pm)
        ddqw = self.balancer.wheel_acceleration(q0, dq0, self._ref, pm)
        # the wheel DOB's two channels (eq. 5-6)
        dr = (nl[0] + 0.5 * r.W * nl[1]) / r.R
        dl = (nl[0] - 0.5 * r.W * nl[1]) / r.R
        tau_r, tau_l = self.wheel_dob.clipped_torques(r.R * ddqw, dw, dr, dl, self._wheel_limit)
        # arm joint DOB (eq. 45), alone or on the residual of the 3D inverse dynamics
        if self._use_id:
            ddq0 = pm[0] - pm[1] * ddqw - pm[2]  # the predicted pitch (eq. 32)
            id_feedforward(terms.M, terms.h, r.R * ddqw, dw, ddq0, ddq_arm, self.arm_nominal,
                           self._ddnu, self._tau_ff)  # fmt: skip
        tau_arm = np.empty(self.n_arm)
        self.joint_dob.torques(self._nu_arm, ddq_arm, self._tau_ff, tau_arm)
        return self._torques(ddqw, dw, tau_r, tau_l, tau_arm)

    def _compiled_step(self, cmd: Command, c: np.ndarray, nu: np.ndarray, w_cmd: float,
                       with_ee: bool) -> Torques:  # fmt: skip
        """One tick of the compiled parts (:mod:`twmm_wbc.compiled_tick`): Pinocchio's terms,
        the command's checks, then one :func:`~twmm_wbc.compiled_tick.spatial_tail` call;
        ``with_ee`` (an active end-effector target) or "cog-qp": ``tail_head``, the end
        effector's terms and task, the QP's limits, then ``tail_rest`` on the accelerations."""
        r, terms, task, buf = self.robot, self._terms, self._task, self._buf
        Mf, hf, oM, Js = terms.pinocchio_terms(c, nu, self._need_dynamics, False, with_ee)
        chain = terms.planar_chain and not with_ee
        if task is None:
            return self._compiled_hold_step(cmd, w_cmd, Mf, hf, oM, Js, chain)
        hold_cmd = task.unset(cmd)
        if not hold_cmd:
            task.read_command(cmd)
        lean_cmd = self._y_row and getattr(cmd, "y_cog", None) is None
        v_cmd = cmd.v
        velocity_mode = v_cmd is not None
        if velocity_mode:
            v_cmd = self._speed_command(v_cmd)
            loop = self.velocity_loop
            if hold_cmd:  # the held CoG, at rest
                q0_eq = self._equilibrium_pitch(task.hold.item(0))
                dq0_eq = ddq0_eq = 0.0
            else:
                q0_eq = self._equilibrium_pitch()
                dq0_eq, ddq0_eq = self._equilibrium_rates()
            self.q0_eq = loop.q0_eq = q0_eq
            loop.dq0_eq, loop.ddq0_eq = dq0_eq, ddq0_eq
        else:
            self._pitch_reference(cmd, c, nu)
            v_cmd = q0_eq = dq0_eq = ddq0_eq = 0.0
        tau_arm = np.empty(self.n_arm)
        f, lay, com = buf.f, buf.lay, terms.com_terms
        masses = (r.body_mass, r.arm_mass, r.total_mass)
        if with_ee or self._qp:  # the CoG task, the end effector's in its null space, the QP
            w_max, V, det = tail_head(f, lay, Mf, hf, oM, *com, Js, *masses, chain, hold_cmd,
                                      lean_cmd)  # fmt: skip
            task.V = V
            if not det > 1e-18:
                check_solvable(det)
            qdd = task.solution
            if with_ee:
                terms.ee_terms(c)
                qdd = self.ee_task.step(terms, c, nu, self._nu_task, r.R * self._ddqw, self._dw,
                                        task.jacobian, task.w_inv, qdd)  # fmt: skip
            if self._qp:  # the QP's solution nearest it within the limits
                qdd = task.limit(self._q, self._nu_task, qdd)
            ddqw, tau_r, tau_l, dw = tail_rest(f, lay, qdd, masses[1], velocity_mode, True,
                                               q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd, w_max,
                                               tau_arm)  # fmt: skip
        else:
            ddqw, tau_r, tau_l, dw, V, det = spatial_tail(
                f, lay, Mf, hf, oM, *com, Js, *masses, chain, hold_cmd, lean_cmd, velocity_mode,
                q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd, tau_arm)  # fmt: skip
            task.V = V
            if not det > 1e-18:
                check_solvable(det)
        self._sag.cog.mass = terms.cog.mass = masses[1]
        return self._torques(ddqw, dw, tau_r, tau_l, tau_arm)

    def _compiled_hold_step(self, cmd: Command, w_cmd: float, Mf: np.ndarray, hf: np.ndarray,
                            oM: np.ndarray, Js: np.ndarray, chain: bool) -> Torques:  # fmt: skip
        """The compiled tick of the joint hold (:func:`~twmm_wbc.compiled_tick.hold_tail`)
        after Pinocchio's terms ``Mf``, ``hf``, ``oM``, ``Js`` (``chain``: the planar
        chain's): the pitch reference of pitch
        mode here, velocity mode's in the kernel about the loop's equilibrium (which the hold
        does not move)."""
        r, buf, loop = self.robot, self._buf, self.velocity_loop
        q_cmd = self._hold.command(cmd)
        v_cmd = cmd.v
        velocity_mode = v_cmd is not None
        if velocity_mode:
            v_cmd = self._speed_command(v_cmd)
            q0_eq, dq0_eq, ddq0_eq = float(loop.q0_eq), float(loop.dq0_eq), float(loop.ddq0_eq)
        else:
            self._pitch_reference(cmd, self._c, self._nu)
            v_cmd = q0_eq = dq0_eq = ddq0_eq = 0.0
        tau_arm = np.empty(self.n_arm)
        arm_mass = r.arm_mass
        ddqw, tau_r, tau_l, dw = hold_tail(
            buf.f, buf.lay, Mf, hf, oM, *self._terms.com_terms, Js, r.body_mass, arm_mass,
            r.total_mass, chain, q_cmd, velocity_mode, q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd,
            tau_arm)  # fmt: skip
        self._sag.cog.mass = self._terms.cog.mass = arm_mass
        return self._torques(ddqw, dw, tau_r, tau_l, tau_arm)

    def _torques(self, ddqw: float, dw: float, tau_r: float, tau_l: float,
                 tau_arm: np.ndarray) -> Torques:  # fmt: skip
        """Keep what :meth:`log` and the next tick read; the tick's torques (the wheels'
        capped by :attr:`traction`, the cap fed back to the wheel DOB)."""
        self._ddqw, self._dw = ddqw, dw
        self._cog_pos = pos = self._terms.cog.pos
        if self.traction is not None:
            c, nu = self._c, self._nu
            tau_r, tau_l = self.traction.limit(tau_r, tau_l, c.item(3), pos.item(1), pos.item(2),
                                               nu.item(0), nu.item(1))  # fmt: skip
            if self.traction.limited:
                self.wheel_dob.applied(tau_r, tau_l)
        self._log = None
        out = self.guard.applied(Torques(tau_r + tau_l, tau_r, tau_l, tau_arm))
        est_in = self._est_in
        est_in.tau_arm, est_in.tau_w, est_in.ddqw = out.tau_arm, out.tau_w, ddqw
        return out

    def _take_estimate(self) -> None:
        """The 3D model takes the planar-model estimator's estimate: the link inertias of its
        planar robot, each joint's by name (the body, the links, the payload in the last
        link's)."""
        self.robot.take_inertias(self._estimate_robot.model)

    def _model_changed(self, c: np.ndarray) -> None:
        """The estimator wrote a new estimate into the model (the tick's terms and masses
        read it from there; a planar-model one's first taken into the 3D model): refresh
        what :meth:`reset` read from the model, the DOBs' nominal inertias at the chart ``c``
        (the rotational channel's kept, as the planar controller's), the body's CoM and the
        equilibrium lean (the CoG task's follows the masses by itself; the others' is the
        static equilibrium at the measured posture, as the planar controller's)."""
        if self._estimate_robot is not None:
            self._take_estimate()
        r = self.robot
        lever = r.model.inertias[r.pitch_id].lever
        self._body_com = (float(lever[0]), float(lever[2]))
        self._eq_key = None
        if self._task is None:
            self.q0_eq = self.velocity_loop.q0_eq = r.static_equilibrium_pitch(c[6:])
        M, _ = r.dynamics(c, np.zeros(r.n))
        Ms, hs = np.zeros_like(self._sag.M), np.zeros_like(self._sag.h)
        sagittal_dynamics(M, np.zeros(r.n), r.R, Ms, hs)
        j_eff, _ = self._wheel_nominal(Ms)
        self.wheel_nominal = (j_eff, self.wheel_nominal[1])
        self.wheel_dob.dob.set_nominal(list(self.wheel_nominal))
        self.arm_nominal[:] = np.diag(M)[3:]
        self.joint_dob.set_nominal(self.arm_nominal)

    def _stop_command(self, meas: State, cmd: Command) -> Command:
        """The command of a controlled stop while the guard says so (velocity mode at rest,
        the heading held, the arm's command kept); after it, ``cmd`` with a hand-back."""
        if not self.guard.stopping:  # the samples are good again: hand back to the command
            self._stopping = False
            self._handover = cmd.v is None
            return cmd
        if not self._stopping and cmd.v is None:  # the loop starts from pitch mode
            s, v = self._slow(meas.chart(), meas.rates())
            self.velocity_loop.reset(s, v, float(self._ref[0]), self.q0_eq)
        self._stopping = True
        names = {f.name for f in dataclasses.fields(cmd)}
        stop = {"v": 0.0, "q0": None, "dq0": None, "ddq0": None}
        if "w" in names:
            stop["w"] = None
        return dataclasses.replace(cmd, **stop)

    @property
    def status(self) -> str:
        """``"ok"``, ``"fallen"``, or the measurement guard's ``"predicting"``, ``"stopping"``,
        ``"sensor-fault"`` (see :mod:`twmm_wbc.measurement_guard`)."""
        return "fallen" if self.fallen else self.guard.status

    def _cog_cmd(self, axis: int) -> float:
        """The CoG task's command on ``axis`` (0 x, 1 y, 2 z) [m]; NaN for a row it does not
        hold."""
        if axis not in self._task_rows:
            return math.nan
        return float(self._task.cog3[axis])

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
                "x_cog_cmd": lambda: self._cog_cmd(0),
                "y_cog_cmd": lambda: self._cog_cmd(1),
                "z_cog_cmd": lambda: self._cog_cmd(2),
                "fallen": lambda: 0.0,
                "sensor_status": lambda: float(self.guard.severity),
                "rejected": lambda: float(self.guard.rejected),
            },
            lambda: (
                self.balancer,
                self.lateral,
                self.arm_task,
                self.ee_task,
                self.estimator,
                self.traction,
            ),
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
        from . import deprecated

        return getattr(deprecated, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
