# Long file: the one payload estimator, its compiled gate, window and update beside its class.
"""The payload estimator, ``"payload-rls"``: the payload the arm carries, learnt online (issue 14).

The paper's DOBs (eq. 5-6, 45) reject fast disturbances but learn nothing: with a payload the
controller does not know, the CoG task holds its *belief* of the arm CoG and the real one ends
up tens of millimetres away. :class:`SpatialPayloadRLS` learns the slow part, on every robot
(the paper robot's controller: on its 3D model).

Model. A point mass m at a distance d along the last link from the end-effector frame ``ee``
adds to the arm's gravity torques (Pinocchio's sign: tau = M a + h, h containing g(q))

    g_payload(q) = m g J_z(q) + (m d) g (J_omega(q) x u(q))_z  =  Phi(q) theta,

with J_z the vertical row of the ``ee`` frame's linear Jacobian (world-aligned), J_omega its
angular rows, u the last link's direction in the world and theta = (m, m d) [kg, kg m]. The
measurement is the arm torque the controller applied less what its payload-free model says
that motion takes: y = tau_arm - [RNEA(q, S nu, S a)]_arm = Phi(q) theta (+ the payload's
inertial torques), over the chart's rates nu = (v, dpsi, dq0, dq_arm) with a the mean
measured acceleration since the last update. Subtracting the model's dynamics, not only its
gravity, keeps the base's and the pitch's accelerations (which load the arm joints through the
coupling inertias) out of the estimate.

The measurement (:attr:`~twmm_wbc.control.payload_config.PayloadRLSConfig.measurement`):
``"window"`` (a 3D robot's) takes the mean of the arm torques applied over the update's window,
the torque that the window's mean acceleration answers, and the payload's inertial torques
m J^T a_ee at that acceleration in the regressor's mass column; ``"tick"`` (the paper robot's,
driven through its sagittal view) takes the last tick's torque against the gravity regressor
alone, the paper robot's estimator as its runs are pinned (``tests/test_sagittal_parity.py``).

Observability (the paper robot: every arm joint about +y). Gravity on joint i is
m g (x_i - x_p): only the horizontal world position x_p of the payload is seen. Joints at
different x give two independent rows at any single posture, so m and m x_p are observable
without any motion; an offset across the last link (ee frame x) changes x_p exactly as one
along it only rotated by the link's angle, so the two offset components separate only as the
last link's absolute angle varies. The estimator therefore estimates the offset along the
last link, with m; one out of the arm's plane (ee frame y) is not observable at all.

Estimator. Exponentially weighted least squares in information form (a recursive least
squares with forgetting factor lambda): Lambda <- lambda Lambda + Phi^T Phi / s^2,
b <- lambda b + Phi^T y / s^2, theta = Lambda^-1 b, every ``period`` ticks, only when the arm
is quasi-static (joint and pitch rates, the mean accelerations small), so the dynamic
torques do not enter the static model. The covariance is P = Lambda^-1 [kg^2, kg^2 m^2]. A
prediction error above ``jump_torque`` for ``jump_count`` updates in a row (a grasp or a
release) resets Lambda to the prior, so it re-converges without a manual reset. An estimate
that is not finite or out of bounds (m outside [0, max_mass_factor * arm mass] beyond a small
tolerance, |d| beyond ``max_offset``) is never applied: the estimator keeps its last good one.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..compiled.jit import kernel
from ..errors import TwmmInputError
from .interfaces import Estimator, EstimatorInput
from .payload_config import MEASUREMENTS, PayloadRLSConfig
from .payload_regressor import (
    _regressor,
    ee_frame,
    payload_axis,
    payload_regressor,
    spatial_link_axis,
)
from .registry import register_estimator

__all__ = [
    "PayloadRLSConfig",
    "SpatialPayloadRLS",
    "payload_axis",
    "payload_regressor",
    "spatial_link_axis",
]


@kernel
def _gate(vr, v_prev, ar, inv_T, R, max_rate, max_accel, max_base):  # pragma: no cover - compiled
    """The quasi-static gate (see :meth:`SpatialPayloadRLS._quasi_static`). Writes the mean
    acceleration since the last update into ``ar`` and ``vr`` into ``v_prev``. False when a
    rate is not finite. ``R``: the base's acceleration per unit of the first rate's [m]."""
    finite = True
    rate = 0.0
    accel = 0.0
    for i in range(vr.shape[0]):
        ar[i] = (vr[i] - v_prev[i]) * inv_T
        v_prev[i] = vr[i]
        finite = finite and math.isfinite(ar[i]) and math.isfinite(vr[i])
        if i >= 1:
            rate = max(rate, abs(vr[i]))
            accel = max(accel, abs(ar[i]))
    return finite and rate <= max_rate and accel <= max_accel and abs(R * ar[0]) <= max_base


@kernel
def _residual(tau, g, idx, phi, theta, y):  # pragma: no cover - compiled
    """y = tau - g[idx] (the measurement) and max |y - Phi theta| [N m]; NaN when y or Phi is
    not finite."""
    res = 0.0
    for i in range(y.shape[0]):
        y[i] = tau[i] - g[idx[i]]
        if not (math.isfinite(y[i]) and math.isfinite(phi[i, 0]) and math.isfinite(phi[i, 1])):
            return math.nan
        e = abs(y[i] - phi[i, 0] * theta[0] - phi[i, 1] * theta[1])
        if e > res:
            res = e
    return res


@kernel
def _accumulate(phi, y, lam, b, lam0, w, f, theta, P):  # pragma: no cover - compiled
    """One weighted least-squares update with forgetting ``f``, in place:
    lam <- f lam + w Phi^T Phi + (1 - f) lam0 (the prior's weight kept), b <- f b + w Phi^T y;
    then, when det(lam) > 0, P = lam^-1 and theta = P b. Returns det(lam)."""
    for r in range(2):
        sb = 0.0
        for i in range(y.shape[0]):
            sb += phi[i, r] * y[i]
        b[r] = f * b[r] + w * sb
        for c in range(2):
            s = 0.0
            for i in range(y.shape[0]):
                s += phi[i, r] * phi[i, c]
            lam[r, c] = f * lam[r, c] + w * s + (1.0 - f) * lam0[r, c]
    det = lam[0, 0] * lam[1, 1] - lam[0, 1] * lam[1, 0]
    if math.isfinite(det) and det > 0.0:
        P[0, 0] = lam[1, 1] / det
        P[0, 1] = -lam[0, 1] / det
        P[1, 0] = -lam[1, 0] / det
        P[1, 1] = lam[0, 0] / det
        theta[0] = P[0, 0] * b[0] + P[0, 1] * b[1]
        theta[1] = P[1, 0] * b[0] + P[1, 1] * b[1]
    return det


@kernel
def _window(total, tau, tick, period, mean):  # pragma: no cover - compiled
    """Add ``tau`` to the window's ``total``; at its ``period``-th tick, write the mean into
    ``mean``, empty ``total`` and return True."""
    for i in range(tau.shape[0]):
        total[i] += tau[i]
    return _flush(total, tick, period, mean)


@kernel
def _flush(total, tick, period, mean):  # pragma: no cover - compiled
    """At the window's ``period``-th tick, write the mean of ``total`` into ``mean``, empty
    ``total`` and return True (else False)."""
    if tick < period:
        return False
    for i in range(total.shape[0]):
        mean[i] = total[i] / period
        total[i] = 0.0
    return True


@register_estimator("payload-rls", robots=("spatial",))
class SpatialPayloadRLS(Estimator):
    """Payload mass and offset along the last link by recursive least squares with forgetting
    on the static arm torques (see the module docstring); :meth:`update` takes the chart ``c``
    and the rates ``nu`` [m, rad; m/s, rad/s].

    Args:
        config: settings (its ``measurement`` None: ``"window"``); dt: control period [s].

    Attributes:
        mass [kg], offset [m]: the estimate applied to the model (the last good one, its mass
            rate-limited, see :class:`PayloadRLSConfig`).
        estimate [kg]: the least-squares mass, before the rate limit.
        P: covariance of theta = (m, m d), 2 x 2 [kg^2, kg^2 m^2, kg^2 m].
        converged: whether the estimate has settled since the last reset.
        resets: change detections since :meth:`reset`; rejected: estimates not applied.
    """

    def __init__(self, config: PayloadRLSConfig | None = None, dt: float = 1e-3):
        self.config = config or PayloadRLSConfig()
        self.dt = dt
        c = self.config
        #: the measurement: the window's mean torque with the inertial torques, or the tick's
        self.measurement = c.measurement or MEASUREMENTS[0]
        self._windowed = self.measurement == "window"
        self._lam0 = np.diag([1.0 / c.prior_std_mass**2, 1.0 / c.prior_std_moment**2])
        self._robot = None
        self.mass = 0.0
        self.offset = 0.0
        self.estimate = 0.0
        self.theta = np.zeros(2)
        self._P0 = np.diag([c.prior_std_mass**2, c.prior_std_moment**2])  # lam0^-1
        self.P = self._P0.copy()
        self.converged = False
        self.resets = 0
        self.rejected = 0
        self.updates = 0
        self.residual = 0.0
        self._tick = 0

    @classmethod
    def from_config(cls, robot, config) -> SpatialPayloadRLS:
        """The controller's ``payload_rls`` settings at its period."""
        return cls(config.payload_rls, config.dt)

    # ------------------------------------------------------------------ setup
    def bind(self, robot) -> None:
        """Estimate the payload of the 3D ``robot`` (a :class:`~twmm_wbc.robot.robot.Robot`,
        changed in place) against its model as it is now (a copy of which is the payload-free
        base)."""
        frame = ee_frame(robot.model, robot)  # (checked before anything is built)
        self._robot = robot
        self._base = robot.copy()
        m = self._base.model
        self._model0, self._data0 = m, m.createData()
        #: the last link's direction in the ee frame (the offset's axis)
        self.axis = spatial_link_axis(m, frame)
        self._q = np.zeros(m.nq)
        self._v = np.zeros(m.nv)
        n = robot.n_arm
        self._phi = np.zeros((n, 2))
        self._v_prev = np.zeros(robot.n)
        self._y = np.zeros(n)
        #: the arm joints' indices in Pinocchio's velocity vector (the chart's)
        self._idx = np.asarray(self._base.chart.iv_arm, dtype=np.int64)
        self._theta_new = np.zeros(2)
        self._ar = np.zeros(robot.n)  # the mean acceleration of nu since the last update
        self._a = np.zeros(m.nv)
        self._P_new = np.zeros((2, 2))
        self._max_mass = self.config.max_mass_factor * self._base.arm_mass
        #: the arm torques applied since the last update, summed, and their mean ("window"):
        #: the motion the mean acceleration measures is that of the mean torque (the torque of
        #: one tick against the mean acceleration taught the Z1 a payload 17 % too heavy)
        self._tau_sum = np.zeros(n)
        self._mean = EstimatorInput(np.zeros(n), np.zeros(n), n)

    def reset(self, terms, meas) -> None:
        """Back to the prior (no payload), written into the model; the torque sum emptied."""
        if self._robot is None:
            raise TwmmInputError("estimator: bind(robot) before reset")
        self._lam = self._lam0.copy()
        self._b = np.zeros(2)
        self.theta[:] = 0.0
        self.P[:] = self._P0
        self.mass, self.offset, self.estimate = 0.0, 0.0, 0.0
        self._ramp = 0.0  # the rate-limited mass; the model gets it in steps of apply_mass
        self.converged = False
        self.resets = self.rejected = self.updates = 0
        self._since_reset = 0
        self._jumps = 0
        self.residual = 0.0
        self._tick = 0
        self._v_prev[:] = meas.rates()
        self._ar[:] = 0.0
        self._tau_sum[:] = 0.0
        self._robot.set_payload(0.0)

    # ------------------------------------------------------------------ per tick
    def update(self, qr: np.ndarray, vr: np.ndarray, signals: EstimatorInput) -> bool:
        """Every ``period`` ticks, when the arm is quasi-static: one least-squares update on
        the window's mean arm torque (``"window"``: each tick's is added to the window's sum)
        or the last tick's; True when a new estimate was written into the model.

        Args:
            qr: the chart c [m, rad]; vr: the rates nu [m/s, rad/s]; signals: the last
                tick's applied torques.
        """
        self._tick += 1
        if self._windowed:
            if not _window(self._tau_sum, signals.tau_arm, self._tick, self.config.period,
                           self._mean.tau_arm):  # fmt: skip
                return False
            signals = self._mean
        elif self._tick < self.config.period:
            return False
        self._tick = 0
        return self._update(qr, vr, signals)

    def _model_torques(self, qr: np.ndarray, vr: np.ndarray) -> np.ndarray:
        """RNEA(q, S nu, S a) [N, N m] of the payload-free model at the chart ``qr`` and
        rates ``vr`` with the mean acceleration of nu since the last update; leaves
        Pinocchio's configuration in ``self._q``."""
        ch = self._base.chart
        ch.q(qr, self._q)
        ch.v(vr, self._v)
        ch.v(self._ar, self._a)
        return pin.rnea(self._model0, self._data0, self._q, self._v, self._a)

    def _payload_regressor(self) -> np.ndarray:
        """Phi at the configuration :meth:`_model_torques` left: the gravity's (m g J_z,
        g (J_omega x u)_z), with ``"window"`` the payload's inertial torques m J^T a_ee in its
        mass column, a_ee the ee frame's classical acceleration (world-aligned) at the mean
        acceleration of the window (the arm's oscillations after a 2 kg grasp taught the
        Panda a payload 15 % too heavy without it)."""
        m, d, f = self._model0, self._data0, self._robot.ee_frame
        if not self._windowed:
            return payload_regressor(m, d, self._q, f, self.axis, self._idx, self._base.gravity,
                                     self._phi)  # fmt: skip
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        pin.forwardKinematics(m, d, self._q, self._v, self._a)
        acc = pin.getFrameClassicalAcceleration(m, d, f, lwa).linear
        J = pin.computeFrameJacobian(m, d, self._q, f, lwa)
        phi = self._phi
        _regressor(J, d.oMf[f].rotation, self.axis, self._idx, self._base.gravity, phi)
        phi[:, 0] += acc @ J[:3, self._idx]
        return phi

    def _quasi_static(self, vr: np.ndarray) -> bool:
        """Whether the arm and the base are nearly at rest (measured): the rates now, and the
        mean accelerations since the last update (the rate change over ``period`` ticks),
        so that a wind-up of the references (torques clipped) does not close the gate."""
        c = self.config
        inv_T = 1.0 / (c.period * self.dt)
        return _gate(vr, self._v_prev, self._ar, inv_T, 1.0, c.max_rate, c.max_joint_accel,
                     c.max_base_accel)  # fmt: skip

    def _update(self, qr, vr, signals: EstimatorInput) -> bool:
        c, r = self.config, self._robot
        if not self._quasi_static(vr):
            return False  # (a non-finite rate fails the comparisons as well)
        g = self._model_torques(qr, vr)
        phi = self._payload_regressor()
        y = self._y
        residual = _residual(signals.tau_arm, g, self._idx, phi, self.theta, y)
        if not math.isfinite(residual):
            self.rejected += 1
            return False  # never learn from a non-finite sample
        self.residual = residual
        if residual > c.jump_torque:
            self._jumps += 1
            if self._jumps >= c.jump_count:  # a grasp or a release: forget the past
                self._lam[:] = self._lam0
                self._b[:] = self._lam0 @ self.theta
                self.resets += 1
                self._since_reset = 0
                self._jumps = 0
                self.converged = False
        else:
            self._jumps = 0
        theta, P = self._theta_new, self._P_new
        det = _accumulate(phi, y, self._lam, self._b, self._lam0, 1.0 / c.torque_std**2,
                          c.forgetting, theta, P)  # fmt: skip
        self.updates += 1
        self._since_reset += 1
        if not (math.isfinite(det) and det > 0.0):
            self.rejected += 1
            return False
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
        self.P[:] = P
        self.estimate = mass
        step = c.max_mass_rate * c.period * self.dt
        self._ramp = applied = min(max(mass, self._ramp - step), self._ramp + step)
        self.converged = (
            self._since_reset >= c.min_updates
            and math.sqrt(P[0, 0]) < c.converged_std
            and self.residual <= c.jump_torque
            and abs(applied - mass) <= c.apply_mass
        )
        if self.updates < c.apply_after or (
            abs(applied - self.mass) <= c.apply_mass and abs(offset - self.offset) <= c.apply_offset
        ):
            return False
        self.mass, self.offset = applied, offset
        r.set_payload(applied, offset * self.axis)
        return True

    # ------------------------------------------------------------------ diagnostics
    #: :meth:`log`'s entries, in its order
    log_names = ("payload_mass", "payload_estimate", "payload_offset", "payload_var_mass",
                 "payload_var_moment", "payload_converged", "payload_residual",
                 "payload_resets", "payload_rejected")  # fmt: skip

    def log(self) -> dict[str, float]:
        """payload_mass [kg] (applied), payload_estimate [kg] (the least-squares mass),
        payload_offset [m] (along the last link), payload_var_mass
        [kg^2], payload_var_moment [kg^2 m^2] (the covariance diagonal), payload_converged
        (1/0), payload_residual [N m] (largest prediction error of the last update),
        payload_resets (change detections), payload_rejected (estimates not applied)."""
        values = [0.0] * 9
        self.log_into(values)
        return dict(zip(self.log_names, values, strict=True))

    def log_into(self, out: np.ndarray | list[float], start: int = 0) -> None:
        """:meth:`log`'s values into ``out[start:start + 9]``, in :attr:`log_names`' order."""
        P = self.P  # (its item: the float of the element, without a NumPy scalar)
        out[start : start + 9] = (self.mass, self.estimate, self.offset, P.item(0, 0),
                                  P.item(1, 1), 1.0 if self.converged else 0.0,
                                  self.residual, float(self.resets),
                                  float(self.rejected))  # fmt: skip


def __getattr__(name: str) -> object:
    """``PayloadRLS``, this module's name in 0.2 (``twmm_wbc.estimation``), for one release:
    :class:`twmm_wbc.deprecated.PayloadRLS`, which warns when it is built."""
    if name == "PayloadRLS":
        from ..deprecated import PayloadRLS

        return PayloadRLS
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
