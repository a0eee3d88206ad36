"""The payload estimator on a 3D robot (:class:`~twmm_wbc.spatial_model.Robot`).

:class:`SpatialPayloadRLS` is :class:`~twmm_wbc.estimation.PayloadRLS` (the same least
squares, gate, change detection, bounds and rate limit) with the 3D chart as its source of
the measurement: the model's torques are the 3D inverse dynamics RNEA(q, S nu, S a) of the
payload-free model over the rates nu = (v, dpsi, dq0, dq_arm) (the chart's S is constant, so
its arm rows are the arm rows of S^T M S a + S^T h, :meth:`Robot.dynamics`), and the
regressor is :func:`~twmm_wbc.estimation.payload_regressor` on the 3D model, whose vertical
Jacobian row sees every arm joint's axis, not only those about +y. The measured torque is
the mean of the arm torques applied over the update's window, the torque that the window's
mean acceleration (the rate change over ``period`` ticks) answers. It is registered as
``"payload-rls"`` for the spatial robot kind, so the name means the same on every robot.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .errors import RobotDescriptionError
from .estimation import PayloadRLS, _regressor
from .interfaces import EstimatorInput
from .jit import kernel
from .registry import register_estimator

__all__ = ["SpatialPayloadRLS"]


@kernel
def _window(total, tau, tick, period, mean):  # pragma: no cover - compiled
    """Add ``tau`` to the window's ``total``; at its ``period``-th tick, write the mean into
    ``mean``, empty ``total`` and return True."""
    for i in range(tau.shape[0]):
        total[i] += tau[i]
    if tick < period:
        return False
    for i in range(tau.shape[0]):
        mean[i] = total[i] / period
        total[i] = 0.0
    return True


@register_estimator("payload-rls", robots=("spatial",))
class SpatialPayloadRLS(PayloadRLS):
    """Payload mass and offset along the last link of a 3D robot's arm (see
    :class:`~twmm_wbc.estimation.PayloadRLS`); :meth:`update` takes the chart ``c`` and the
    rates ``nu`` [m, rad; m/s, rad/s] in place of the planar reduced state."""

    def bind(self, robot) -> None:
        """Estimate the payload of the 3D ``robot`` (changed in place, see
        :meth:`PayloadRLS.bind`)."""
        super().bind(robot)
        #: nu[0] is the base's speed v [m/s] already (the planar first rate is theta_w)
        self._base_lever = 1.0
        n = robot.n_arm
        #: the arm torques applied since the last update, summed, and their mean: the motion
        #: the mean acceleration measures is that of the mean torque (the torque of one tick
        #: against the mean acceleration taught the Z1 a payload 17 % too heavy)
        self._tau_sum = np.zeros(n)
        self._mean = EstimatorInput(np.zeros(n), np.zeros(n), n)

    def reset(self, terms, meas) -> None:
        """Back to the prior (see :meth:`PayloadRLS.reset`), the torque sum emptied."""
        super().reset(terms, meas)
        self._tau_sum[:] = 0.0

    def update(self, qr: np.ndarray, vr: np.ndarray, signals: EstimatorInput) -> bool:
        """Add the last tick's arm torques to the window's sum; every ``period`` ticks, one
        update on their mean (see :meth:`PayloadRLS.update`)."""
        self._tick += 1
        if not _window(self._tau_sum, signals.tau_arm, self._tick, self.config.period,
                       self._mean.tau_arm):  # fmt: skip
            return False
        self._tick = 0
        return self._update(qr, vr, self._mean)

    def _link_axis(self, model: pin.Model, frame: pin.Frame) -> np.ndarray:
        """The last link's direction in the ee ``frame``: from its joint to the frame, or,
        for a frame on its joint (the Z1's ``ee`` is joint 6's frame), from the joint before.

        Raises:
            RobotDescriptionError: both are zero (no link to point along).
        """
        if np.linalg.norm(frame.placement.translation) >= 1e-9:
            return super()._link_axis(model, frame)
        joint = model.jointPlacements[frame.parentJoint]
        t = joint.rotation.T @ np.asarray(joint.translation, dtype=float)  # in the joint's frame
        if np.linalg.norm(t) < 1e-9:
            raise RobotDescriptionError(
                "estimator: the 'ee' frame and its joint sit on the joint before; no link axis"
            )
        return frame.placement.rotation.T @ (t / np.linalg.norm(t))

    def _payload_regressor(self) -> np.ndarray:
        """Phi with the payload's inertial torques in its mass column: m J^T a_ee on top of
        the gravity's m g J_z, a_ee the ee frame's classical acceleration (world-aligned) at
        the mean acceleration of the window (the arm's oscillations after a 2 kg grasp taught
        the Panda a payload 15 % too heavy without it)."""
        m, d, f = self._model0, self._data0, self._robot.ee_frame
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        pin.forwardKinematics(m, d, self._q, self._v, self._a)
        acc = pin.getFrameClassicalAcceleration(m, d, f, lwa).linear
        J = pin.computeFrameJacobian(m, d, self._q, f, lwa)
        phi = self._phi
        _regressor(J, d.oMf[f].rotation, self.axis, self._idx, self._base.gravity, phi)
        phi[:, 0] += acc @ J[:3, self._idx]
        return phi

    def _arm_indices(self) -> np.ndarray:
        """The arm joints' indices in Pinocchio's velocity vector (the chart's)."""
        return np.asarray(self._base.chart.iv_arm, dtype=np.int64)

    def _measured_rates(self, meas) -> np.ndarray:
        """The rates nu = (v, dpsi, dq0, dq_arm) of a :class:`State`."""
        return meas.rates()

    def _model_torques(self, qr: np.ndarray, vr: np.ndarray) -> np.ndarray:
        """RNEA(q, S nu, S a) [N, N m] of the payload-free model at the chart ``qr`` and
        rates ``vr`` with the mean acceleration of nu since the last update."""
        ch = self._base.chart
        ch.q(qr, self._q)
        ch.v(vr, self._v)
        ch.v(self._ar, self._a)
        return pin.rnea(self._model0, self._data0, self._q, self._v, self._a)
