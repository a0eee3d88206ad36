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

from .model import ArmCoG
from .observers import DisturbanceObserver
from .validation import positive, positive_fields, positive_vector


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


def weighted_pinv(J: np.ndarray, w_inv: np.ndarray) -> np.ndarray:
    """W-weighted pseudo-inverse of a 2 x n Jacobian, eq. 47, with a closed-form 2x2 inverse.

    Args:
        J: 2 x n; w_inv: the diagonal of W^-1 (n).
    """
    JW = J * w_inv  # J W^-1
    A = JW @ J.T
    a, b, d = A[0, 0], A[0, 1], A[1, 1]
    det = a * d - b * b
    if not det > 1e-18:
        raise np.linalg.LinAlgError(f"weighted_pinv: J W^-1 J^T is singular (det = {det:.3g})")
    # (J W^-1 J^T)^-1 = [[d, -b], [-b, a]] / det
    return JW.T @ np.array([[d / det, -b / det], [-b / det, a / det]])


def manipulability(J: np.ndarray) -> float:
    """V = sqrt(det(J J^T)) (eq. 54) [m/rad]."""
    a, b, d = J[0] @ J[0], J[0] @ J[1], J[1] @ J[1]
    return math.sqrt(max(a * d - b * b, 0.0))


def manipulability_gradient(J: np.ndarray, H: np.ndarray) -> np.ndarray:
    """dV/dq from the CoG Hessian: dV/dq_k = V/2 tr(A^-1 dA/dq_k), A = J J^T.

    With dA/dq_k = D_k J^T + J D_k^T (D_k = dJ/dq_k) the trace is 2 tr(A^-1 J D_k^T), so
    dV/dq_k = V sum_j (A^-1 J)[:, j] . H[j, k].

    Args:
        J: 2 x n; H: (n, n, 2) with H[j, k] = d J[:, j] / d q_k.
    """
    return _manipulability_and_gradient(J, H)[1]


def _manipulability_and_gradient(J: np.ndarray, H: np.ndarray) -> tuple[float, np.ndarray]:
    A = J @ J.T
    a, b, d = A[0, 0], A[0, 1], A[1, 1]
    det = a * d - b * b
    if det <= 0.0:
        return 0.0, np.zeros(J.shape[1])
    V = math.sqrt(det)
    B = np.array([[d, -b], [-b, a]]) @ J  # det * A^-1 J
    return V, np.einsum("aj,jka->k", B, H) * (V / det)


class CoGTask:
    """The pseudo-inverse CoG controller with null-space manipulability.

    Args:
        n_arm: number of arm joints; gains: parameters; dt: sample time [s].
    """

    name = "wpi"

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
        self.x_ddot_ref = np.zeros(2)

    def reset(self, cog: ArmCoG) -> None:
        """Start the workspace DOB at the CoG velocity."""
        self.wdob.reset(cog.vel)

    def workspace_reference(self, cog: ArmCoG, x_cmd, dx_cmd, ddx_cmd) -> np.ndarray:
        """x_ddot_ref of eq. 50 plus the workspace DOB's estimate [m/s^2]."""
        g = self.gains
        ref = ddx_cmd + g.kp * (x_cmd - cog.pos) + g.kv * (dx_cmd - cog.vel)  # eq. 50
        self.x_ddot_ref = ref
        return self.wdob.command(ref, cog.vel)

    def null_reference(self, cog: ArmCoG, dq: np.ndarray) -> np.ndarray:
        """q_ddot_null of eq. 51 over (q0, arm); the passive pitch gets none [rad/s^2]."""
        self.V, grad = _manipulability_and_gradient(cog.J, cog.H)
        out = np.zeros(1 + self.n_arm)
        # ascend V (the paper writes -K_np dV/dq with V as a cost; here V is maximised)
        out[1:] = self.gains.knp * grad[1:] - self.knv * dq[1:]
        return out

    def accelerations(self, cog: ArmCoG, x_ddot: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """q_ddot_ref over (q0, arm) for the task acceleration ``x_ddot`` (eq. 46 / 49)."""
        Jp = weighted_pinv(cog.J, self.w_inv)
        b = x_ddot - cog.dJdq if self.gains.drift else x_ddot
        qn = self.null_reference(cog, dq)
        if self.gains.project_null:
            return Jp @ (b - cog.J @ qn) + qn
        return Jp @ b + qn

    def step(self, cog: ArmCoG, qr, vr, x_cmd, dx_cmd, ddx_cmd) -> np.ndarray:
        """One tick: joint accelerations over (q0, arm) [rad/s^2].

        Args:
            cog: the arm CoG terms of this tick; qr, vr: reduced state (theta_w, q0, arm);
            x_cmd [m], dx_cmd [m/s], ddx_cmd [m/s^2]: the CoG command (x, z).
        """
        x_ddot = self.workspace_reference(cog, x_cmd, dx_cmd, ddx_cmd)
        qdd = self.accelerations(cog, x_ddot, vr[1:])
        # Anti-windup: the workspace DOB (unit nominal mass) is told the CoG acceleration the
        # solution commands, J qdd + Jdot qdot. It equals x_ddot for the pseudo-inverse; under a
        # QP's active limits it is what the arm can do, so the DOB does not integrate the rest.
        achieved = cog.J @ qdd
        if self.gains.drift:
            achieved += cog.dJdq
        self.wdob.applied(achieved)
        return qdd

    def log(self) -> dict[str, float]:
        """Manipulability and the workspace reference of the last tick."""
        return {
            "V": self.V,
            "xdd_ref": float(self.x_ddot_ref[0]),
            "zdd_ref": float(self.x_ddot_ref[1]),
        }
