"""The small interfaces the whole-body controller composes its parts through.

One control tick (see ``docs/architecture.md``)::

    Terms (Pinocchio, once) --> ArmTask.accelerations --> joint accelerations --> JointDOB
                  |                                   |
                  +--> PitchModelSource.compute <-----+ (the arm's accelerations enter eta)
                              |
    pitch reference --> Balancer.wheel_acceleration --> wheel acceleration --> WheelDOB

Each part is built once, in ``Controller.__init__``, by its ``from_config(robot,
config)``; ``reset`` puts it at the initial measurement; the per-tick method does the work on
preallocated arrays; ``log`` returns its diagnostics of the last tick. A new part is a new class
registered in :mod:`twmm_wbc.control.registry`, with no edit of the controller.

The tick's model terms are one object, :class:`~twmm_wbc.robot.terms.Terms`
(``Controller.parts()["terms"]``): the 3D arm tasks and the estimators read it; the parts that
work on the sagittal view (the balancers, the pitch models, a task on the sagittal view such
as the joint hold) are handed its sagittal view, ``terms.sagittal``
(:class:`~twmm_wbc.robot.terms.SagittalTerms`: ``cog.pos``, ``vel``, ``J``, ``dJdq``,
``mass``, ``qr``, ``vr``, ``M``, ``h``), the same object every tick.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, ClassVar

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ..robot.robot import Robot
    from ..robot.sagittal import SagittalView
    from ..robot.state import State
    from ..robot.terms import SagittalTerms, Terms
    from .controller import Command, ControllerConfig
    from .observers import JointDOB

#: Index of the pitch model array ``(gamma [1/s^2], beta [-], eta [1/s^2])`` of eq. 32,
#: q0_ddot = gamma - beta qw_ddot - eta.
GAMMA, BETA, ETA = 0, 1, 2
#: Index of the pitch reference array ``(q0_cmd [rad], dq0_cmd [rad/s], ddq0_cmd [rad/s^2])``.
Q0_CMD, DQ0_CMD, DDQ0_CMD = 0, 1, 2


class Balancer(ABC):
    """A pitch balance law: the wheel angular acceleration reference that makes the passive
    pitch follow its reference.

    Implementations: ``"backstepping"`` (the paper, :mod:`twmm_wbc.control.balance`), ``"pd"`` and
    ``"lqr"`` (:mod:`twmm_wbc.control.baselines`).
    """

    #: the registered name (set by the registry when empty)
    name: ClassVar[str] = ""

    @classmethod
    def from_config(cls, robot: SagittalView, config: ControllerConfig) -> Balancer:
        """Build the balancer for ``robot``, the robot's planar quantities (its
        :class:`~twmm_wbc.robot.sagittal.SagittalView`, which the registry hands every
        balancer), from the controller's configuration."""
        return cls()

    def reset(self, terms: SagittalTerms, meas: State) -> None:  # noqa: B027
        """Clear the state at the initial measurement (default: nothing to clear).

        Args:
            terms: the tick's terms on the sagittal view (``Terms.sagittal``) at the
                measurement's reduced state; meas: the initial measurement.
        """

    def bumpless_start(self, model: np.ndarray) -> None:  # noqa: B027
        """Set the state just after :meth:`reset` so that the law asks no wheel acceleration
        at the initial state with the pitch on its reference and at rest, where the pitch
        model is ``model`` (gamma, beta, eta); the 3D controller calls it (default: nothing)."""

    @abstractmethod
    def wheel_acceleration(self, q0: float, dq0: float, ref: np.ndarray,
                           model: np.ndarray) -> float:  # fmt: skip
        """Wheel angular acceleration reference [rad/s^2] for this tick.

        Args:
            q0: measured pitch [rad]; dq0: its rate [rad/s].
            ref: pitch reference (q0_cmd [rad], dq0_cmd [rad/s], ddq0_cmd [rad/s^2]).
            model: pitch model (gamma [1/s^2], beta [-], eta [1/s^2]) of eq. 32.
        """

    def log(self) -> dict[str, float]:
        """Diagnostics of the last tick (the controller's log has z1, sigma, V2, xi)."""
        return {}


