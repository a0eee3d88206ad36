"""The 3D CoG task as a QP with joint position, velocity and torque limits (arm task "cog-qp").

The workspace PD (eq. 50), the workspace DOB and the null-space term are those of
:class:`~twmm_wbc.control.cog_task.SpatialCoGTask` (its compiled tick, unchanged); the solution is
the QP of :mod:`twmm_wbc.control.planar_cog_qp` (one implementation of the bounds, the backends and
the fallbacks for the planar and the 3D task) on the task's m rows:

    minimise    1/2 (qdd - qdd_des)^T W (qdd - qdd_des)
    subject to  J qdd = b,   lb <= qdd_arm <= ub,   |qdd_0| <= pitch_accel_bound

The target qdd_des is the pseudo-inverse solution of eq. 46, J+ (b - J qdd_null) + qdd_null.
It satisfies J qdd = b, and the W-nearest point of {J qdd = b} to it is the same as to
qdd_null (their difference W^-1 J^T y is W-orthogonal to the null space of J): with no bound
active the QP returns the pseudo-inverse solution, and with bounds active the W-nearest
solution that keeps the CoG task exact inside the limits (or the soft, then clipped,
fallback; ``status``).

**With the end-effector task** (:mod:`twmm_wbc.control.ee_task`) the controller computes the
prioritized solution as with ``"cog"`` (the CoG pseudo-inverse, then the end-effector's
null-space correction, which keeps J qdd unchanged) and passes it to :meth:`limit` as qdd_des:
it still satisfies J qdd = b, so with no bound active the QP returns it unchanged, and with
bounds active the QP keeps the CoG task exact and the limits, giving up the end-effector task
first (the CoG task balances the robot; the end effector is the secondary task).

The torque bounds use the joint DOB's model tau = Mn a + d_hat; with the 3D controller's
inverse-dynamics arm torque (``arm_torque="id"``) the previous tick's feed-forward is added to
d_hat (an approximation: the feed-forward moves with the accelerations, M_aa - Mn of them).
"""

from __future__ import annotations

import numpy as np

from ..validation import as_vector
from .cog_task import SpatialCoGGains, SpatialCoGTask, task_rows, wpi_solve3
from .observers import TAU_PREV
from .planar_cog_qp import FAST_BACKENDS, STATUS_CODES, JointLimitQP, installed_backends
from .planar_cog_task import RHS, achieved_task, wpi_solve
from .registry import register_arm_task

__all__ = ["SpatialQPCoGTask", "default_qp_backend"]


def default_qp_backend() -> str:
    """The default QP backend: "daqp" if it is installed, else "osqp" (without importing
    qpsolvers)."""
    import importlib.util

    try:
        found = importlib.util.find_spec("daqp") is not None
    except ImportError:  # an import hook that refuses it: not there
        found = False
    return "daqp" if found else "osqp"


@register_arm_task("cog-qp", robots=("spatial",))
class SpatialQPCoGTask(JointLimitQP, SpatialCoGTask):
    """The 3D CoG task solved as a QP with the joint limits (module docstring).

    Args:
        robot: the controller's model (a :class:`~twmm_wbc.robot.robot.Robot`;
            limits from its URDF).
        rows: the task's rows of (x, y, z), as :class:`SpatialCoGTask`'s.
        gains: the task's gains; dt: sample time [s].
        backend: a qpsolvers name, or for ``fast=True`` one of osqp, daqp, proxqp.
        fast: keep one solver across ticks (updated in place) instead of calling qpsolvers.
        limit_horizon: T of the braking bound [s]; velocity_horizon: T_v [s].
        eps: solver tolerance; rho: task weight of the soft fallback.
        lower, upper: override the position limits [rad] (e.g. a tightened limit).
        pitch_accel_bound: bound on the passive pitch's entry [rad/s^2] (see
            :class:`~twmm_wbc.control.planar_cog_qp.QPCoGTask`).
    """

    def __init__(
        self,
        robot,
        rows: tuple[int, ...],
        gains: SpatialCoGGains | None = None,
        dt: float = 1e-3,
        backend: str | None = None,
        fast: bool = True,
        limit_horizon: float = 0.1,
        velocity_horizon: float = 0.05,
        eps: float = 1e-9,
        rho: float = 1e6,
        lower=None,
        upper=None,
        pitch_accel_bound: float = 1.0,
    ):
        super().__init__(robot.n_arm, rows, gains, dt)
        n = robot.n_arm
        lower = None if lower is None else as_vector("joint_lower", lower, n)
        upper = None if upper is None else as_vector("joint_upper", upper, n)
        self._setup_qp(robot, self.m, default_qp_backend() if backend is None else backend,
                       fast, limit_horizon, velocity_horizon, eps, rho, lower, upper,
                       pitch_accel_bound, wpi_solve3 if self.m == 3 else wpi_solve)  # fmt: skip
        self._qp_out = np.zeros(1 + n)

    @classmethod
    def from_config(cls, robot, config) -> SpatialQPCoGTask:
        """The task of :class:`~twmm_wbc.control.config.ControllerConfig` on
        ``robot``: its rows, gains, QP backend, horizon and limits."""
        return cls(robot, task_rows(robot, config.cog.rows), config.cog, config.dt,
                   backend=config.qp_backend, fast=config.qp_fast,
                   limit_horizon=config.limit_horizon, lower=config.joint_lower,
                   upper=config.joint_upper)  # fmt: skip

    def attach_joint_observer(self, dob, effort, feedforward: np.ndarray | None = None) -> None:
        """Bound the torques through the joint DOB's model tau = Mn a + d_hat (+ the
        ``feedforward`` array [N m] the controller adds to the DOB's torque, read every
        tick)."""
        self.use_torque_model(dob.d_hat, dob.nominal, effort, feedforward)

    def target(self, cog, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The pseudo-inverse solution, the QP's target (:meth:`SpatialCoGTask.step`: updates
        the workspace DOB; a buffer)."""
        return SpatialCoGTask.step(self, cog, q, dq)

    def limit(self, q: np.ndarray, dq: np.ndarray, target: np.ndarray) -> np.ndarray:
        """The QP's solution nearest ``target`` (a solution of this tick's J qdd = b, from
        :meth:`target`, possibly corrected in the task's null space) within the limits at
        (q, dq) over (q0, arm) [rad, rad/s]; tells the workspace DOB the CoG acceleration it
        commands (anti-windup). A buffer, overwritten next tick."""
        lb, ub = self._bounds(q[1:], dq[1:])
        x = self._limited(self._J, self._work[RHS], target, lb, ub)
        out = self._qp_out
        out[:] = x
        achieved_task(self._J, out, self._dJdq, self.gains.drift, self.wdob.state[TAU_PREV])
        return out

    def step(self, cog, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Joint accelerations over (q0, arm) [rad/s^2] within the limits (a buffer); as
        :meth:`SpatialCoGTask.step`."""
        return self.limit(q, dq, self.target(cog, q, dq))

    def log(self) -> dict[str, float]:
        """As :class:`SpatialCoGTask`'s, plus ``qp_status`` (0 optimal, 1 soft, 2 clipped)."""
        out = super().log()
        out["qp_status"] = STATUS_CODES[self.status]
        return out

    @staticmethod
    def backends(fast: bool) -> list[str]:
        """The backends allowed here: the installed fast-path ones or every installed one."""
        inst = installed_backends()
        return [b for b in FAST_BACKENDS if b in inst] if fast else inst
