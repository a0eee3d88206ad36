"""Plain NumPy formulas the compiled kernels are checked against (test oracles only).

The package computes each quantity once, in its kernel; these are the textbook forms.
"""

from __future__ import annotations

import math

import numpy as np


def weighted_pinv(J: np.ndarray, w_inv: np.ndarray) -> np.ndarray:
    """J+ = W^-1 J^T (J W^-1 J^T)^-1 (eq. 47) of a 2 x n Jacobian, W^-1 = diag(w_inv)."""
    Winv = np.diag(w_inv)
    return Winv @ J.T @ np.linalg.inv(J @ Winv @ J.T)


def manipulability(J: np.ndarray) -> float:
    """V = sqrt(det(J J^T)) (eq. 54) [m/rad]."""
    return math.sqrt(max(np.linalg.det(J @ J.T), 0.0))


def manipulability_gradient(J: np.ndarray, H: np.ndarray) -> np.ndarray:
    """dV/dq from the CoG Hessian ``H[j, k] = d J[:, j] / d q_k`` (shape (n, n, 2)):
    dV/dq_k = V/2 tr(A^-1 dA/dq_k) with A = J J^T, i.e. V sum_j (A^-1 J)[:, j] . H[j, k]."""
    A = J @ J.T
    V = math.sqrt(np.linalg.det(A))
    return V * np.einsum("aj,jka->k", np.linalg.solve(A, J), H)


class CoGTaskOracle:
    """The paper's CoG task (x, z) tick by tick: the workspace PD (eq. 50) with the workspace
    DOB (eq. 45 on the CoG, unit nominal mass, the exact ZOH low-pass of the backward
    difference), the null-space manipulability ascent (eq. 51, 54), the weighted pseudo-inverse
    solution of eq. 46-47 and the DOB told the CoG acceleration the solution commands.

    Args:
        knv: null-space damping per arm joint [1/s]; kp [1/s^2], kv [1/s], w11, knp, cutoff
            [rad/s]: the task's gains (Table 4); dt: sample time [s].
    """

    def __init__(self, knv=(80.0, 20.0, 20.0), kp=225.0, kv=30.0, w11=1000.0, knp=2000.0,
                 cutoff=5.0, dt=1e-3):  # fmt: skip
        self.knv = np.asarray(knv, dtype=float)
        self.kp, self.kv, self.knp = kp, kv, knp
        self.w_inv = np.concatenate(([1.0 / w11], np.ones(self.knv.shape[0])))
        self.alpha = math.exp(-cutoff * dt)
        self.gain = (1.0 - self.alpha) / dt
        self.reset(np.zeros(2))

    def reset(self, vel: np.ndarray) -> None:
        """Start the DOB at the CoG velocity ``vel`` with no estimate."""
        self.d_hat, self.tau_prev = np.zeros(2), np.zeros(2)
        self.v_last, self.started = np.array(vel, dtype=float), False

    def step(self, cog, dq: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        """Joint accelerations over (q0, arm) [rad/s^2] for the CoG terms ``cog`` (pos, vel,
        J, dJdq, H), the rates ``dq`` over (q0, arm) and ``cmd`` = (x, z, dx, dz, ddx, ddz)."""
        x_ref = cmd[4:6] + self.kp * (cmd[0:2] - cog.pos) + self.kv * (cmd[2:4] - cog.vel)
        if self.started:
            self.d_hat = (self.alpha * self.d_hat + (1.0 - self.alpha) * self.tau_prev
                          - self.gain * (cog.vel - self.v_last))  # fmt: skip
        self.v_last, self.started = cog.vel.copy(), True
        J = cog.J
        qn = self.knp * manipulability_gradient(J, cog.H)
        qn[1:] -= self.knv * dq[1:]
        qn[0] = 0.0
        b = x_ref + self.d_hat - cog.dJdq
        qdd = weighted_pinv(J, self.w_inv) @ (b - J @ qn) + qn
        self.tau_prev = J @ qdd + cog.dJdq
        return qdd
