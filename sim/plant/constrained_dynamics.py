"""The reference formulation: the full model and the rolling constraint force.

The full model keeps each wheel's angle relative to the body as its own coordinate, and every
wheel's holonomic rolling constraint ``x - R (q0 + phi_k) = 0``, ``A v = 0``, is enforced by
Gauss's principle on top of ABA:

    a_free = ABA(q, v, tau, f_ext),   a = a_free + M^-1 A^T lambda,
    lambda = -(A M^-1 A^T)^-1 A a_free,

with ``M^-1`` from Pinocchio's ABA-based ``computeMinverse``. x and the wheel angles are
integrated independently, so the rolling residual ``x - R theta_w`` checks the constraint force.
Its coordinates are the full model's chart itself.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .dynamics import PlantDynamics, rolling_jacobian
from .sagittal_assembly import UpperToSymmetric
from .sagittal_model import PlanarRobot


class ConstrainedDynamics(PlantDynamics):
    """The full model with the rolling constraint force (Gauss's principle).

    Args:
        robot: the plant's robot (payload included).
        arm_damping: viscous friction on the arm joints [N m s/rad].
        wheel_damping: viscous friction of the wheel motor, on the body-wheel rate
            [N m s/rad], shared equally by the wheels.

    Attributes:
        A: the rolling constraint's Jacobian (:func:`.dynamics.rolling_jacobian`).
    """

    def __init__(self, robot: PlanarRobot, arm_damping: float = 0.0, wheel_damping: float = 0.0):
        super().__init__(robot)
        self._integrate_on(self.full_model, self.full_data)
        nv = self.full_model.nv
        self.ix, self.ip = robot.idx_x, robot.idx_pitch
        self.arm_idx = np.asarray(robot.idx_arm, dtype=np.int64)
        # tau = tau0 + D v: the motor torque split over the wheels, the friction on their rates
        k = len(robot.idx_wheels)
        self.w_idx = np.asarray(robot.idx_wheels, dtype=np.int64)
        self.w_gain = np.full(k, 1.0 / k)
        D = np.zeros((nv, nv))
        for iw in robot.idx_wheels:
            D[iw, iw] = -wheel_damping / k
        for ia in robot.idx_arm:
            D[ia, ia] = -arm_damping
        self.D = D
        self.A = rolling_jacobian(robot)
        self._sym = UpperToSymmetric(nv)
        self._q = np.zeros(self.full_model.nq)
        self._wheel0 = int(robot.idx_wheels[0])

    def from_full(self, full: np.ndarray, out: np.ndarray) -> None:
        out[:] = full

    def to_full(self, z: np.ndarray) -> np.ndarray:
        return z.copy()

    def theta_w(self, y: np.ndarray) -> float:
        return float(y[self.ip] + y[self._wheel0])

    def acceleration(self, y: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float) -> np.ndarray:
        m, d = self.model, self.data
        q = self.robot.chart_to_q(y, self._q)
        if self.forces and self._fill_fext(q, t, tau):
            a = pin.aba(m, d, q, v, tau, self._fext).copy()  # fext in the joint frames
            Minv = pin.computeMinverse(m, d, q)
        else:
            # computeMinverse(model, data) reuses the factorisation of a WORLD-convention ABA
            a = pin.aba(m, d, q, v, tau, pin.Convention.WORLD).copy()
            Minv = pin.computeMinverse(m, d)
        Minv = self._sym(Minv)
        MiAt = Minv @ self.A.T
        G = self.A @ MiAt
        rhs = -(self.A @ a)
        if G.shape == (2, 2):  # closed form (the usual two wheels)
            det = G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
            lam = (
                np.array([G[1, 1] * rhs[0] - G[0, 1] * rhs[1], G[0, 0] * rhs[1] - G[1, 0] * rhs[0]])
                / det
            )
        else:
            lam = np.linalg.solve(G, rhs)
        return a + MiAt @ lam
