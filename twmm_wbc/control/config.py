"""The controller's settings, :class:`ControllerConfig`: one for every robot. Its fields are the
option names of ``Controller(...)``, the scenario's ``[controller]`` keys and the ``twmm``
flags; a field left None takes its robot's default (:meth:`ControllerConfig.for_robot`)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from ..errors import TwmmInputError
from ..validation import one_of, positive_fields
from .balance import BalanceGains
from .baselines import LQRWeights, PDGains
from .cog_kernels import CoGGains
from .ee_task import EETaskGains
from .inertial_estimation import InertialRLSConfig
from .interfaces import ArmTask, Balancer, Estimator, PitchModelSource
from .lateral import LateralGains
from .measurement_guard import GuardConfig
from .payload_config import PayloadRLSConfig
from .registry import ARM_TASKS, BALANCERS, ESTIMATORS, PITCH_MODELS
from .velocity import VelocityGains
from .yaw import YawGains

#: Arm torque realisations: the paper's joint DOB alone, or inverse dynamics + DOB on the rest.
ARM_TORQUES = ("dob", "id")
#: The default ``estimator``: the payload estimator where the issue wants it (see
#: :class:`ControllerConfig`).
ESTIMATOR_AUTO = "auto"
#: The estimator ``"auto"`` builds.
AUTO_ESTIMATOR = "payload-rls"
#: Nominal inertia of the wheel DOB: effective, from the model; or the paper's (M+m0+m_d) R^2.
WHEEL_NOMINALS = ("model", "paper")
#: The velocity loop's gains on a 3D robot: the paper robot's with a stiffer position term (its
#: kx = 0.3 1/s^2 with kv = 4 1/s has a 13 s pole: a push of 20 N for 0.2 s left the Z1 12 cm
#: off its spot 7 s later); kx = 4, kv = 6, ki = 0.5 bring it back to 1 cm in 10 s. A speed
#: command's reference is jerk limited (0.6 m/s^3; 1.5 made the wheels ring as the body
#: leaned) within 0.3 m/s^2 (a lean of 7-10 deg on the mounted arms with their CoG held;
#: docs/robot-3d.md, "Speed or position").
STATION_KEEPING = VelocityGains(kx=4.0, kv=6.0, ki=0.5, max_accel=0.3, max_jerk=0.6)
#: The payload estimator's settings on a 3D robot: the paper robot's with a 10 g step before
#: the model changes (2 g on the paper robot: without a payload the Z1's start in pitch mode,
#: turning, taught it up to 7 g, and a model changed by 3 g moved its pitch by 0.01 deg) and a
#: tighter quasi-static gate (0.5 rad/s, 2 rad/s^2; paper 1.5, 5): the end-effector reaches of
#: panda-pick and reach-while-driving taught it a payload the arm did not carry.
SPATIAL_PAYLOAD_RLS = PayloadRLSConfig(apply_mass=0.01, max_rate=0.5, max_joint_accel=2.0)


def _measured(config: PayloadRLSConfig, sagittal: bool) -> PayloadRLSConfig:
    """``config`` with its ``measurement`` filled for the robot if None: ``"tick"`` driven
    through its sagittal view (the paper robot's estimator, pinned), else ``"window"``."""
    if config.measurement is not None:
        return config
    return dataclasses.replace(config, measurement="tick" if sagittal else "window")


def _inertial_measured(config: InertialRLSConfig, sagittal: bool) -> InertialRLSConfig:
    """``config`` with its ``measurement``, ``weigh_pitch_accel`` and ``first_moments`` filled
    for the robot where None: driven through its sagittal view, the paper robot's estimator
    (pinned): ``"tick"``, False, ``"along-links"``; else ``"window"``, True, ``"across-axes"``."""
    own = ("tick", False, "along-links") if sagittal else ("window", True, "across-axes")
    names = ("measurement", "weigh_pitch_accel", "first_moments")
    fill = {k: v for k, v in zip(names, own, strict=True) if getattr(config, k) is None}
    return dataclasses.replace(config, **fill) if fill else config


def _default_qp_backend() -> str:
    """:func:`~twmm_wbc.control.cog_qp.default_qp_backend` (imported on use: the QP module registers
    its part after the controller's others)."""
    from .cog_qp import default_qp_backend

    return default_qp_backend()


@dataclass(frozen=True)
class ControllerConfig:
    """Settings of the controller (defaults: Table 4 where the paper has them). The names are
    the scenario file's ``[controller]`` keys and the ``twmm run`` flags (README, "One
    vocabulary"). A field whose default is None takes the robot's default: one for a robot
    driven through its sagittal view (``sagittal=True``, the paper's experiments), one for a
    robot driven in 3D (:meth:`for_robot`).

    Attributes:
        balancer: a registered balancer name (``"backstepping"`` | ``"pd"`` | ``"lqr"`` | ...),
            built from the robot's sagittal view, or a
            :class:`~twmm_wbc.control.interfaces.Balancer` object.
        arm_task: a registered arm task (``"hold"``: the joint posture; ``"cog"``: the CoG task
            by the weighted pseudo-inverse, section 3.2, with the y row on an arm that moves
            it; ``"cog-qp"``: the CoG task as a QP with the joint limits; a plugin's) or an
            :class:`~twmm_wbc.control.interfaces.ArmTask` object. None: ``"hold"`` (sagittal),
            ``"cog"`` (3D).
        coupling: where the pitch model (gamma, beta, eta) comes from: ``"vdip"`` (the paper's
            eq. 33-35 on the sagittal projection) or ``"model"`` (exact, from Pinocchio, the
            yaw column dropped), or another registered source.
        qp_backend: QP solver of ``"cog-qp"`` (an installed qpsolvers name; with ``qp_fast``
            one of osqp, daqp, proxqp; default daqp if installed, else osqp); qp_fast: keep
            one solver across ticks instead of calling qpsolvers.
        joint_lower, joint_upper: position limits [rad] the QP enforces instead of the URDF's
            (e.g. a tightened limit); the pseudo-inverse has no limits.
        limit_horizon [s]: braking horizon of the QP's position bounds.
        arm_torque: "dob" (the paper: tau = Mn qdd_ref + d_hat, Mn the diagonal of the arm's
            inertia) or "id" (Pinocchio inverse dynamics of the whole reduced model, with the
            predicted pitch, wheel and yaw accelerations, plus a DOB on the residual). None:
            "dob" (sagittal), "id" (3D: the diagonal DOB does not hold the 6- and 7-joint arms,
            whose joint inertias are coupled; the Z1 and the Panda lift a wheel within a second
            of a speed step with it).
        dt: control period [s].
        balance: backstepping gains; pd: PD gains; lqr: LQR weights; cog: CoG-task gains
            (:class:`~twmm_wbc.control.cog_kernels.CoGGains`, one for every robot).
        velocity: outer-loop gains of velocity mode (None: the paper robot's
            :class:`~twmm_wbc.control.velocity.VelocityGains` (sagittal), :data:`STATION_KEEPING`
            (3D)); yaw: the heading loop's; lateral: the lateral margin's (both 3D only: a
            robot driven through its sagittal view does not turn).
        ee: the end-effector task's gains (:mod:`twmm_wbc.control.ee_task`; with the CoG task on a
            robot with an ``ee`` frame it is the controller's ``ee_task``, idle until its
            ``set_target``); None: no end-effector task.
        arm_kp [1/s^2], arm_kv [1/s]: joint-space PD of the posture hold.
        cutoff_joint [rad/s]: joint-space DOB (None: 80, Table 4; 1 on the inverse dynamics'
            residual, "id", on a 3D robot).
        cutoff_translational, cutoff_rotational [rad/s]: wheel DOBs (Table 4: 400, 400).
        wheel_nominal: "model" (effective inertia from Pinocchio) or "paper" ((M+m0+m_d) R^2).
        guard: what counts as an invalid measurement, and how long to predict through it
            before a controlled stop and before latching ``"sensor-fault"``.
        fall_limit [rad]: |q0| beyond it marks the controller fallen (zero torque from then on).
        estimator: an online estimator of the model's parameters (``"payload-rls"``: the
            payload at the end effector, :mod:`twmm_wbc.control.estimation`), an
            :class:`~twmm_wbc.control.interfaces.Estimator` object, None (the model as given, the
            paper's controller), or ``"auto"`` (the default): ``"payload-rls"`` with an arm
            task that reads the CoG command (``"cog"``, ``"cog-qp"``), and with any other
            task (the posture hold) ``"payload-rls"`` updated only on velocity-mode ticks;
            none for a robot without an ``ee`` frame. With one, the controller works on its
            own copy of the robot, whose model carries the estimate.
        payload_rls: settings of ``"payload-rls"`` (its ``measurement`` None: ``"tick"``
            (sagittal), ``"window"`` (3D); None: :class:`PayloadRLSConfig`'s defaults,
            2 g to change the model (sagittal); :data:`SPATIAL_PAYLOAD_RLS` (3D)).
        inertial_rls: settings of ``"inertial-rls"`` (the estimator of the link masses and
            first moments, :mod:`twmm_wbc.control.inertial_estimation`, on every robot).
        traction_mu [N/N]: the floor's friction coefficient the controller assumes: each
            wheel's torque is capped at ``traction_mu N_est R``
            (:class:`~twmm_wbc.control.traction.TractionLimit`, logged as ``traction_limited``);
            None (the default): no cap (on MuJoCo ice a cap even at the floor's own mu
            throws the robots: the torque beyond it still turns the body; docs/mujoco.md).
        sagittal: drive the robot through its sagittal view (the paper's controller, what the
            sagittal plant runs): the planar defaults above, the base loops off (a command's
            ``w`` other than 0 refused), the planar velocity loop; the robot's arm must move in
            its sagittal plane. None (the default): not sagittal, except where the plant
            implies it (the sagittal plant's controller is sagittal, and refuses ``False``);
            :meth:`for_robot` fills it. Not a scenario ``[controller]`` key: the plant decides.
    """

    balancer: str | Balancer = "backstepping"
    arm_task: str | ArmTask | None = None
    coupling: str | PitchModelSource = "vdip"
    qp_backend: str = field(default_factory=_default_qp_backend)
    qp_fast: bool = True
    dt: float = 1e-3
    balance: BalanceGains = field(default_factory=BalanceGains)
    pd: PDGains = field(default_factory=PDGains)
    lqr: LQRWeights = field(default_factory=LQRWeights)
    cog: CoGGains = field(default_factory=CoGGains)
    joint_lower: tuple[float, ...] | None = None
    joint_upper: tuple[float, ...] | None = None
    limit_horizon: float = 0.1
    arm_torque: str | None = None
    arm_kp: float = 225.0
    arm_kv: float = 30.0
    cutoff_joint: float | None = None
    cutoff_translational: float = 400.0
    cutoff_rotational: float = 400.0
    wheel_nominal: str = "model"
    velocity: VelocityGains | None = None
    yaw: YawGains = field(default_factory=YawGains)
    lateral: LateralGains = field(default_factory=LateralGains)
    ee: EETaskGains | None = field(default_factory=EETaskGains)
    guard: GuardConfig = field(default_factory=GuardConfig)
    fall_limit: float = math.radians(30.0)
    estimator: str | Estimator | None = ESTIMATOR_AUTO
    payload_rls: PayloadRLSConfig | None = None
    inertial_rls: InertialRLSConfig = field(default_factory=InertialRLSConfig)
    traction_mu: float | None = None
    sagittal: bool | None = None

    def __post_init__(self) -> None:
        if self.estimator not in (None, ESTIMATOR_AUTO) and not isinstance(
            self.estimator, Estimator
        ):
            ESTIMATORS.check(self.estimator, "estimator")
        for name, registry, base in (
            ("balancer", BALANCERS, Balancer),
            ("arm_task", ARM_TASKS, ArmTask),
            ("coupling", PITCH_MODELS, PitchModelSource),
        ):
            value = getattr(self, name)
            if not (isinstance(value, base) or (value is None and name == "arm_task")):
                registry.check(value, name)
        for name in ("qp_fast", "sagittal"):
            if not (isinstance(getattr(self, name), bool) or (name == "sagittal" and (
                    self.sagittal is None))):  # fmt: skip
                value = getattr(self, name)
                raise TwmmInputError(f"{name}: expected true or false, got {value!r}")
        if not isinstance(self.qp_backend, str):
            raise TwmmInputError(f"qp_backend: expected a solver name, got {self.qp_backend!r}")
        task = ARM_TASKS.get(self.arm_task, "spatial") if isinstance(self.arm_task, str) else None
        if "qp_backend" in getattr(task, "config_keys", ()) and hasattr(task, "backends"):
            allowed = task.backends(self.qp_fast)
            if self.qp_backend not in allowed:
                raise TwmmInputError(
                    f"qp_backend: {self.qp_backend!r} is not an installed QP backend"
                    f"{' of the fast path (qp_fast)' if self.qp_fast else ''}; allowed: {allowed}"
                )
        one_of("wheel_nominal", self.wheel_nominal, WHEEL_NOMINALS)
        if self.arm_torque is not None:
            one_of("arm_torque", self.arm_torque, ARM_TORQUES)
        positive_fields(self, "dt", "arm_kp", "arm_kv", "cutoff_translational",
                        "cutoff_rotational", "fall_limit", "limit_horizon")  # fmt: skip
        if self.cutoff_joint is not None:
            positive_fields(self, "cutoff_joint")
        if self.traction_mu is not None:
            positive_fields(self, "traction_mu")

    def for_robot(self, sagittal: bool | None = None) -> ControllerConfig:
        """This config with every None default filled for the robot: ``sagittal`` (None: the
        config's own) True for a robot driven through its sagittal view (the paper's
        experiments), False for a 3D robot (see the attributes)."""
        sagittal = bool(self.sagittal) if sagittal is None else sagittal
        arm_torque = self.arm_torque or ("dob" if sagittal else "id")
        cutoff = self.cutoff_joint
        if cutoff is None:
            cutoff = 1.0 if arm_torque == "id" and not sagittal else 80.0
        cog = self.cog
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(ControllerConfig)}
        fields.update(
            arm_task=("hold" if sagittal else "cog") if self.arm_task is None else self.arm_task,
            arm_torque=arm_torque,
            cutoff_joint=cutoff,
            cog=cog,
            velocity=self.velocity or (VelocityGains() if sagittal else STATION_KEEPING),
            payload_rls=_measured(
                self.payload_rls or (PayloadRLSConfig() if sagittal else SPATIAL_PAYLOAD_RLS),
                sagittal,
            ),
            inertial_rls=_inertial_measured(self.inertial_rls, sagittal),
            sagittal=sagittal,
        )
        return ControllerConfig(**fields)  # (a deprecated subclass's values, as the class)

    @property
    def joint_cutoff(self) -> float:
        """The joint DOB's cut-off [rad/s] (see ``cutoff_joint``; 80 before :meth:`for_robot`
        fills it)."""
        return 80.0 if self.cutoff_joint is None else self.cutoff_joint

    def part_names(self) -> dict[str, str]:
        """The names of the chosen parts (an object's registered ``name`` or class name)."""
        out = {}
        for key in ("balancer", "arm_task", "coupling", "estimator"):
            v = getattr(self, key)
            if v is None:
                out[key] = "none"
                continue
            out[key] = v if isinstance(v, str) else (v.name or type(v).__name__)
        return out
