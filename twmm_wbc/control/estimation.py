"""The payload estimator on a 3D robot (:class:`~twmm_wbc.robot.robot.Robot`).

:class:`SpatialPayloadRLS` is :class:`~twmm_wbc.control.planar_estimation.PayloadRLS` (the same
least squares, gate, change detection, bounds and rate limit) with the 3D chart as its source of
the measurement: the model's torques are the 3D inverse dynamics RNEA(q, S nu, S a) of the
payload-free model over the rates nu = (v, dpsi, dq0, dq_arm) (the chart's S is constant, so
its arm rows are the arm rows of S^T M S a + S^T h, :meth:`Robot.dynamics`), and the
regressor is :func:`~twmm_wbc.control.planar_estimation.payload_regressor` on the 3D model, whose
vertical Jacobian row sees every arm joint's axis, not only those about +y. The measured torque is
the mean of the arm torques applied over the update's window, the torque that the window's
mean acceleration (the rate change over ``period`` ticks) answers. It is registered as
``"payload-rls"`` for the spatial robot kind, so the name means the same on every robot.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..compiled.jit import kernel
from ..errors import RobotDescriptionError
from .inertial_estimation import InertialRLS
from .interfaces import EstimatorInput
from .planar_estimation import PayloadRLS, _regressor, ee_frame, frame_axis
from .registry import register_estimator

__all__ = [
    "SpatialInertialRLS",
    "SpatialPayloadRLS",
    "joint_axis",
    "spatial_link_axis",
    "spatial_moments",
]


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


def spatial_link_axis(model: pin.Model, frame: pin.Frame) -> np.ndarray:
    """The last link's direction in the ee ``frame``: from its joint to the frame, or, for a
    frame on its joint (the Z1's ``ee`` is joint 6's frame), from the joint before.

    Raises:
        RobotDescriptionError: both are zero (no link to point along).
    """
    if np.linalg.norm(frame.placement.translation) >= 1e-9:
        return frame_axis(frame)
    joint = model.jointPlacements[frame.parentJoint]
    t = joint.rotation.T @ np.asarray(joint.translation, dtype=float)  # in the joint's frame
    if np.linalg.norm(t) < 1e-9:
        raise RobotDescriptionError(
            "estimator: the 'ee' frame and its joint sit on the joint before; no link axis"
        )
    return frame.placement.rotation.T @ (t / np.linalg.norm(t))


@kernel
def _window_state(tau_w, tau_arm, c, nu, tick, period, total, mean):  # pragma: no cover
    """Add the pitch row's torque -``tau_w``, ``tau_arm``, the chart ``c`` and the rates ``nu``
    to the window's ``total`` (in that order); at its ``period``-th tick, write their mean
    into ``mean``, empty ``total`` and return True."""
    total[0] -= tau_w
    k = 1
    for x in (tau_arm, c, nu):
        for i in range(x.shape[0]):
            total[k] += x[i]
            k += 1
    return _flush(total, tick, period, mean)


@register_estimator("payload-rls", robots=("spatial",))
class SpatialPayloadRLS(PayloadRLS):
    """Payload mass and offset along the last link of a 3D robot's arm (see
    :class:`~twmm_wbc.control.planar_estimation.PayloadRLS`); :meth:`update` takes the chart ``c``
    and the rates ``nu`` [m, rad; m/s, rad/s] in place of the planar reduced state."""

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
        """The last link's direction in the ee ``frame`` (:func:`spatial_link_axis`)."""
        return spatial_link_axis(model, frame)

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


def joint_axis(model: pin.Model, joint: int) -> np.ndarray:
    """A revolute joint's axis in its own frame (unit vector), from its motion subspace.

    Raises:
        RobotDescriptionError: the joint is not a single revolute one.
    """
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    J = pin.getJointJacobian(model, data, joint, pin.LOCAL)
    col = J[:, model.joints[joint].idx_v]
    if model.joints[joint].nv != 1 or np.linalg.norm(col[:3]) > 1e-9:
        raise RobotDescriptionError(
            f"estimator: arm joint {model.names[joint]!r} is not a revolute joint"
        )
    return col[3:] / np.linalg.norm(col[3:])


def spatial_moments(model: pin.Model, arm_ids) -> tuple[list, list[str]]:
    """The first-moment parameters of a spatial arm: per link, the two directions across
    its joint's axis (the component along it no torque of its own joint sees, and joint
    k's axis is fixed in link k-1, so that component is link k-1's: docs/inertial-estimation.md),
    as (link index, unit vector in its joint frame), and their log names (``link<k>_ds<a>``,
    a the joint frame's axis, or u, v for an axis along none of them)."""
    out, names = [], []
    for k, j in enumerate(arm_ids):
        z = joint_axis(model, j)
        i = int(np.argmax(np.abs(z)))
        if abs(z[i]) > 1.0 - 1e-9:  # along a frame axis: the other two
            dirs = [(np.eye(3)[a], "xyz"[a]) for a in range(3) if a != i]
        else:
            u = np.cross(z, np.eye(3)[int(np.argmin(np.abs(z)))])
            u /= np.linalg.norm(u)
            dirs = [(u, "u"), (np.cross(z, u), "v")]
        for e, a in dirs:
            out.append((k, e))
            names.append(f"link{k + 1}_ds{a}")
    return out, names


