"""CoG layer: the arm moves the arm CoG while the passive pitch stays out of the task (3.2).

Joint-space acceleration reference (eq. 46, 49):

    q_ddot_ref = J+ (x_ddot_ref - J_dot q_dot) + (I - J+ J) q_ddot_null

with the weighted pseudo-inverse J+ = W^-1 J^T (J W^-1 J^T)^-1 (eq. 47), W = diag(w11, 1..1)
(eq. 48; w11 large keeps the passive pitch out), the workspace PD of eq. 50 with
Kp = omega^2, Kv = 2 omega (errata to eq. 52-53), and the null-space term of eq. 51,
q_ddot_null = -K_np dV/dq - K_nv q_dot with the manipulability V = sqrt(det(J J^T)) (eq. 54)
and its analytic gradient. A workspace DOB (eq. 45 on the CoG, unit nominal mass) adds the
low-frequency CoG acceleration error to the reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..compiled.jit import kernel
from ..robot.planar import ArmCoG
from ..validation import as_scalar, as_vector, positive, positive_fields, positive_vector
from .interfaces import ArmTask
from .observers import D_HAT, TAU_PREV, DisturbanceObserver, dob_update
from .registry import register_arm_task


@dataclass(frozen=True)
class CoGGains:
    """Parameters of the CoG task (Table 4).

    Attributes:
        kp [1/s^2], kv [1/s]: workspace PD (eq. 50).
        w11: weight of the passive pitch in W (eq. 48).
        knp [rad^2/(m^2 s^2)]: null-space manipulability gain (eq. 51; not in Table 4).
        knv: null-space velocity damping per arm joint [1/s] (Table 4: 80, 20, 20).
        cutoff_workspace [rad/s]: workspace DOB (Table 4: 5).
        project_null: apply (I - J+ J) to the null-space term (eq. 46); the paper's eq. 49
            leaves it to the DOBs.
        drift: subtract J_dot q_dot (eq. 46); eq. 49 leaves it to the DOBs.
    """

    kp: float = 225.0
    kv: float = 30.0
    w11: float = 1000.0
    knp: float = 2000.0
    knv: tuple[float, ...] = (80.0, 20.0, 20.0)
    cutoff_workspace: float = 5.0
    project_null: bool = True
    drift: bool = True

    def __post_init__(self) -> None:
        positive_fields(self, "kp", "kv", "w11", "knp", "cutoff_workspace")
        positive_vector("knv", self.knv)


@kernel
def planar_manipulability_gradient(J, grad):
    """V (eq. 54) and dV/dq into ``grad`` for the planar chain, whose CoG Hessian is
    H[j, k] = E J[:, max(j, k)] (see ArmCoG.H), in O(n).

    With B = det(A) A^-1 J, dV/dq_k = V/det sum_j B[:, j] . E J[:, max(j, k)]; E J[:, s] is
    (J[1, s], -J[0, s]). The terms j < k use column k, the terms j >= k their own column j.
    """
    n1 = J.shape[1]
    a = 0.0
    b = 0.0
    d = 0.0
    for k in range(n1):
        a += J[0, k] * J[0, k]
        b += J[0, k] * J[1, k]
        d += J[1, k] * J[1, k]
    det = a * d - b * b
    if det <= 0.0:
        for k in range(n1):
            grad[k] = 0.0
        return 0.0
    V = math.sqrt(det)
    scale = V / det
    # tail[k] = sum_{j >= k} B[:, j] . E J[:, j]
    tail = 0.0
    for k in range(n1 - 1, -1, -1):
        b0 = d * J[0, k] - b * J[1, k]
        b1 = a * J[1, k] - b * J[0, k]
        tail += b0 * J[1, k] - b1 * J[0, k]
        grad[k] = tail
    p0 = 0.0  # sum_{j < k} B[:, j]
    p1 = 0.0
    for k in range(n1):
        grad[k] = scale * (grad[k] + p0 * J[1, k] - p1 * J[0, k])
        p0 += d * J[0, k] - b * J[1, k]
        p1 += a * J[1, k] - b * J[0, k]
    return V


@kernel
def null_space_reference(J, knp, knv, dq, qn):
    """q_ddot_null of eq. 51 over (q0, arm) into ``qn``, ascending V: the pitch gets none,
    arm joint k gets ``knp dV/dq_k - knv_k dq_k``. Returns V."""
    V = planar_manipulability_gradient(J, qn)
    qn[0] = 0.0
    for k in range(1, qn.shape[0]):
        qn[k] = knp * qn[k] - knv[k - 1] * dq[k]
    return V


@kernel
def wpi_solve(J, w_inv, b, qn, project, out):
    """out = J+ (b - J qn) + qn (eq. 46), or J+ b + qn without the projection, with the
    weighted pseudo-inverse J+ = W^-1 J^T (J W^-1 J^T)^-1 of eq. 47 in closed form.
    Returns det(J W^-1 J^T); for a singular one (det <= 1e-18 or NaN) ``out`` is zeroed and
    the caller raises (:func:`check_solvable`)."""
    n1 = J.shape[1]
    a = 0.0
    c = 0.0
    d = 0.0
    r0 = b[0]
    r1 = b[1]
    for k in range(n1):
        a += J[0, k] * w_inv[k] * J[0, k]
        c += J[0, k] * w_inv[k] * J[1, k]
        d += J[1, k] * w_inv[k] * J[1, k]
        if project:
            r0 -= J[0, k] * qn[k]
            r1 -= J[1, k] * qn[k]
    det = a * d - c * c
    if not det > 1e-18:  # singular (or NaN): no solution; the caller raises
        for k in range(n1):
            out[k] = 0.0
        return det
    y0 = (d * r0 - c * r1) / det
    y1 = (a * r1 - c * r0) / det
    for k in range(n1):
        out[k] = w_inv[k] * (J[0, k] * y0 + J[1, k] * y1) + qn[k]
    return det


#: Entries of a CoG task's packed gains: kp [1/s^2], kv [1/s], knp, drift, project (1 or 0).
KP, KV, KNP, DRIFT, PROJECT = range(5)
#: Rows of a CoG task's work array: x_ddot_ref (eq. 50), x_ddot_ref + d_hat, the task's b.
REF, XDD, RHS = range(3)


@kernel
def workspace_command(gains, cmd, pos, vel, S, work):
    """x_ddot_ref of eq. 50 into ``work[REF]``, and ``work[XDD] = x_ddot_ref + d_hat`` with the
    workspace DOB (state ``S``, unit nominal mass) updated with the CoG velocity.

    ``cmd`` = (x, z [m], dx, dz [m/s], ddx, ddz [m/s^2]) of the CoG command: the positions,
    rates and accelerations of the task's m rows (m = 2 here; the 3D task's m = 3,
    :mod:`twmm_wbc.control.cog_task`)."""
    kp, kv = gains[KP], gains[KV]
    m = pos.shape[0]
    for i in range(m):
        work[REF, i] = cmd[2 * m + i] + kp * (cmd[i] - pos[i]) + kv * (cmd[m + i] - vel[i])
    dob_update(S, vel)
    for i in range(m):
        work[XDD, i] = work[REF, i] + S[D_HAT, i]


@kernel
def task_rhs(xdd, dJdq, drift, b):
    """b = x_ddot - J_dot q_dot (eq. 46), or x_ddot without the drift term (eq. 49)."""
    for i in range(b.shape[0]):
        b[i] = xdd[i] - dJdq[i] if drift else xdd[i]


def check_solvable(det: float) -> None:
    """Raise if J W^-1 J^T was singular (``det`` from :func:`wpi_solve`)."""
    if not det > 1e-18:
        raise np.linalg.LinAlgError(f"CoG task: J W^-1 J^T is singular (det = {det:.3g})")


@kernel
def achieved_task(J, qdd, dJdq, drift, out):
    """The CoG acceleration a solution commands, J qdd (+ J_dot q_dot) [m/s^2]."""
    for i in range(J.shape[0]):
        acc = dJdq[i] if drift else 0.0
        for k in range(J.shape[1]):
            acc += J[i, k] * qdd[k]
        out[i] = acc


@kernel
def wpi_tick(gains, cmd, pos, vel, J, dJdq, dq, w_inv, knv, S, work, qn, out):
    """One pseudo-inverse tick in one call: eq. 50 + workspace DOB (state ``S``), eq. 51,
    eq. 46-47 and the anti-windup feedback (see CoGTask.step). Returns (V, det(J W^-1 J^T)).

    Args: ``gains`` and ``work`` packed as :data:`KP`.. and :data:`REF`..; ``cmd`` as in
    :func:`workspace_command`; qn: the null-space term (output); out: the accelerations."""
    drift = gains[DRIFT] != 0.0
    workspace_command(gains, cmd, pos, vel, S, work)
    V = null_space_reference(J, gains[KNP], knv, dq, qn)
    task_rhs(work[XDD], dJdq, drift, work[RHS])
    det = wpi_solve(J, w_inv, work[RHS], qn, gains[PROJECT] != 0.0, out)
    achieved_task(J, out, dJdq, drift, S[TAU_PREV])
    return V, det


#: the Command fields the CoG tasks read
COG_COMMAND_FIELDS = frozenset({"x_cog", "z_cog", "dx_cog", "dz_cog", "ddx_cog", "ddz_cog"})


@register_arm_task("cog")
class CoGTask(ArmTask):
    """The pseudo-inverse CoG task with null-space manipulability (eq. 46-51, 54).

    The command's ``x_cog``/``z_cog`` [m] (None: the CoG at reset) with their rates
    ``dx_cog``/``dz_cog`` [m/s] and accelerations ``ddx_cog``/``ddz_cog`` [m/s^2] (None: 0).

    Args:
        n_arm: number of arm joints; gains: parameters; dt: sample time [s].
    """

    command_fields = COG_COMMAND_FIELDS
    equilibrium_follows_command = True

    def __init__(self, n_arm: int, gains: CoGGains | None = None, dt: float = 1e-3):
        self.gains = gains or CoGGains()
        if len(self.gains.knv) != n_arm:
            knv = np.resize(np.asarray(self.gains.knv, dtype=float), n_arm)
        else:
            knv = np.asarray(self.gains.knv, dtype=float)
        self.knv = knv
        self.n_arm = n_arm
        self.dt = positive("dt", dt)
        self.w_inv = np.concatenate(([1.0 / self.gains.w11], np.ones(n_arm)))
        self.wdob = DisturbanceObserver([1.0, 1.0], self.gains.cutoff_workspace, dt)
        self.V = 0.0
        g = self.gains
        self._gains = np.array([g.kp, g.kv, g.knp, float(g.drift), float(g.project_null)])
        self._work = np.zeros((3, 2))
        #: x_ddot_ref of eq. 50 of the last tick [m/s^2] (a view)
        self.x_ddot_ref = self._work[REF]
        self._xdd = self._work[XDD]
        self._b = self._work[RHS]
        self._qn = np.zeros(1 + n_arm)
        self.hold = np.zeros(2)  # the CoG at reset [m]
        self._cmd = np.zeros(6)  # (x, z), rates, accelerations
        self._cmd_pos = self._cmd[0:2]

    @classmethod
    def from_config(cls, robot, config) -> CoGTask:
        return cls(robot.n_arm, config.cog, config.dt)

    def reset(self, terms, meas=None) -> None:
        """Start the workspace DOB at the CoG velocity; hold the CoG of ``terms``."""
        self.wdob.reset(terms.cog.vel)
        self.hold[:] = terms.cog.pos
        self._cmd[:2] = terms.cog.pos
        self._cmd[2:] = 0.0

    def cog_command(self) -> np.ndarray:
        """The CoG command (x, z) of the last tick [m]."""
        return self._cmd_pos

    def equilibrium_pitch(self, robot, qr) -> float:
        """The pitch [rad] that balances the robot with the arm CoG at its current command
        (x_cog held in the vehicle frame while the body pitches; the model's arm mass, with
        any estimated payload): :meth:`~twmm_wbc.robot.planar.PlanarRobot.cog_equilibrium_pitch`."""
        return robot.cog_equilibrium_pitch(float(self._cmd[0]))

    def accelerations(self, terms, qr, vr, cmd) -> np.ndarray:
        """Joint accelerations over (q0, arm) [rad/s^2] for the command's CoG target."""
        x, z = cmd.x_cog, cmd.z_cog
        x = self.hold[0] if x is None else x
        z = self.hold[1] if z is None else z
        dx, dz, ddx, ddz = cmd.dx_cog, cmd.dz_cog, cmd.ddx_cog, cmd.ddz_cog
        dx = 0.0 if dx is None else dx
        dz = 0.0 if dz is None else dz
        ddx = 0.0 if ddx is None else ddx
        ddz = 0.0 if ddz is None else ddz
        try:
            ok = math.isfinite(x + z + dx + dz + ddx + ddz)
        except TypeError:
            ok = False
        if not ok:  # name the bad field
            for name in sorted(COG_COMMAND_FIELDS):
                value = getattr(cmd, name)
                if value is not None:
                    as_scalar(f"command.{name}", value)
        buf = self._cmd
        buf[0] = x
        buf[1] = z
        buf[2] = dx
        buf[3] = dz
        buf[4] = ddx
        buf[5] = ddz
        return self.step(terms.cog, qr, vr, buf)

    def _workspace(self, cog: ArmCoG, cmd: np.ndarray) -> np.ndarray:
        workspace_command(self._gains, cmd, cog.pos, cog.vel, self.wdob.state, self._work)
        return self._xdd

    def workspace_reference(self, cog: ArmCoG, x_cmd, dx_cmd, ddx_cmd) -> np.ndarray:
        """x_ddot_ref of eq. 50 plus the workspace DOB's estimate [m/s^2] (updates the DOB).

        Args:
            x_cmd [m], dx_cmd [m/s], ddx_cmd [m/s^2]: the CoG command (x, z).
        """
        named = (("x_cmd", x_cmd), ("dx_cmd", dx_cmd), ("ddx_cmd", ddx_cmd))
        cmd = np.concatenate([as_vector(name, v, 2) for name, v in named])
        return self._workspace(cog, cmd).copy()

    def _null(self, cog: ArmCoG, dq: np.ndarray) -> np.ndarray:
        self.V = null_space_reference(cog.J, self.gains.knp, self.knv, dq, self._qn)
        return self._qn

    def null_reference(self, cog: ArmCoG, dq: np.ndarray) -> np.ndarray:
        """q_ddot_null of eq. 51 over (q0, arm); the passive pitch gets none [rad/s^2].

        The null-space term ascends V (the paper writes -K_np dV/dq with V as a cost).
        """
        return self._null(cog, as_vector("dq", dq, 1 + self.n_arm)).copy()

    def _task_rhs(self, cog: ArmCoG, x_ddot: np.ndarray) -> np.ndarray:
        """b = x_ddot - J_dot q_dot (eq. 46), or x_ddot without the drift term (eq. 49)."""
        task_rhs(x_ddot, cog.dJdq, self.gains.drift, self._b)
        return self._b

    def solve(self, cog: ArmCoG, x_ddot: np.ndarray, qr: np.ndarray, vr: np.ndarray) -> np.ndarray:
        """q_ddot_ref over (q0, arm) for the task acceleration ``x_ddot`` [m/s^2] (eq. 46 / 49)
        at the reduced state (qr, vr); a new array."""
        qn = self._null(cog, vr[1:])
        out = np.empty(1 + self.n_arm)
        det = wpi_solve(cog.J, self.w_inv, self._task_rhs(cog, x_ddot), qn,
                        self.gains.project_null, out)  # fmt: skip
        check_solvable(det)
        return out

    def step(self, cog: ArmCoG, qr, vr, cmd: np.ndarray) -> np.ndarray:
        """One tick: joint accelerations over (q0, arm) [rad/s^2] (a new array), one compiled
        call: eq. 50 with the workspace DOB, eq. 51, eq. 46-47 and the DOB's anti-windup.

        Args:
            cog: the arm CoG terms of this tick; qr, vr: reduced state (theta_w, q0, arm);
            cmd: the CoG command (x, z [m], dx, dz [m/s], ddx, ddz [m/s^2]), a float array.
        """
        qdd = np.empty(1 + self.n_arm)
        self.V, det = wpi_tick(self._gains, cmd, cog.pos, cog.vel, cog.J, cog.dJdq, vr[1:],
                               self.w_inv, self.knv, self.wdob.state, self._work, self._qn,
                               qdd)  # fmt: skip
        check_solvable(det)
        return qdd

    def log(self) -> dict[str, float]:
        """Manipulability and the workspace reference of the last tick."""
        return {
            "V": self.V,
            "xdd_ref": float(self.x_ddot_ref[0]),
            "zdd_ref": float(self.x_ddot_ref[1]),
        }
