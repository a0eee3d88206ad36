"""The exact dynamics of the robot in 3D: rolling without slip, no sideways skid.

On the full Pinocchio model (wheels as joints, :mod:`twmm_wbc.robot.robot`) the admissible
velocities are ``v_pin = S nu`` with a constant S (:mod:`twmm_wbc.robot.chart`), so the
constrained motion is ``S^T M S dnu = S^T (tau - h)`` (Lagrange-d'Alembert; the constraint
forces do no work on S nu). The wheels' spin inertia and its gyroscopic coupling with the yaw
are in M and h of the full model. One evaluation: CRBA, RNEA (``nonLinearEffects``, or ``rnea``
with the external forces), and one compiled kernel that reduces and solves by Cholesky.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from twmm_wbc.compiled.jit import kernel
from twmm_wbc.robot.chart import pin_configuration
from twmm_wbc.robot.reduction import _apply_nonzeros, _congruence, _project
from twmm_wbc.robot.robot import Robot

from .wrenches import ExternalWrench, joint_forces


@kernel
def pin_state(T, s_idx, s_val, c, nu, lin, rot, y, q, v):
    """Pinocchio's q of the chart c and v = S nu (S by its nonzeros s_idx, s_val)."""
    pin_configuration(T, c, lin, rot, y, q)
    _apply_nonzeros(s_idx, s_val, nu, v)


@kernel
def solve_reduced(M, h, s_idx, s_val, tau, Mr, hr, out):
    """out = (S^T M S)^-1 (tau - S^T h), by Cholesky in place in Mr (M's upper triangle)."""
    _congruence(M, s_idx, s_val, True, Mr)
    _project(h, s_idx, s_val, hr)
    n = out.shape[0]
    for j in range(n):  # Mr = L L^T, L in the lower triangle
        d = Mr[j, j]
        for k in range(j):
            d -= Mr[j, k] * Mr[j, k]
        d = math.sqrt(d)
        Mr[j, j] = d
        for i in range(j + 1, n):
            s = Mr[i, j]
            for k in range(j):
                s -= Mr[i, k] * Mr[j, k]
            Mr[i, j] = s / d
    for i in range(n):
        s = tau[i] - hr[i]
        for k in range(i):
            s -= Mr[i, k] * out[k]
        out[i] = s / Mr[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= Mr[k, i] * out[k]
        out[i] = s / Mr[i, i]


class SpatialDynamics:
    """``dnu = f(c, nu, tau, t)`` of a :class:`~twmm_wbc.robot.robot.Robot`.

    Args:
        robot: the model (read at every call: a payload set on it in place is seen).
        arm_damping: viscous friction on the arm joints [N m s/rad].
        wheel_damping: viscous friction of each wheel motor on its body-wheel rate [N m s/rad].

    Attributes:
        D: the damping in nu, ``tau_nu = tau0 + D nu`` (D = -S^T B S).
        B: the damping per Pinocchio velocity (diagonal, [N m s/rad]).
        forces: external wrenches (:class:`~.wrenches.ExternalWrench`).
        q, v: Pinocchio's q and v of the last evaluation.
    """

    def __init__(self, robot: Robot, arm_damping: float = 0.0,
                 wheel_damping: float = 0.0):  # fmt: skip
        self.robot = robot
        ch = robot.chart
        self.model, self.data = robot.model, robot.data
        self.B = np.zeros(robot.model.nv)
        self.B[ch.iv_arm] = arm_damping
        self.B[ch.iv_wheels] = wheel_damping
        self.D = -(ch.S.T * self.B) @ ch.S
        self.forces: list[ExternalWrench] = []
        self.q = np.zeros(robot.model.nq)
        self.v = np.zeros(robot.model.nv)
        self._zero = np.zeros(robot.model.nv)
        self._y = np.zeros(robot.model.nv)
        self._Mr = np.zeros((robot.n, robot.n))
        self._hr = np.zeros(robot.n)
        self._out = np.zeros(robot.n)
        self._args = (ch.T, ch.lin, ch.rot, ch.s_idx, ch.s_val)
        self._free = self._free_closure()

    def free_acceleration(self, c: np.ndarray, nu: np.ndarray, tau: np.ndarray,
                          t: float) -> np.ndarray:  # fmt: skip
        """dnu [m/s^2, rad/s^2] with no external force; a buffer the next call overwrites."""
        return self._free(c, nu, tau, t)

    def _free_closure(self):
        """:meth:`free_acceleration` as a closure over its buffers (the plant's hot path: one
        kernel, CRBA, RNEA, one kernel, and no attribute look-up)."""
        T, lin, rot, s_idx, s_val = self._args
        m, d, q, v, y = self.model, self.data, self.q, self.v, self._y
        Mr, hr, out = self._Mr, self._hr, self._out
        crba, nle = pin.crba, pin.nonLinearEffects

        def free(c: np.ndarray, nu: np.ndarray, tau: np.ndarray, t: float) -> np.ndarray:
            pin_state(T, s_idx, s_val, c, nu, lin, rot, y, q, v)
            solve_reduced(crba(m, d, q), nle(m, d, q, v), s_idx, s_val, tau, Mr, hr, out)
            return out

        return free

    def acceleration(self, c: np.ndarray, nu: np.ndarray, tau: np.ndarray,
                     t: float) -> np.ndarray:  # fmt: skip
        """dnu with the external wrenches active at time ``t`` [s]."""
        fext = self.fext(c, t)
        if fext is None:
            return self.free_acceleration(c, nu, tau, t)
        T, lin, rot, s_idx, s_val = self._args
        m, d, q, v = self.model, self.data, self.q, self.v
        pin_state(T, s_idx, s_val, c, nu, lin, rot, self._y, q, v)
        M = pin.crba(m, d, q)
        h = pin.rnea(m, d, q, v, self._zero, fext)  # h - sum J^T f
        solve_reduced(M, h, s_idx, s_val, tau, self._Mr, self._hr, self._out)
        return self._out

    def fext(self, c: np.ndarray, t: float) -> list | None:
        """Pinocchio's per-joint external forces at the chart ``c`` and time ``t`` (None when
        no wrench acts)."""
        active = [f for f in self.forces if f.active(t)]
        if not active:
            return None
        self.robot.chart.q(c, self.q)
        return joint_forces(self.model, self.data, self.q, active)
