# Long file: the 3D CoG task's kernels beside the one class that calls them.
"""Arm task ``"cog"``: the arm moves its CoG (x, y, z) in the vehicle frame, pitch weighted out.

The paper's CoG task (its kernels: :mod:`twmm_wbc.control.cog_kernels`) on m rows of the arm
CoG's 3 x (1 + n) Jacobian (:meth:`~twmm_wbc.robot.robot.Robot.arm_cog`): m = 3 for a spatial
arm, m = 2 (the x and z rows) for an arm whose joints all turn about the pitch axis, such as
the paper's, whose CoG cannot move sideways (its y row is zero, and J W^-1 J^T of the three
rows singular):

    q_ddot_ref = J+ (x_ddot_ref - J_dot q_dot) + (I - J+ J) q_ddot_null          (eq. 46)

with J+ = W^-1 J^T (J W^-1 J^T)^-1 (eq. 47), W = diag(w11, 1..1) (eq. 48), the workspace PD of
eq. 50 and the workspace DOB, all by the kernels of :mod:`twmm_wbc.control.cog_kernels` (one
implementation, generic in m). The m x m inverse is closed form: the 2 x 2 kernel for m = 2,
the adjugate for m = 3. The null-space term is the planar manipulability gradient (eq. 51, 54;
its analytic Hessian holds only for a planar chain) for m = 2, else a joint posture:
q_ddot_null = k_post (q_post - q) - k_nv dq, the posture the one at reset.

Joint limits. A joint at its limit (within :data:`AT_LIMIT`) that the solution would drive
further into it is locked for the tick: the task is solved again without it (its weight and
null-space term 0), and the end-effector task below it sees the same weights. The arm then
makes the acceleration the workspace DOB is told, and neither it nor the joint DOB integrates
the stop's reaction as a disturbance (on the exact plant, a Z1 joint held on its stop by the
task wound both up until the wheels lifted off); the joint leaves the limit as soon as the
task's solution turns away from it.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled.jit import kernel
from ..compiled.packed import KeptArrays, kept_arrays
from ..errors import TwmmInputError
from ..validation import as_scalar, as_vector, positive
from .cog_kernels import (
    DRIFT,
    KNP,
    PROJECT,
    REF,
    RHS,
    XDD,
    CoGGains,
    achieved_task,
    check_solvable,
    null_space_reference,
    task_rhs,
    workspace_command,
    wpi_solve,
)
from .interfaces import ArmTask
from .observers import TAU_PREV, DisturbanceObserver
from .registry import register_arm_task

#: The rows of each explicit choice.
TASK_ROWS = {"xz": (0, 2), "xyz": (0, 1, 2), "xy": (0, 1)}
#: The spatial command fields of the CoG task by row name.
_AXES = ("x", "y", "z")
#: how near a joint limit [rad] a joint counts as on it (:func:`lock_at_limits`)
AT_LIMIT = 1e-4


#: The CoG task's gains by their name before 0.3 (the same class).
SpatialCoGGains = CoGGains


@kernel
def wpi_solve3(J, w_inv, b, qn, project, out):
    """The 3-row eq. 46-47: out = J+ (b - J qn) + qn (or J+ b + qn), the 3 x 3
    A = J W^-1 J^T inverted by its adjugate. Returns det(A); for a singular A (det not above
    1e-12 times the product of its diagonal, which bounds it) ``out`` is zeroed."""
    n1 = J.shape[1]
    a = 0.0
    b01 = 0.0
    b02 = 0.0
    d = 0.0
    e = 0.0
    f = 0.0
    r0 = b[0]
    r1 = b[1]
    r2 = b[2]
    for k in range(n1):
        w = w_inv[k]
        j0 = J[0, k]
        j1 = J[1, k]
        j2 = J[2, k]
        a += j0 * w * j0
        b01 += j0 * w * j1
        b02 += j0 * w * j2
        d += j1 * w * j1
        e += j1 * w * j2
        f += j2 * w * j2
        if project:
            q = qn[k]
            r0 -= j0 * q
            r1 -= j1 * q
            r2 -= j2 * q
    c00 = d * f - e * e  # the adjugate (symmetric)
    c01 = b02 * e - b01 * f
    c02 = b01 * e - b02 * d
    c11 = a * f - b02 * b02
    c12 = b01 * b02 - a * e
    c22 = a * d - b01 * b01
    det = a * c00 + b01 * c01 + b02 * c02
    if not det > 1e-12 * a * d * f:  # singular (or NaN): the caller raises
        for k in range(n1):
            out[k] = 0.0
        return 0.0
    y0 = (c00 * r0 + c01 * r1 + c02 * r2) / det
    y1 = (c01 * r0 + c11 * r1 + c12 * r2) / det
    y2 = (c02 * r0 + c12 * r1 + c22 * r2) / det
    for k in range(n1):
        out[k] = w_inv[k] * (J[0, k] * y0 + J[1, k] * y1 + J[2, k] * y2) + qn[k]
    return det


@kernel
def posture_reference(k_post, knv, posture, q, dq, qn):
    """The posture null-space term over (q0, arm) into ``qn``: none for the pitch, arm joint
    k gets ``k_post (posture_k - q_k) - knv_k dq_k`` [rad/s^2]."""
    qn[0] = 0.0
    for k in range(1, qn.shape[0]):
        qn[k] = k_post * (posture[k - 1] - q[k]) - knv[k - 1] * dq[k]


@kernel
def lock_at_limits(limits, q, out, w_inv, qn):
    """Lock the joints the solution ``out`` drives further into a joint limit they are at
    (within :data:`AT_LIMIT`): their weight in ``w_inv`` and null-space term in ``qn`` set to
    0, so a solve with them gives them no acceleration. ``limits``: the lower and upper angles
    over (q0, arm) [rad] (+-inf: none). Returns whether any joint was locked."""
    locked = False
    for k in range(out.shape[0]):
        if (q[k] >= limits[1, k] - AT_LIMIT and out[k] > 0.0) or (
            q[k] <= limits[0, k] + AT_LIMIT and out[k] < 0.0
        ):
            w_inv[k] = 0.0
            qn[k] = 0.0
            locked = True
    return locked


@kernel(inline=True)
def wpi_solve_rows(J, w_inv, b, qn, project, out):
    """:func:`wpi_solve3` for 3 rows, :func:`~twmm_wbc.control.cog_kernels.wpi_solve` for 2.
    Returns det(A)."""
    if J.shape[0] == 3:
        return wpi_solve3(J, w_inv, b, qn, project, out)
    return wpi_solve(J, w_inv, b, qn, project, out)


@kernel(inline=True)
def wpi_tick3(gains, k_post, use_posture, cmd, pos, vel, J, dJdq, q, dq, w_inv, knv, posture,
              S, work, qn, out, limits, w_nom):  # fmt: skip
    """One tick of the m-row task (m = 2 or 3) in one call: eq. 50 + workspace DOB, the
    null-space term (manipulability or posture), eq. 46-47 and the DOB's anti-windup
    (:mod:`twmm_wbc.control.cog_kernels`). Returns (V, det); V is 0 with the posture.

    At a joint limit (``limits``, module docstring "Joint limits"), a joint the solution
    drives further into it is locked (:func:`lock_at_limits`) and the task solved again
    without it: the workspace DOB is then told an acceleration the arm can make, and the
    weights ``w_inv`` of the tick (from ``w_nom``) lock it for the end-effector task too.

    Args: gains packed as :data:`~twmm_wbc.control.cog_kernels.KP`..; cmd = positions, rates,
    accelerations of the m rows; q, dq: angles and rates over (q0, arm)."""
    drift = gains[DRIFT] != 0.0
    workspace_command(gains, cmd, pos, vel, S, work)
    V = 0.0
    if use_posture:
        posture_reference(k_post, knv, posture, q, dq, qn)
    else:
        V = null_space_reference(J, gains[KNP], knv, dq, qn)
    task_rhs(work[XDD], dJdq, drift, work[RHS])
    project = gains[PROJECT] != 0.0
    for k in range(w_inv.shape[0]):
        w_inv[k] = w_nom[k]
    det = wpi_solve_rows(J, w_inv, work[RHS], qn, project, out)
    if det > 0.0 and lock_at_limits(limits, q, out, w_inv, qn):
        det = wpi_solve_rows(J, w_inv, work[RHS], qn, project, out)
    achieved_task(J, out, dJdq, drift, S[TAU_PREV])
    return V, det


@kernel
def select_rows(rows, pos, vel, J, dJdq, pos_out, vel_out, J_out, dJdq_out):
    """Copy the task's rows of the arm CoG terms into contiguous buffers."""
    for i in range(rows.shape[0]):
        r = rows[i]
        pos_out[i] = pos[r]
        vel_out[i] = vel[r]
        dJdq_out[i] = dJdq[r]
        for k in range(J.shape[1]):
            J_out[i, k] = J[r, k]


