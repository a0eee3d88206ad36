"""The controller's settings, :class:`ControllerConfig`: its fields are the option names of
``WholeBodyController(...)``, the scenario's ``[controller]`` keys and the ``twmm`` flags."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .balance import BalanceGains
from .baselines import LQRWeights, PDGains
from .cog_task import CoGGains
from .errors import TwmmInputError
from .estimation import PayloadRLSConfig
from .inertial_estimation import InertialRLSConfig
from .interfaces import ArmTask, Balancer, Estimator, PitchModelSource
from .measurement_guard import GuardConfig
from .registry import ARM_TASKS, BALANCERS, ESTIMATORS, PITCH_MODELS
from .validation import one_of, positive_fields
from .velocity import VelocityGains

#: Arm torque realisations: the paper's joint DOB alone, or inverse dynamics + DOB on the rest.
ARM_TORQUES = ("dob", "id")
#: The default ``estimator``: the payload estimator where the issue wants it (see
#: :class:`ControllerConfig`).
ESTIMATOR_AUTO = "auto"
#: The estimator ``"auto"`` builds.
AUTO_ESTIMATOR = "payload-rls"
#: Nominal inertia of the wheel DOB: effective, from the model; or the paper's (M+m0+m_d) R^2.
WHEEL_NOMINALS = ("model", "paper")


@dataclass(frozen=True)
class ControllerConfig:
    """Settings of the whole-body controller (defaults: Table 4). The names are the scenario
    file's ``[controller]`` keys and the ``twmm run`` flags (README, "One vocabulary").

    Attributes:
        balancer: a registered balancer name (``"backstepping"`` | ``"pd"`` | ``"lqr"`` | ...)
            or a :class:`~twmm_wbc.interfaces.Balancer` object.
        arm_task: a registered arm task (``"hold"``: joint posture; ``"cog"``: the CoG task by
            the weighted pseudo-inverse, section 3.2; ``"cog-qp"``: the CoG task as a QP with
            joint limits) or an :class:`~twmm_wbc.interfaces.ArmTask` object.
        coupling: where the pitch model (gamma, beta, eta) comes from: ``"vdip"`` (the paper's
            eq. 33-35) or ``"model"`` (exact, from Pinocchio), or another registered source.
        qp_backend: QP solver of ``"cog-qp"`` (a qpsolvers name; with ``qp_fast`` one of osqp,
            daqp, proxqp); qp_fast: keep one solver across ticks instead of calling qpsolvers.
        joint_lower, joint_upper: position limits [rad] the QP enforces instead of the URDF's
            (e.g. a tightened limit); the pseudo-inverse has no limits.
        limit_horizon [s]: braking horizon of the QP's position bounds.
        arm_torque: "dob" (the paper: tau = Mn qdd_ref + d_hat, Mn the diagonal of the arm's
            inertia) or "id" (Pinocchio inverse dynamics of the whole reduced model, with the
            predicted pitch and wheel accelerations, plus a DOB on the residual).
        dt: control period [s].
        balance: backstepping gains; pd: PD gains; lqr: LQR weights; cog: CoG-task gains.
        arm_kp [1/s^2], arm_kv [1/s]: joint-space PD of the posture hold.
        cutoff_joint [rad/s]: joint-space DOB (Table 4: 80).
        cutoff_translational, cutoff_rotational [rad/s]: wheel DOBs (Table 4: 400, 400).
        wheel_nominal: "model" (effective inertia from Pinocchio) or "paper" ((M+m0+m_d) R^2).
        velocity: outer-loop gains of velocity mode.
        guard: what counts as an invalid measurement, and how long to predict through it
            before a controlled stop and before latching ``"sensor-fault"``.
        fall_limit [rad]: |q0| beyond it marks the controller fallen (zero torque from then on).
        estimator: an online estimator of the model's parameters (``"payload-rls"``: the
            payload at the end effector, :mod:`twmm_wbc.estimation`), an
            :class:`~twmm_wbc.interfaces.Estimator` object, None (the model as given, the
            paper's controller), or ``"auto"`` (the default): ``"payload-rls"`` with an arm
            task that reads the CoG command (``"cog"``, ``"cog-qp"``), and with any other
            task (the posture hold) ``"payload-rls"`` updated only on velocity-mode ticks
            (pitch mode with the arm held, the paper's experiment 2, stays as before); none
            for a robot without an ``ee`` frame. With one, the controller works on its own
            copy of the robot, whose model carries the estimate. Without a payload or a model
            error the estimate stays below the 2 g it takes to change the model, so the
            paper's experiments give the same numbers with it as without.
        payload_rls: settings of ``"payload-rls"``.
        inertial_rls: settings of ``"inertial-rls"`` (the link masses, the payload and the
            body's first moment, :mod:`twmm_wbc.inertial_estimation`).
    """

    balancer: str | Balancer = "backstepping"
    arm_task: str | ArmTask = "hold"
    coupling: str | PitchModelSource = "vdip"
    qp_backend: str = "daqp"
    qp_fast: bool = True
    dt: float = 1e-3
    balance: BalanceGains = field(default_factory=BalanceGains)
    pd: PDGains = field(default_factory=PDGains)
    lqr: LQRWeights = field(default_factory=LQRWeights)
    cog: CoGGains = field(default_factory=CoGGains)
    joint_lower: tuple[float, ...] | None = None
    joint_upper: tuple[float, ...] | None = None
    limit_horizon: float = 0.1
    arm_torque: str = "dob"
    arm_kp: float = 225.0
    arm_kv: float = 30.0
    cutoff_joint: float = 80.0
    cutoff_translational: float = 400.0
    cutoff_rotational: float = 400.0
    wheel_nominal: str = "model"
    velocity: VelocityGains = field(default_factory=VelocityGains)
    guard: GuardConfig = field(default_factory=GuardConfig)
    fall_limit: float = math.radians(30.0)
    estimator: str | Estimator | None = ESTIMATOR_AUTO
    payload_rls: PayloadRLSConfig = field(default_factory=PayloadRLSConfig)
    inertial_rls: InertialRLSConfig = field(default_factory=InertialRLSConfig)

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
            if not isinstance(value, base):
                registry.check(value, name)
        if not isinstance(self.qp_fast, bool):
            raise TwmmInputError(f"qp_fast: expected true or false, got {self.qp_fast!r}")
        if not isinstance(self.qp_backend, str):
            raise TwmmInputError(f"qp_backend: expected a solver name, got {self.qp_backend!r}")
        one_of("wheel_nominal", self.wheel_nominal, WHEEL_NOMINALS)
        one_of("arm_torque", self.arm_torque, ARM_TORQUES)
        positive_fields(self, "dt", "arm_kp", "arm_kv", "cutoff_joint", "cutoff_translational",
                        "cutoff_rotational", "fall_limit", "limit_horizon")  # fmt: skip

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
