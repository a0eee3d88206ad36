"""The CoG task as a QP with joint position, velocity and torque limits (arm task "cog-qp").

The workspace PD (eq. 50), the workspace DOB and the null-space term are those of
:class:`~twmm_wbc.control.cog_task.SpatialCoGTask` (its compiled tick, unchanged); the solution is
a QP on the task's m rows (an alternative to eq. 46):

    minimise    1/2 (qdd - qdd_des)^T W (qdd - qdd_des)
    subject to  J qdd = b,   lb <= qdd_arm <= ub,   |qdd_0| <= pitch_accel_bound

The target qdd_des is the pseudo-inverse solution of eq. 46, J+ (b - J qdd_null) + qdd_null.
It satisfies J qdd = b, and the W-nearest point of {J qdd = b} to it is the same as to
qdd_null (their difference W^-1 J^T y is W-orthogonal to the null space of J): with no bound
active the QP returns the pseudo-inverse solution, and with bounds active the W-nearest
solution that keeps the CoG task exact inside the limits (or the soft, then clipped,
fallback; ``status``).

The arm bounds are the tightest of
  * position limits as braking bounds: where active, the joint follows the critically damped
    approach a = (limit - q) / T^2 - 2 dq / T (time constant T = ``limit_horizon``), so it
    brakes before the limit without overshoot (the bound q + dq T + a T^2 / 2 <= limit
    would approach it with damping 1/sqrt(2) and overshoot);
  * velocity limits: dq + a T_v stays inside +-velocity_limit;
  * torque limits through the joint DOB's model tau = Mn a + d_hat (set by the controller).
If the bounds cross, the position bound wins. If the QP is infeasible (the task cannot be met
inside the bounds) the documented fallback is the soft task: the same QP with the equality
turned into ``rho/2 |J qdd - b|^2`` (status "soft"); if that fails too, the pseudo-inverse
solution clipped to the bounds (status "clipped"). The output is never NaN.

Backends: any qpsolvers name that is installed (osqp, daqp, proxqp, quadprog, ...), or the
fast path ``fast=True`` that keeps one solver across ticks (:mod:`twmm_wbc.control.qp_solvers`).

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

from ..compiled.jit import kernel
from ..errors import TwmmInputError
from ..validation import as_vector, positive
from .cog_kernels import RHS, CoGGains, achieved_task, check_solvable, wpi_solve
from .cog_task import SpatialCoGTask, task_rows, wpi_solve3
from .observers import TAU_PREV
from .qp_solvers import BIG, FAST_BACKENDS, FAST_SOLVERS
from .registry import register_arm_task

__all__ = [
    "JointLimitQP",
    "SpatialQPCoGTask",
    "acceleration_bounds",
    "cog_solver_variants",
    "default_qp_backend",
    "installed_backends",
]


@kernel
def acceleration_bounds(q, dq, lower, upper, vmax, T, Tv, torque_lb, torque_ub, d_hat, nominal,
                        effort, use_model, lb, ub):  # fmt: skip
    """Arm acceleration bounds [rad/s^2] into ``lb``, ``ub`` (see the module docstring).

    The torque bounds come from ``torque_lb``/``torque_ub`` or, with ``use_model``, from the
    joint DOB's model tau = Mn a + d_hat within +-effort. Where the bounds cross, the position
    bound wins.
    """
    for i in range(q.shape[0]):
        # critically damped approach to the limit: a = (limit - q) / T^2 - 2 dq / T
        lp = (lower[i] - q[i]) / (T * T) - 2.0 * dq[i] / T
        up = (upper[i] - q[i]) / (T * T) - 2.0 * dq[i] / T
        if use_model:
            tl = (-effort[i] - d_hat[i]) / nominal[i]
            tu = (effort[i] - d_hat[i]) / nominal[i]
        else:
            tl = torque_lb[i]
            tu = torque_ub[i]
        lo = max(lp, max((-vmax[i] - dq[i]) / Tv, tl))
        hi = min(up, min((vmax[i] - dq[i]) / Tv, tu))
        if lo > hi:  # position safety first
            lo = min(lp, up)
            hi = max(lp, up)
        lb[i] = lo
        ub[i] = hi


def installed_backends() -> list[str]:
    """qpsolvers backends importable here."""
    import qpsolvers

    return list(qpsolvers.available_solvers)


def cog_solver_variants(fast_only: bool = False) -> dict[str, dict]:
    """The ways to solve the CoG task here, for comparisons: label -> controller options.

    ``"wpi"`` is the arm task ``"cog"`` (the pseudo-inverse); ``"qp-fast:<backend>"`` the arm
    task ``"cog-qp"`` keeping one solver across ticks, for each installed fast-path backend;
    ``"qp:<backend>"`` the same through qpsolvers, for each installed backend (not with
    ``fast_only``).
    """
    inst = installed_backends()
    out: dict[str, dict] = {"wpi": {"arm_task": "cog"}}
    for b in FAST_BACKENDS:
        if b in inst:
            out[f"qp-fast:{b}"] = {"arm_task": "cog-qp", "qp_backend": b, "qp_fast": True}
    if not fast_only:
        for b in inst:
            out[f"qp:{b}"] = {"arm_task": "cog-qp", "qp_backend": b, "qp_fast": False}
    return out


#: The QP's status as logged (``qp_status``): optimal, soft fallback, clipped fallback.
STATUS_CODES = {"optimal": 0.0, "soft": 1.0, "clipped": 2.0}


class JointLimitQP:
    """The limited solve of the CoG task (the base of :class:`SpatialQPCoGTask`): the arm
    bounds of :func:`acceleration_bounds`, the QP on m task rows (m = J's rows) by the fast path
    or qpsolvers, the soft then clipped fallbacks and the status (module docstring).

    The task class provides ``n_arm`` and ``w_inv`` (the diagonal of W^-1 over (q0, arm)) and
    calls :meth:`_setup_qp` in its ``__init__``.
    """

    def _setup_qp(self, robot, m: int, backend: str, fast: bool, limit_horizon: float,
                  velocity_horizon: float, eps: float, rho: float, lower, upper,
                  pitch_accel_bound: float, wpi=wpi_solve) -> None:  # fmt: skip
        """Validate the options and build the solver (arguments as :class:`SpatialQPCoGTask`'s; m:
        the task's rows; wpi: the m-row pseudo-inverse kernel of the clipped fallback)."""
        installed = installed_backends()
        allowed = FAST_BACKENDS if fast else installed
        if backend not in allowed or backend not in installed:
            raise TwmmInputError(
                f"backend: {backend!r} is not available{' for the fast path' if fast else ''};"
                f" installed: {installed}" + (f", fast path: {list(FAST_BACKENDS)}" if fast else "")
            )
        self.backend = backend
        self.fast = fast
        #: the solver in use: "qp-fast:<backend>" or "qp:<backend>" (through qpsolvers)
        self.solver = f"qp-fast:{backend}" if fast else f"qp:{backend}"
        self.T = positive("limit_horizon", limit_horizon)
        self.Tv = positive("velocity_horizon", velocity_horizon)
        self.eps = positive("eps", eps)
        self.rho = positive("rho", rho)
        self.lower = np.array(robot.lower if lower is None else lower, dtype=float)
        self.upper = np.array(robot.upper if upper is None else upper, dtype=float)
        self.vmax = np.array(robot.velocity_limit, dtype=float)
        self.pitch_bound = positive("pitch_accel_bound", pitch_accel_bound)
        n1 = 1 + robot.n_arm
        self.W = np.diag(1.0 / self.w_inv)
        self._neg_w = -1.0 / self.w_inv
        self._solver = (FAST_SOLVERS[backend](self.W, n1, self.eps, self.pitch_bound, m) if fast
                        else None)  # fmt: skip
        self._wpi = wpi
        n = robot.n_arm
        self.torque_lb = np.full(n, -BIG)
        self.torque_ub = np.full(n, BIG)
        self._torque_model = (np.zeros(n), np.ones(n), np.ones(n))
        self._use_model = False
        self._offset: np.ndarray | None = None
        self._d_sum = np.zeros(n)
        self.status = "optimal"
        self._lb = np.zeros(n)
        self._ub = np.zeros(n)
        self._q = np.zeros(n1)

    def attach_joint_observer(self, dob, effort) -> None:
        """Bound the torques through the joint DOB's model tau = Mn a + d_hat."""
        self.use_torque_model(dob.d_hat, dob.nominal, effort)

    def set_torque_bounds(self, lb: np.ndarray, ub: np.ndarray) -> None:
        """Acceleration bounds [rad/s^2] that keep the joint torques within their limits."""
        n = self.n_arm
        self.torque_lb, self.torque_ub = as_vector("lb", lb, n), as_vector("ub", ub, n)
        self._use_model = False

    def use_torque_model(self, d_hat: np.ndarray, nominal: np.ndarray, effort: np.ndarray,
                         offset: np.ndarray | None = None) -> None:  # fmt: skip
        """Torque bounds from a joint DOB's model tau = Mn a + d_hat (+ ``offset``) within
        +-effort [N m], read every tick (``d_hat``, ``nominal`` and ``offset`` are the
        owners' arrays, updated in place; ``offset``, e.g. a feed-forward torque, is added to
        d_hat)."""
        n = self.n_arm
        self._torque_model = (d_hat, as_vector("nominal", nominal, n),
                              as_vector("effort", effort, n))  # fmt: skip
        self._offset = None if offset is None else as_vector("offset", offset, n)
        self._use_model = True

    def _bounds(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d_hat, nominal, effort = self._torque_model
        if self._offset is not None:
            d_hat = np.add(d_hat, self._offset, out=self._d_sum)
        acceleration_bounds(q, dq, self.lower, self.upper, self.vmax, self.T, self.Tv,
                            self.torque_lb, self.torque_ub, d_hat, nominal, effort,
                            self._use_model, self._lb, self._ub)  # fmt: skip
        return self._lb, self._ub

    def bounds(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Acceleration bounds of the arm joints at (q, dq) [rad/s^2] (new arrays)."""
        n = self.n_arm
        lb, ub = self._bounds(as_vector("q", q, n), as_vector("dq", dq, n))
        return lb.copy(), ub.copy()

    def _limited(self, J, b, target, lb, ub) -> np.ndarray:
        """The QP's solution nearest ``target`` (in W) with J qdd = b inside the bounds, or
        the documented fallbacks; sets :attr:`status`. Never NaN."""
        q = self._q
        np.multiply(self._neg_w, target, out=q)  # -W target (W diagonal)
        x = self._solve(q, J, b, lb, ub)
        self.status = "optimal"
        if x is None or not np.all(np.isfinite(x)):
            x = self._soft(target, J, b, lb, ub)
            self.status = "soft"
        if x is None or not np.all(np.isfinite(x)):
            x = np.empty(J.shape[1])
            check_solvable(self._wpi(J, self.w_inv, b, target, True, x))
            x[1:] = np.clip(x[1:], lb, ub)
            self.status = "clipped"
        return x

    def _solve(self, q, J, b, lb, ub):
        if self._solver is not None:
            return self._solver.solve(q, J, b, lb, ub)
        import qpsolvers

        n1 = J.shape[1]
        lo = np.concatenate(([-self.pitch_bound], lb))
        hi = np.concatenate(([self.pitch_bound], ub))
        P, A = self.W, J
        opts: dict = {}
        if self.backend == "osqp":
            from scipy import sparse

            P, A = sparse.csc_matrix(P), sparse.csc_matrix(A)
            opts = {"eps_abs": self.eps, "eps_rel": self.eps, "polishing": True}
        elif self.backend == "proxqp":
            opts = {"eps_abs": self.eps, "eps_rel": 0.0}
        return qpsolvers.solve_qp(P, q, A=A, b=b, lb=lo, ub=hi, solver=self.backend,
                                  initvals=np.zeros(n1), **opts)  # fmt: skip

    def _soft(self, qn, J, b, lb, ub):
        import qpsolvers

        P = self.W + self.rho * J.T @ J
        q = -self.W @ qn - self.rho * J.T @ b
        lo = np.concatenate(([-self.pitch_bound], lb))
        hi = np.concatenate(([self.pitch_bound], ub))
        solver = "daqp" if "daqp" in installed_backends() else self.backend
        return qpsolvers.solve_qp(P, q, lb=lo, ub=hi, solver=solver)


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
        pitch_accel_bound: bound on the passive pitch's entry of the solution [rad/s^2]. The
            pseudo-inverse gives it ~1/w11 of the task (a few 0.01 rad/s^2), so the bound is
            inactive in normal operation; when the limits block the task it stops the QP from
            loading the task onto the passive joint, which nothing actuates.
    """

    name = "cog-qp"
    #: its solver's keys (a subclass, or a task declaring them, takes them too)
    config_keys = frozenset({"qp_backend", "qp_fast"})

    def __init__(
        self,
        robot,
        rows: tuple[int, ...],
        gains: CoGGains | None = None,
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