@kernel(inline=True)
def task_tick3(rows, cpos, cvel, cJ, cdJdq, gains, k_post, use_posture, cmd, pos, vel, J, dJdq,
               q, dq, w_inv, knv, posture, S, work, qn, out, limits, w_nom):  # fmt: skip
    """:func:`select_rows` of the arm CoG terms (cpos, cvel, cJ, cdJdq: its 3 rows) into the
    task's (pos, vel, J, dJdq), then :func:`wpi_tick3`, in one call. Returns (V, det)."""
    select_rows(rows, cpos, cvel, cJ, cdJdq, pos, vel, J, dJdq)
    return wpi_tick3(gains, k_post, use_posture, cmd, pos, vel, J, dJdq, q, dq, w_inv, knv,
                     posture, S, work, qn, out, limits, w_nom)  # fmt: skip


@kernel
def hold_rows(rows, hold, cmd, cog3):
    """The packed command ``cmd`` (positions, rates, accelerations of the rows) and the
    (x, y, z) target ``cog3`` [m] of a command with no CoG field set: the held CoG ``hold``,
    at rest."""
    m = rows.shape[0]
    for i in range(m):
        r = rows[i]
        cmd[i] = hold[r]
        cog3[r] = hold[r]
        cmd[m + i] = 0.0
        cmd[2 * m + i] = 0.0


