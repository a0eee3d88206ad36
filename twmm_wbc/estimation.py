"""Online estimation of the payload the arm carries (issue 14).

The paper's DOBs (eq. 5-6, 45) reject fast disturbances but learn nothing: with a payload the
controller does not know, the CoG task holds its *belief* of the arm CoG and the real one ends
up tens of millimetres away. :class:`PayloadRLS` learns the slow part.

Model. A point mass m at a distance d along the last link from the end-effector frame ``ee``
adds to the arm's gravity torques (Pinocchio's sign: tau = M a + h, h containing g(q))

    g_payload(q) = m g J_z(q) + (m d) g (J_omega(q) x u(q))_z  =  Phi(q) theta,

with J_z the vertical row of the ``ee`` frame's linear Jacobian (world-aligned), J_omega its
angular rows, u the last link's direction in the world and theta = (m, m d) [kg, kg m]. At rest
the joint DOB's estimate plus the feed-forward, d_hat + tau_ff (eq. 45), is the arm torque
applied, which balances the true gravity torques; less the controller's nominal ones
(``g_base``, the model without the payload) it is the measurement y = Phi(q) theta.

Observability (the planar robot: every arm joint about +y). Gravity on joint i is
m g (x_i - x_p): only the horizontal world position x_p of the payload is seen. Joints at
different x give two independent rows at any single posture, so m and m x_p are observable
without any motion; an offset across the last link (ee frame x) changes x_p exactly as one
along it only rotated by the link's angle, so the two offset components separate only as the
last link's absolute angle varies. The estimator therefore estimates the offset along the
last link, with m; an offset out of the arm's plane (ee frame y) is not observable at all.

Estimator. Exponentially weighted least squares in information form (a recursive least
squares with forgetting factor lambda): Lambda <- lambda Lambda + Phi^T Phi / s^2,
b <- lambda b + Phi^T y / s^2, theta = Lambda^-1 b, every ``period`` ticks, only when the arm
is quasi-static (joint and pitch rates, the last tick's accelerations small), so the dynamic
torques do not enter the static model. The covariance is P = Lambda^-1 [kg^2, kg^2 m^2]. A
prediction error above ``jump_torque`` for ``jump_count`` updates in a row (a grasp or a
release) resets Lambda to the prior, so it re-converges without a manual reset. An estimate
that is not finite or out of bounds (m outside [0, max_mass_factor * arm mass] beyond a small
tolerance, |d| beyond ``max_offset``) is never applied: the estimator keeps its last good one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .chart import _pin_state
from .errors import RobotDescriptionError, TwmmInputError
from .interfaces import Estimator, EstimatorInput
from .registry import register_estimator
from .validation import positive_fields

__all__ = ["PayloadRLS", "PayloadRLSConfig", "payload_regressor"]


@dataclass(frozen=True)
class PayloadRLSConfig:
    """Settings of :class:`PayloadRLS`.

    Attributes:
        period: ticks between two updates (the payload is slow: 10 ms is plenty).
        forgetting: lambda per update [-]; the memory is about period dt / (1 - lambda) [s].
        max_mass_factor: upper bound of the mass, times the arm's own mass [-].
        max_offset [m]: bound of |d|, the offset along the last link.
        max_rate [rad/s]: quasi-static gate on the arm joint rates and the pitch rate.
        max_joint_accel [rad/s^2]: gate on the measured pitch and arm accelerations (mean over
            the ``period`` ticks since the last update).
        max_base_accel [m/s^2]: gate on the measured base acceleration (likewise).
        prior_std_mass [kg], prior_std_moment [kg m]: prior (and reset) standard deviations.
        torque_std [N m]: the measurement's noise (the dynamics the gate lets through).
        jump_torque [N m], jump_count: change detection: the prediction error above it for
            that many updates in a row resets the covariance to the prior.
        converged_std [kg]: the mass's standard deviation below which, after
            ``min_updates`` updates since the last reset, the estimate counts as converged.
        min_mass [kg]: below it the offset is not estimated (d = 0; m d is not informative).
        mass_tolerance [kg]: a mass in [-tolerance, 0) is applied as 0; below, rejected.
    """

    period: int = 10
    forgetting: float = 0.96
    max_mass_factor: float = 3.0
    max_offset: float = 0.15
    max_rate: float = 1.5
    max_joint_accel: float = 8.0
    max_base_accel: float = 1.0
    prior_std_mass: float = 2.0
    prior_std_moment: float = 0.05
    torque_std: float = 0.02
    jump_torque: float = 0.2
    jump_count: int = 3
    converged_std: float = 0.01
    min_updates: int = 10
    min_mass: float = 0.05
    mass_tolerance: float = 0.02

    def __post_init__(self) -> None:
        if not isinstance(self.period, int) or self.period < 1:
            raise TwmmInputError(f"estimator.period: an integer >= 1, got {self.period!r}")
        if not isinstance(self.jump_count, int) or self.jump_count < 1:
            raise TwmmInputError(f"estimator.jump_count: an integer >= 1, got {self.jump_count!r}")
        if not 0.0 < self.forgetting <= 1.0:
            raise TwmmInputError(f"estimator.forgetting: in (0, 1], got {self.forgetting!r}")
        positive_fields(self, "max_mass_factor", "max_offset", "max_rate", "max_joint_accel",
                        "max_base_accel", "prior_std_mass", "prior_std_moment", "torque_std",
                        "jump_torque", "converged_std", "min_mass")  # fmt: skip


def payload_regressor(model: pin.Model, data: pin.Data, q: np.ndarray, ee: int,
                      axis: np.ndarray, idx_arm: np.ndarray, gravity: float,
                      out: np.ndarray) -> np.ndarray:  # fmt: skip
    """Phi(q): the arm's gravity torques [N m] per unit of (m, m d) of a point payload at the
    frame ``ee`` moved by d along ``axis`` (a unit vector in the ee frame).

    Args:
        model, data: a Pinocchio model and data (the data's kinematics are overwritten).
        q: Pinocchio configuration; ee: frame id; idx_arm: the arm's velocity indices.
        gravity: g [m/s^2]; out: the n_arm x 2 result.
    """
    J = pin.computeFrameJacobian(model, data, q, ee, pin.LOCAL_WORLD_ALIGNED)
    u = data.oMf[ee].rotation @ axis
    Jz, wx, wy = J[2, idx_arm], J[3, idx_arm], J[4, idx_arm]
    out[:, 0] = gravity * Jz
    out[:, 1] = gravity * (wx * u[1] - wy * u[0])
    return out


@register_estimator("payload-rls")
class PayloadRLS(Estimator):
    """Payload mass and offset along the last link by recursive least squares with forgetting
    on the static arm torques (see the module docstring).

    Args:
        dt: control period [s] (for the log only); config: settings.

    Attributes:
        mass [kg], offset [m]: the estimate applied to the model (the last good one).
        P: covariance of theta = (m, m d), 2 x 2 [kg^2, kg^2 m^2, kg^2 m].
        converged: whether the estimate has settled since the last reset.
        resets: change detections since :meth:`reset`; rejected: estimates not applied.
    """

    def __init__(self, config: PayloadRLSConfig | None = None, dt: float = 1e-3):
        self.config = config or PayloadRLSConfig()
        self.dt = dt
        c = self.config
        self._lam0 = np.diag([1.0 / c.prior_std_mass**2, 1.0 / c.prior_std_moment**2])
        self._robot = None
        self.mass = 0.0
        self.offset = 0.0
        self.theta = np.zeros(2)
        self.P = np.linalg.inv(self._lam0)
        self.converged = False
        self.resets = 0
        self.rejected = 0
        self.updates = 0
        self.residual = 0.0
        self._tick = 0

    @classmethod
    def from_config(cls, robot, config) -> PayloadRLS:
        """Default settings at the controller's period."""
        return cls(config.payload_rls, config.dt)

    # ------------------------------------------------------------------ setup
    def bind(self, robot) -> None:
        """Estimate the payload of ``robot`` (changed in place) against its model as it is now
        (a copy of which is the payload-free base)."""
        if robot.ee_frame is None:
            raise RobotDescriptionError("estimator: the robot has no 'ee' frame to carry a load")
        self._robot = robot
        self._base = robot.copy()
        m = self._base.model
        self._model0, self._data0 = m, m.createData()
        frame = m.frames[robot.ee_frame]
        t = np.asarray(frame.placement.translation, dtype=float)
        if np.linalg.norm(t) < 1e-9:
            raise RobotDescriptionError("estimator: the 'ee' frame sits on its joint; no link axis")
        t_hat = t / np.linalg.norm(t)
        #: the last link's direction in the ee frame (the offset's axis)
        self.axis = frame.placement.rotation.T @ t_hat
        self._q = np.zeros(m.nq)
        self._v = np.zeros(m.nv)
        self._phi = np.zeros((robot.n_arm, 2))
        self._v_prev = np.zeros(robot.n)
        self._y = np.zeros(robot.n_arm)
        self._max_mass = self.config.max_mass_factor * self._base.arm_mass

    def reset(self, terms, meas) -> None:
        """Back to the prior (no payload), written into the model."""
        if self._robot is None:
            raise TwmmInputError("estimator: bind(robot) before reset")
        self._lam = self._lam0.copy()
        self._b = np.zeros(2)
        self.theta[:] = 0.0
        self.P = np.linalg.inv(self._lam)
        self.mass, self.offset = 0.0, 0.0
        self.converged = False
        self.resets = self.rejected = self.updates = 0
        self._since_reset = 0
        self._jumps = 0
        self.residual = 0.0
        self._tick = 0
        self._v_prev[:] = meas.reduced(self._robot.R)[1]
        self._robot.set_payload(0.0)

    # ------------------------------------------------------------------ per tick
    def update(self, qr: np.ndarray, vr: np.ndarray, signals: EstimatorInput) -> bool:
        """Every ``period`` ticks, when the arm is quasi-static: one least-squares update;
        True when a new estimate was written into the model."""
        self._tick += 1
        if self._tick < self.config.period:
            return False
        self._tick = 0
        return self._update(qr, vr, signals)

    def _quasi_static(self, vr: np.ndarray, R: float) -> bool:
        """Whether the arm and the base are nearly at rest (measured): the rates now, and the
        mean accelerations since the last update (the rate change over ``period`` ticks),
        so that a wind-up of the references (torques clipped) does not close the gate."""
        c = self.config
        prev = self._v_prev
        inv_T = 1.0 / (c.period * self.dt)
        rate = max(abs(float(vr[1])), float(np.max(np.abs(vr[2:]))))
        accel = float(np.max(np.abs(vr[1:] - prev[1:]))) * inv_T
        base = abs(R * (vr[0] - prev[0])) * inv_T
        prev[:] = vr
        return rate <= c.max_rate and accel <= c.max_joint_accel and base <= c.max_base_accel

    def _update(self, qr, vr, signals: EstimatorInput) -> bool:
        c, r, base = self.config, self._robot, self._base
        if not self._quasi_static(vr, r.R):
            return False  # (a non-finite rate fails the comparisons as well)
        m0, d0, q = self._model0, self._data0, self._q
        ch = base.chart
        _pin_state(ch.S, qr, vr, ch.lin, ch.rot, q, self._v)
        g = pin.computeGeneralizedGravity(m0, d0, q)
        y = self._y
        np.subtract(signals.d_hat + signals.tau_ff, g[base.idx_arm], out=y)
        phi = payload_regressor(m0, d0, q, r.ee_frame, self.axis, base.idx_arm, base.gravity,
                                self._phi)  # fmt: skip
        if not (np.isfinite(y).all() and np.isfinite(phi).all()):
            self.rejected += 1
            return False  # never learn from a non-finite sample
        err = y - phi @ self.theta
        self.residual = float(np.max(np.abs(err)))
        if self.residual > c.jump_torque:
            self._jumps += 1
            if self._jumps >= c.jump_count:  # a grasp or a release: forget the past
                self._lam = self._lam0.copy()
                self._b = self._lam0 @ self.theta
                self.resets += 1
                self._since_reset = 0
                self._jumps = 0
                self.converged = False
        else:
            self._jumps = 0
        w = 1.0 / c.torque_std**2
        lam = c.forgetting
        self._lam = lam * self._lam + w * (phi.T @ phi)
        self._b = lam * self._b + w * (phi.T @ y)
        # keep the prior's weight: the forgetting must not erase the regularisation
        self._lam += (1.0 - lam) * self._lam0
        self.updates += 1
        self._since_reset += 1
        L = self._lam
        det = L[0, 0] * L[1, 1] - L[0, 1] * L[1, 0]
        if not (math.isfinite(det) and det > 0.0):
            self.rejected += 1
            return False
        P = np.array([[L[1, 1], -L[0, 1]], [-L[1, 0], L[0, 0]]]) / det
        theta = P @ self._b
        mass = float(theta[0])
        if not (math.isfinite(mass) and math.isfinite(float(theta[1]))):
            self.rejected += 1
            return False
        if mass < -c.mass_tolerance or mass > self._max_mass:
            self.rejected += 1
            return False
        mass = max(mass, 0.0)
        offset = float(theta[1]) / mass if mass >= c.min_mass else 0.0
        if abs(offset) > c.max_offset:
            self.rejected += 1
            return False
        self.theta[:] = theta
        self.P = P
        self.converged = (
            self._since_reset >= c.min_updates
            and math.sqrt(P[0, 0]) < c.converged_std
            and self.residual <= c.jump_torque
        )
        if abs(mass - self.mass) < 1e-6 and abs(offset - self.offset) < 1e-6:
            return False
        self.mass, self.offset = mass, offset
        r.set_payload(mass, offset * self.axis)
        return True

    # ------------------------------------------------------------------ diagnostics
    def log(self) -> dict[str, float]:
        """payload_mass [kg], payload_offset [m] (along the last link), payload_var_mass
        [kg^2], payload_var_moment [kg^2 m^2] (the covariance diagonal), payload_converged
        (1/0), payload_residual [N m] (largest prediction error of the last update),
        payload_resets (change detections), payload_rejected (estimates not applied)."""
        return {
            "payload_mass": self.mass,
            "payload_offset": self.offset,
            "payload_var_mass": float(self.P[0, 0]),
            "payload_var_moment": float(self.P[1, 1]),
            "payload_converged": 1.0 if self.converged else 0.0,
            "payload_residual": self.residual,
            "payload_resets": float(self.resets),
            "payload_rejected": float(self.rejected),
        }