@register_estimator("inertial-rls", robots=("spatial",))
class SpatialInertialRLS(InertialRLS):
    """The link masses, first moments, payload and body moment of a 3D robot
    (:class:`~twmm_wbc.control.inertial_estimation.InertialRLS`, the same least squares, gates,
    bounds, rates and writing), with the 3D chart as the measurement's source and, per link, the two
    first moments across its joint's axis (:func:`spatial_moments`); :meth:`update` takes the
    chart ``c`` and the rates ``nu`` [m, rad; m/s, rad/s]. The torques are the window's means
    (as :class:`SpatialPayloadRLS`'s), and the model's torques are taken at the window's mean
    chart and rates, the state that mean torque held: at the window's end state, the Z1's
    exp1 sine (joint 2 at 0.13 rad/s) read 0.03 N m of gravity change on joint 2 and the
    pitch as a model error, and the nominal robot learnt 30 g on links 2 and 3."""

    #: nu = (v, dpsi, dq0, dq_arm): the pitch rate is nu[2]
    _pitch_rate = 2
    #: the pitch acceleration's error weighted out (the Z1 study's noisy pitch:
    #: docs/inertial-estimation.md)
    _weigh_pitch_accel = True

    def bind(self, robot) -> None:
        """Estimate the errors of the 3D ``robot`` (changed in place, see
        :meth:`InertialRLS.bind`)."""
        super().bind(robot)
        n = robot.n_arm
        #: the window's sums of the applied torques (pitch row, arm), the chart and the
        #: rates, and their means (views of the means: the torques, chart and rates)
        self._sum = np.zeros(1 + n + robot.nc + robot.n)
        self._means = np.zeros_like(self._sum)
        self._tau_mean = self._means[: 1 + n]
        self._c_mean = self._means[1 + n : 1 + n + robot.nc]
        self._nu_mean = self._means[1 + n + robot.nc :]
        self._mean = EstimatorInput(np.zeros(n), np.zeros(n), n)

    def _clear(self) -> None:
        super()._clear()
        if hasattr(self, "_sum"):
            self._sum[:] = 0.0

    def _payload_axis(self, robot) -> np.ndarray:
        """The last link's direction in the ``ee`` frame (:func:`spatial_link_axis`)."""
        return spatial_link_axis(robot.model, ee_frame(robot.model, robot))

    def _moment_parameters(self, base) -> tuple[list, list[str], np.ndarray, np.ndarray]:
        """Two first moments per link across its joint's axis (:func:`spatial_moments`);
        each one's scale is the link's modelled augmented first moment |m_k c_k + M_beyond
        l_k| [kg m], and its rate's length the larger of |c_k| and |l_k| [m]."""
        m, ids = base.model, base.arm_ids
        moments, names = spatial_moments(m, ids)
        masses = np.array([m.inertias[j].mass for j in ids])
        beyond = np.concatenate((np.cumsum(masses[::-1])[::-1][1:], [0.0]))
        ee = m.frames[base.ee_frame]
        scale, reach = [], []
        for k, j in enumerate(ids):
            nxt = (m.jointPlacements[ids[k + 1]].translation if k + 1 < len(ids)
                   else ee.placement.translation)  # fmt: skip
            lever = m.inertias[j].lever
            scale.append(np.linalg.norm(masses[k] * lever + beyond[k] * nxt))
            reach.append(max(np.linalg.norm(lever), np.linalg.norm(nxt)))
        ks = [k for k, _ in moments]
        return moments, names, np.array(scale)[ks], np.array(reach)[ks]

    def _torque_rows(self, base) -> np.ndarray:
        """Pinocchio's velocity indices of the pitch and the arm joints (the chart's)."""
        ch = base.chart
        return np.concatenate(([ch.iv_pitch], ch.iv_arm)).astype(np.int64)

    def _rates(self, meas) -> np.ndarray:
        """The rates nu = (v, dpsi, dq0, dq_arm) of a :class:`SpatialState`."""
        return meas.rates()

    def _gate_lever(self) -> float:
        """nu[0] is the base's speed v [m/s] already."""
        return 1.0

    def _configure(self, qr: np.ndarray, vr: np.ndarray) -> None:
        """Pinocchio's q, S nu and S a at the window's mean chart and rates (``qr`` and
        ``vr``, the window's last, serve the gate) and its mean acceleration."""
        ch = self._base.chart
        ch.q(self._c_mean, self._q)
        ch.v(self._nu_mean, self._v)
        ch.v(self._ar, self._a)

    def _model_written(self) -> None:
        """Both models (the free-flyer twin too) take the inertias; the masses follow."""
        self._robot.inertias_changed()

    def update(self, qr: np.ndarray, vr: np.ndarray, signals: EstimatorInput) -> bool:
        """Add the last tick's torques (the pitch row's -tau_w, the arm's) to the window's
        sum; every ``period`` ticks, one update on their mean (:meth:`InertialRLS.update`)."""
        self._tick += 1
        if not _window_state(signals.tau_w, signals.tau_arm, qr, vr, self._tick,
                             self.config.period, self._sum, self._means):  # fmt: skip
            return False
        self._tick = 0
        mean = self._mean
        mean.tau_w = -float(self._tau_mean[0])
        mean.tau_arm[:] = self._tau_mean[1:]
        return self._update(qr, vr, mean)