@kernel
def lateral_command(cmd, cog3, m, y, dy, ddy):
    """Override the y row (index 1) of the packed command of ``m`` rows and of ``cog3`` with
    y [m], its rate [m/s] and acceleration [m/s^2]."""
    cmd[1] = y
    cmd[m + 1] = dy
    cmd[2 * m + 1] = ddy
    cog3[1] = y


def lateral_row_moves(J: np.ndarray, tol: float = 1e-9) -> bool:
    """Whether the arm can move its CoG sideways: the y row of the CoG Jacobian is not zero
    (all arm joints about the pitch axis leave it zero at every posture)."""
    return bool(np.max(np.abs(J[1, 1:])) > tol)


def task_rows(robot, choice: str) -> tuple[int, ...]:
    """The CoG task's rows on ``robot`` (a :class:`~twmm_wbc.robot.robot.Robot`) for
    the ``cog.rows`` choice: (0, 2), (0, 1, 2) or (0, 1); "auto": (0, 1, 2) if the arm can move
    its CoG sideways (:func:`lateral_row_moves` at a posture inside the limits), else (0, 2)."""
    if choice in TASK_ROWS:
        return TASK_ROWS[choice]
    c = np.zeros(robot.nc)
    c[6:] = np.clip(0.0, robot.lower, robot.upper) + 0.1 * (robot.upper - robot.lower) * 0.37
    return (0, 1, 2) if lateral_row_moves(robot.arm_cog(c, np.zeros(robot.n)).J) else (0, 2)


def _field(cmd, name: str) -> float | None:
    """The command's field ``name`` (None if unset), checked finite, naming it."""
    value = getattr(cmd, name, None)
    if value is None or (isinstance(value, float) and math.isfinite(value)):
        return value
    return as_scalar(f"command.{name}", value)


class _CoG3:
    """A sagittal CoG's terms (x, z rows: pos, vel, J over (q0, arm), dJdq) as 3 rows, the y
    row zero."""

    def __init__(self, cog):
        J = np.asarray(cog.J)
        self.pos, self.vel, self.dJdq = (np.array([x[0], 0.0, x[1]])
                                         for x in (cog.pos, cog.vel, cog.dJdq))  # fmt: skip
        self.J = np.zeros((3, J.shape[1]))
        self.J[[0, 2]] = J


