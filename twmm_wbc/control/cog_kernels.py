"""The CoG task's closed-form kernels (eq. 46-54) and its gains (Table 4).

The arm CoG task (:mod:`twmm_wbc.control.cog_task`, arm tasks ``"cog"`` and ``"cog-qp"``) works
on m rows of the arm CoG's Jacobian J over (q0, arm). Its joint-space acceleration reference
(eq. 46, 49):

    q_ddot_ref = J+ (x_ddot_ref - J_dot q_dot) + (I - J+ J) q_ddot_null

with the weighted pseudo-inverse J+ = W^-1 J^T (J W^-1 J^T)^-1 (eq. 47), W = diag(w11, 1..1)
(eq. 48; w11 large keeps the passive pitch out), the workspace PD of eq. 50 with
Kp = omega^2, Kv = 2 omega (errata to eq. 52-53), and the null-space term of eq. 51,
q_ddot_null = -K_np dV/dq - K_nv q_dot with the manipulability V = sqrt(det(J J^T)) (eq. 54)
and its analytic gradient. A workspace DOB (eq. 45 on the CoG, unit nominal mass) adds the
low-frequency CoG acceleration error to the reference.

The workspace command, the right-hand side and the achieved acceleration are generic in m; the
pseudo-inverse :func:`wpi_solve` is the closed-form m = 2 one (the x and z rows of an arm whose
joints all turn about the pitch axis, the paper's) and the manipulability gradient that of a
planar chain (the 3-row solve is :func:`~twmm_wbc.control.cog_task.wpi_solve3`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..compiled.jit import kernel
from ..validation import one_of, positive_fields, positive_vector
from .observers import D_HAT, dob_update

#: Null-space terms: the planar manipulability gradient (2 rows only) or a joint posture.
NULL_TERMS = ("auto", "manipulability", "posture")
#: Task rows: "auto" (3 if the arm can move its CoG sideways, else x and z), "xz", "xyz".
ROW_CHOICES = ("auto", "xz", "xyz", "xy")


@dataclass(frozen=True)
class CoGGains:
    """Parameters of the CoG task, on every robot (Table 4 where the paper gives them).

    Attributes:
        kp [1/s^2], kv [1/s]: workspace PD (eq. 50).
        w11: weight of the passive pitch in W (eq. 48).
        knp [rad^2/(m^2 s^2)]: null-space manipulability gain (eq. 51; not in Table 4; 2 rows
            only).
        knv: null-space velocity damping per arm joint [1/s] (Table 4: 80, 20, 20; resized
            to the arm).
        k_posture [1/s^2]: the posture term's stiffness (``null="posture"``).
        cutoff_workspace [rad/s]: workspace DOB (Table 4: 5).
        project_null: apply (I - J+ J) to the null-space term (eq. 46); the paper's eq. 49
            leaves it to the DOBs.
        drift: subtract J_dot q_dot (eq. 46); eq. 49 leaves it to the DOBs.
        null: "manipulability", "posture", or "auto" (manipulability with 2 rows, else
            posture).
        rows: "xz", "xyz", "xy" or "auto" (:mod:`twmm_wbc.control.cog_task`).
    """

    kp: float = 225.0
    kv: float = 30.0
    w11: float = 1000.0
    knp: float = 2000.0
    knv: tuple[float, ...] = (80.0, 20.0, 20.0)
    k_posture: float = 25.0
    cutoff_workspace: float = 5.0
    project_null: bool = True
    drift: bool = True
    null: str = "auto"
    rows: str = "auto"

    def __post_init__(self) -> None:
        positive_fields(self, "kp", "kv", "w11", "knp", "k_posture", "cutoff_workspace")
        positive_vector("knv", self.knv)
        one_of("null", self.null, NULL_TERMS)
        one_of("rows", self.rows, ROW_CHOICES)


@kernel
def planar_manipulability_gradient(J, grad):
    """V (eq. 54) and dV/dq into ``grad`` for the planar chain, whose CoG Hessian is
    H[j, k] = E J[:, max(j, k)] (see :attr:`twmm_wbc.robot.cog.ArmCoG.H`), in O(n).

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


@kernel(inline=True)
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


@kernel(inline=True)
def workspace_command(gains, cmd, pos, vel, S, work):
    """x_ddot_ref of eq. 50 into ``work[REF]``, and ``work[XDD] = x_ddot_ref + d_hat`` with the
    workspace DOB (state ``S``, unit nominal mass) updated with the CoG velocity.

    ``cmd``: the CoG command, the positions [m], rates [m/s] and accelerations [m/s^2] of the
    task's m rows in that order (m = 2: x, z, dx, dz, ddx, ddz)."""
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


@kernel(inline=True)
def achieved_task(J, qdd, dJdq, drift, out):
    """The CoG acceleration a solution commands, J qdd (+ J_dot q_dot) [m/s^2]."""
    for i in range(J.shape[0]):
        acc = dJdq[i] if drift else 0.0
        for k in range(J.shape[1]):
            acc += J[i, k] * qdd[k]
        out[i] = acc