class PitchModelSource(ABC):
    """Where the pitch dynamics q0_ddot = gamma - beta qw_ddot - eta (eq. 32) of a tick come
    from: ``"vdip"`` (the paper's eq. 33-35) or ``"model"`` (exact, from Pinocchio)."""

    name: ClassVar[str] = ""
    #: whether :meth:`compute` reads the inertia matrix M and the nonlinear effects h of the
    #: tick's terms (otherwise the controller skips CRBA and RNEA)
    needs_dynamics: ClassVar[bool] = False

    @classmethod
    def from_config(cls, robot: SagittalView, config: ControllerConfig) -> PitchModelSource:
        """Build the source for ``robot``, the planar model (as :meth:`Balancer.from_config`)."""
        return cls()

    @abstractmethod
    def compute(self, terms: SagittalTerms, q0: float, ddq_arm: np.ndarray,
                out: np.ndarray) -> None:  # fmt: skip
        """Fill ``out`` = (gamma, beta, eta) for this tick.

        Args:
            terms: the tick's terms on the sagittal view (``Terms.sagittal``: the arm CoG's
                x, z rows with the arm's mass, qr, vr; M, h filled with
                :attr:`needs_dynamics`); q0: pitch [rad];
            ddq_arm: the arm's commanded joint accelerations [rad/s^2].
        """


class ArmTask(ABC):
    """What the arm does: joint acceleration references over (q0, q1..qn) for one tick.

    The q0 entry is what the solution implies for the passive pitch (nothing actuates it; the
    pitch model may read it). Implementations: ``"hold"`` (joint posture), ``"cog"`` (the
    weighted pseudo-inverse CoG task) and ``"cog-qp"`` (the same task as a QP with limits).

    :meth:`reset` and :meth:`accelerations` are a task on the sagittal view's: they get the
    tick's :class:`~twmm_wbc.robot.terms.SagittalTerms` (``Terms.sagittal``). On a 3D robot the
    controller drives the 3D CoG tasks on the tick's :class:`~twmm_wbc.robot.terms.Terms`
    itself (their ``reset`` and ``step`` on ``terms.cog``, the end-effector task's ``step`` on
    the Terms).
    """

    name: ClassVar[str] = ""
    #: the fields of :class:`~twmm_wbc.control.controller.Command` this task reads; a command that
    #: sets any other arm field is refused
    command_fields: ClassVar[frozenset[str]] = frozenset()
    #: the ``[controller]`` keys (fields of :class:`~twmm_wbc.control.config.ControllerConfig`)
    #: that configure this task alone, e.g. the QP task's ``qp_backend`` and ``qp_fast``: a
    #: scenario or a flag that sets one for a task that does not declare it is refused, and
    #: switching to such a task drops them
    config_keys: ClassVar[frozenset[str]] = frozenset()
    #: whether :meth:`equilibrium_pitch` moves with the command: the controller then reads it
    #: every tick of velocity mode (so it must be cheap); otherwise at reset and when the
    #: model changes (an estimated payload)
    equilibrium_follows_command: ClassVar[bool] = False
    #: whether :meth:`accelerations` reads ``terms`` (on a 3D robot the controller then fills
    #: its sagittal view's terms, the CoG rows and M, h, for the task every tick)
    reads_terms: ClassVar[bool] = True

    @classmethod
    def from_config(cls, robot: Robot, config: ControllerConfig) -> ArmTask:
        """Build the task for ``robot`` from the controller's configuration (a task that
        declares ``robots = ("planar", "spatial")`` is also built for a 3D robot and runs on
        its sagittal view's reduced state and terms; one registered for the planar kind alone
        is built on that view, the robot's ``sagittal``, a
        :class:`~twmm_wbc.robot.sagittal.SagittalView`, on a robot driven through it)."""
        return cls()

    @abstractmethod
    def reset(self, terms: SagittalTerms, meas: State) -> None:
        """Start at the initial measurement (posture, CoG, observers).

        Args:
            terms: the tick's terms on the sagittal view (``Terms.sagittal``); meas: the
                initial measurement.
        """

    @abstractmethod
    def accelerations(self, terms: SagittalTerms, qr: np.ndarray, vr: np.ndarray,
                      cmd: Command) -> np.ndarray:  # fmt: skip
        """Joint acceleration references over (q0, arm) [rad/s^2] for the command ``cmd``.

        Args:
            terms: the tick's terms on the sagittal view (``Terms.sagittal``; filled with
                :attr:`reads_terms`); qr, vr: the reduced state (theta_w, q0, arm) [rad,
                rad/s], its ``qr`` and ``vr``.
        """

    def cog_command(self) -> np.ndarray:
        """The arm-CoG command (x, z) of the last tick [m], NaN when the task has none."""
        return _NO_COG

    def equilibrium_pitch(self, robot: SagittalView, qr: np.ndarray) -> float:
        """The pitch [rad] at which ``robot`` balances with zero wheel torque while this task
        holds its current command (velocity mode leans about it).

        Default: the arm's joint posture held at the reduced state ``qr`` (body and arm pitch
        as one rigid body,
        :meth:`~twmm_wbc.robot.sagittal.SagittalView.static_equilibrium_pitch`). A task that
        holds something else while the body pitches (the CoG tasks hold the arm CoG in the
        vehicle frame) overrides it.
        """
        return robot.static_equilibrium_pitch(qr[2:])

    def attach_joint_observer(self, dob: JointDOB, effort: np.ndarray) -> None:  # noqa: B027
        """Called once by the controller with the joint DOB that will realise the
        accelerations and the torque limits [N m] (a QP can bound torques through it)."""

    def log(self) -> dict[str, float]:
        """Diagnostics of the last tick."""
        return {}