@register_arm_task("cog", robots=("spatial",))
class SpatialCoGTask(KeptArrays, ArmTask):
    """The 3D CoG task (module docstring): joint accelerations over (q0, arm) per tick.

    An :class:`~twmm_wbc.control.interfaces.ArmTask`: an instance goes where its name does
    (``Controller(robot, arm_task=SpatialCoGTask.from_config(robot, config))``). The controller
    drives it on the 3D CoG (:meth:`reset` with the CoG terms, :meth:`step`);
    :meth:`accelerations` (and :meth:`reset` given the terms and a State) is the interface's
    entry on a sagittal view's reduced state and terms, whose CoG has the x and z rows only.

    Args:
        n_arm: number of arm joints; rows: the task's rows of (x, y, z), e.g. (0, 2) or
            (0, 1, 2); gains: parameters; dt: sample time [s].
    """

    #: the arrays a compiled tick keeps in its buffer
    # (:class:`~twmm_wbc.compiled.packed.KeptArrays`)
    KEPT = kept_arrays(gains="_gains", cmd="_cmd", pos="_pos", vel="_vel", J="_J", dJdq="_dJdq",
                       w_inv="w_inv", knv="knv", posture="posture", work="_work", qn="_qn",
                       out="_out", hold="hold", cog3="cog3", limits="limits",
                       w_nom="w_nom")  # fmt: skip

    name = "cog"
    #: the Command fields a task may read (an instance reads those of its rows)
    command_fields = frozenset(f"{p}{a}_cog" for a in "xyz" for p in ("", "d", "dd"))

    @classmethod
    def from_config(cls, robot, config) -> SpatialCoGTask:
        """The task of :class:`~twmm_wbc.control.config.ControllerConfig` on
        ``robot`` (rows: :func:`task_rows` of ``config.cog.rows``)."""
        rows = task_rows(robot, config.cog.rows)
        return cls(robot.n_arm, rows, config.cog, config.dt, limits=(robot.lower, robot.upper))

    def __init__(self, n_arm: int, rows: tuple[int, ...], gains: CoGGains | None = None,
                 dt: float = 1e-3, limits=None):  # fmt: skip
        self.gains = g = gains or CoGGains()
        if tuple(rows) not in TASK_ROWS.values():
            raise TwmmInputError(f"rows: one of {sorted(TASK_ROWS.values())}, got {rows!r}")
        self.rows = np.array(rows, dtype=np.int64)
        m = self.m = len(rows)
        planar = tuple(rows) == (0, 2)
        null = g.null if g.null != "auto" else ("manipulability" if planar else "posture")
        if null == "manipulability" and not planar:
            raise TwmmInputError(
                "cog.null: the manipulability gradient is the planar chain's (2 rows); "
                "use 'posture' with 3 rows"
            )
        self.null = null
        self._use_posture = null == "posture"
        self.n_arm = n_arm
        self.dt = positive("dt", dt)
        knv = np.asarray(g.knv, dtype=float)
        self.knv = knv if knv.shape[0] == n_arm else np.resize(knv, n_arm)
        #: the joint weights' inverse over (q0, arm): nominal, and this tick's (0: locked)
        self.w_nom = np.concatenate(([1.0 / g.w11], np.ones(n_arm)))
        self.w_inv = self.w_nom.copy()
        #: the lower and upper joint limits over (q0, arm) [rad] (the pitch has none)
        self.limits = np.full((2, 1 + n_arm), math.inf)
        self.limits[0] = -math.inf
        if limits is not None:
            self.limits[0, 1:] = as_vector("limits[0]", limits[0], n_arm)
            self.limits[1, 1:] = as_vector("limits[1]", limits[1], n_arm)
        self.wdob = DisturbanceObserver(np.ones(m), g.cutoff_workspace, dt)
        self._gains = np.array([g.kp, g.kv, g.knp, float(g.drift), float(g.project_null)])
        self._work = np.zeros((3, m))
        #: x_ddot_ref of eq. 50 of the last tick [m/s^2] (a view)
        self.x_ddot_ref = self._work[REF]
        self._qn = np.zeros(1 + n_arm)
        self._pos, self._vel, self._dJdq = np.zeros(m), np.zeros(m), np.zeros(m)
        self._J = np.zeros((m, 1 + n_arm))
        self.posture = np.zeros(n_arm)
        self.hold = np.zeros(3)  # the CoG (x, y, z) at reset [m]
        self._cmd = np.zeros(3 * m)  # positions, rates, accelerations of the rows
        self.cog3 = np.zeros(3)  # the (x, y, z) command of the last tick [m]
        self.V = 0.0
        self._out = np.zeros(1 + n_arm)
        #: per row: (index, row, the names of its position, rate and acceleration fields)
        self._fields = tuple((i, int(r), tuple(f"{p}{_AXES[r]}_cog" for p in ("", "d", "dd")))
                             for i, r in enumerate(rows))  # fmt: skip
        self._cmd_mv, self._cog3_mv = memoryview(self._cmd), memoryview(self.cog3)
        #: the Command fields it reads
        self.command_fields = frozenset(f"{p}{_AXES[r]}_cog" for r in rows for p in ("", "d", "dd"))

    def _bound(self) -> None:
        self.x_ddot_ref = self._work[REF]
        #: read_command's writes into the packed command and the target (the arrays' memory)
        self._cmd_mv, self._cog3_mv = memoryview(self._cmd), memoryview(self.cog3)

    @property
    def jacobian(self) -> np.ndarray:
        """The task rows' Jacobian over (q0, arm) of the last tick (m x (1 + n), a view)."""
        return self._J

    @property
    def solution(self) -> np.ndarray:
        """The joint accelerations over (q0, arm) of the last tick [rad/s^2] (a view)."""
        return self._out

    @property
    def uses_posture(self) -> bool:
        """Whether the null-space term is the joint posture (else the manipulability)."""
        return self._use_posture

    def x_rates(self) -> tuple[float, float]:
        """The x row's commanded rate [m/s] and acceleration [m/s^2] of this tick."""
        m = self.m
        return float(self._cmd[m]), float(self._cmd[2 * m])

    def reset(self, cog, q_arm) -> None:
        """Hold the CoG of ``cog`` (a :class:`~twmm_wbc.robot.robot.SpatialCoG`) and the
        posture ``q_arm`` [rad]; start the workspace DOB at the CoG velocity. Given a sagittal
        view's terms and a :class:`~twmm_wbc.robot.state.State` (the ArmTask interface's
        ``reset(terms, meas)``): the x, z rows of ``terms.cog`` and the measured posture."""
        if hasattr(q_arm, "q0"):  # (terms, meas): the interface's call
            cog, q_arm = self._sagittal_cog(cog.cog), q_arm.q
        self.hold[:] = cog.pos
        self.cog3[:] = cog.pos
        self.posture[:] = q_arm
        self.wdob.reset(cog.vel[self.rows])
        self._cmd[:] = 0.0
        self._cmd[: self.m] = cog.pos[self.rows]

    def set_command(self, cmd) -> np.ndarray:
        """Read the command's CoG fields into the packed command; a field of a row the task
        does not have raises. Returns the (x, y, z) target [m]."""
        if self.unset(cmd):  # the common case: no field to check
            hold_rows(self.rows, self.hold, self._cmd, self.cog3)
            return self.cog3
        return self.read_command(cmd)

    def read_command(self, cmd) -> np.ndarray:
        """:meth:`set_command` of a command that sets a CoG field (:meth:`unset` is False):
        the rows' fields, each checked finite. Returns the (x, y, z) target [m]."""
        buf, cog3 = self._cmd_mv, self._cog3_mv  # (a memoryview's item write is the cheaper)
        m, hold = self.m, self.hold
        for i, r, names in self._fields:
            x = getattr(cmd, names[0], None)
            dx = getattr(cmd, names[1], None)
            ddx = getattr(cmd, names[2], None)
            if x is None and dx is None and ddx is None:  # the common case, no field to check
                buf[i] = cog3[r] = hold[r]
                buf[m + i] = buf[2 * m + i] = 0.0
                continue
            if not (x is None or (isinstance(x, float) and math.isfinite(x))):
                x = _field(cmd, names[0])
            if not (dx is None or (isinstance(dx, float) and math.isfinite(dx))):
                dx = _field(cmd, names[1])
            if not (ddx is None or (isinstance(ddx, float) and math.isfinite(ddx))):
                ddx = _field(cmd, names[2])
            buf[i] = x = hold[r] if x is None else x
            buf[m + i] = 0.0 if dx is None else dx
            buf[2 * m + i] = 0.0 if ddx is None else ddx
            cog3[r] = x
        return self.cog3

    def set_lateral(self, y: float, dy: float = 0.0, ddy: float = 0.0) -> None:
        """Override this tick's y target [m] with its rate [m/s] and acceleration [m/s^2]
        (the lateral margin's lean; 3 rows only)."""
        lateral_command(self._cmd, self.cog3, self.m, float(y), float(dy), float(ddy))

    def unset(self, cmd) -> bool:
        """Whether the command sets none of the CoG fields (of any row; a command without
        the fields, e.g. a planar :class:`~twmm_wbc.control.command.Command`, sets none of y's)."""
        try:  # (attribute reads: faster than getattr with a default)
            return (cmd.x_cog is None and cmd.z_cog is None and cmd.dx_cog is None
                    and cmd.dz_cog is None and cmd.ddx_cog is None and cmd.ddz_cog is None
                    and cmd.y_cog is None and cmd.dy_cog is None
                    and cmd.ddy_cog is None)  # fmt: skip
        except AttributeError:  # a command without the y fields
            return all(getattr(cmd, f"{p}{a}_cog", None) is None for p in ("", "d", "dd")
                       for a in _AXES)  # fmt: skip

    def accelerations(self, terms, qr: np.ndarray, vr: np.ndarray, cmd) -> np.ndarray:
        """The ArmTask interface's tick on a sagittal view: the command read
        (:meth:`set_command`), then :meth:`step` on the x, z rows of ``terms.cog`` at the
        reduced state ``qr``, ``vr`` (theta_w, q0, arm) [rad, rad/s]."""
        self.set_command(cmd)
        return self.step(self._sagittal_cog(terms.cog), qr[1:], vr[1:])

    def _sagittal_cog(self, cog) -> _CoG3:
        """The 3-row CoG terms of a sagittal CoG (x, z rows; y none).

        Raises:
            TwmmInputError: the task holds the y row, which a sagittal view has not.
        """
        if 1 in self.rows:
            raise TwmmInputError(
                "arm task: a CoG task with the y row runs on the 3D CoG, not a sagittal view's"
            )
        return _CoG3(cog)

    def cog_command(self) -> np.ndarray:
        """The arm-CoG command (x, z) of the last tick [m]."""
        return self.cog3[[0, 2]]

    def step(self, cog, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Joint accelerations over (q0, arm) [rad/s^2] (a buffer, overwritten next tick).

        Args:
            cog: the arm CoG terms of this tick (3 rows); q, dq: angles and rates over
                (q0, arm) [rad, rad/s].
        """
        self.V, det = task_tick3(self.rows, cog.pos, cog.vel, cog.J, cog.dJdq, self._gains,
                                 self.gains.k_posture, self._use_posture, self._cmd, self._pos,
                                 self._vel, self._J, self._dJdq, q, dq, self.w_inv, self.knv,
                                 self.posture, self.wdob.state, self._work, self._qn,
                                 self._out, self.limits, self.w_nom)  # fmt: skip
        check_solvable(det)
        return self._out

    def log(self) -> dict[str, float]:
        """Manipulability (2 rows) and the workspace reference of the last tick."""
        out = {"V": float(self.V)}
        for i, r in enumerate(self.rows):
            out[f"{_AXES[r]}dd_ref"] = float(self.x_ddot_ref[i])
        return out


__all__ = ["SpatialCoGGains", "SpatialCoGTask", "lateral_row_moves", "task_rows", "wpi_solve3"]