class EstimatorInput:
    """What the controller hands its estimator every tick: views of its own buffers, holding
    the values of the last tick (the estimator runs before this tick's model terms).

    Attributes:
        d_hat: the joint DOB's disturbance estimate [N m] (a view, updated in place).
        tau_ff: the arm's feed-forward torque of the last tick [N m] (zero with
            ``arm_torque="dob"``); ``d_hat + tau_ff`` is the static arm torque applied.
        ddq_arm: the arm's joint acceleration references of the last tick [rad/s^2].
        ddqw: the wheel acceleration reference of the last tick [rad/s^2].
        tau_arm: the arm torques of the last tick [N m] (what the motors were told to apply).
        tau_w: the wheel motor torque of the last tick, both wheels [N m] (its reaction acts
            on the body's pitch).
    """

    __slots__ = ("d_hat", "ddq_arm", "ddqw", "tau_arm", "tau_ff", "tau_w")

    def __init__(self, d_hat: np.ndarray, tau_ff: np.ndarray, n_arm: int):
        self.d_hat = d_hat
        self.tau_ff = tau_ff
        self.ddq_arm = np.zeros(n_arm)
        self.ddqw = 0.0
        self.tau_arm = np.zeros(n_arm)
        self.tau_w = 0.0


class Estimator(ABC):
    """An online estimator of model parameters that writes its estimate into the controller's
    model, so every layer of the next ticks sees it.

    The controller binds it to its own copy of the robot (:meth:`bind`), calls :meth:`reset`
    at the initial measurement and :meth:`update` every tick, after screening the
    measurement and before computing the tick's model terms. Implementations: ``"payload-rls"``
    (:mod:`twmm_wbc.control.estimation`), ``"inertial-rls"``
    (:mod:`twmm_wbc.control.inertial_estimation`).
    """

    name: ClassVar[str] = ""

    @classmethod
    def from_config(cls, robot: Robot, config: ControllerConfig) -> Estimator:
        """Build the estimator for ``robot`` from the controller's configuration."""
        return cls()

    @abstractmethod
    def bind(self, robot: Robot) -> None:
        """Estimate for ``robot`` (the controller's own model, which :meth:`update` changes in
        place)."""

    @abstractmethod
    def reset(self, terms: Terms | None, meas: State) -> None:
        """Start from the prior at the initial measurement (and write the prior into the
        model).

        Args:
            terms: the tick's terms (:class:`~twmm_wbc.robot.terms.Terms`), or None: the
                controller hands None (the model's prior, before its first terms); meas: the
                initial measurement.
        """

    @abstractmethod
    def update(self, qr: np.ndarray, vr: np.ndarray, signals: EstimatorInput) -> bool:
        """One tick at the reduced state (qr, vr) [rad, rad/s]; True when the model changed."""

    #: the names of :meth:`log`'s entries in its order, declared once (a class attribute, or
    #: set by :meth:`bind` when they depend on the robot): a runner's tick log then reads
    #: them through :meth:`log_into`, without a dict a tick. Empty: not declared (the tick
    #: log reads :meth:`log`'s dict; an estimator with ``log()`` alone works).
    log_names: tuple[str, ...] = ()

    def log(self) -> dict[str, float]:
        """The estimate, its covariance diagonal and the converged flag of the last tick."""
        return {}

    def log_into(self, out: np.ndarray | list[float], start: int = 0) -> None:
        """Write the values of :attr:`log_names` of the last tick, :meth:`log`'s numbers,
        into ``out[start:start + len(log_names)]`` (an array or a list). Default: from
        :meth:`log`'s dict (an estimator that declares its names overrides it to build
        none)."""
        log = self.log()
        names = self.log_names
        out[start : start + len(names)] = [log[name] for name in names]


_NO_COG = np.full(2, np.nan)
_NO_COG.flags.writeable = False
