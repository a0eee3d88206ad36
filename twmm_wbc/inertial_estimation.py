"""Online estimation of the arm's and the body's inertial errors (issue 25), planar robot.

:class:`InertialRLS` extends what :class:`~twmm_wbc.estimation.PayloadRLS` learns (a point
payload at the end effector) to the model errors that move the arm CoG and the body's gravity
moment: a mass correction per arm link but the last (at the link's modelled CoM), the payload
(mass and offset along the last link: it also stands for the last link's own errors), and the
body's first moment (mass x CoM offset, in the body frame). docs/inertial-estimation.md derives
which combinations the joint torques, the wheel torque and the pitch can tell apart.

Model. Every parameter enters the gravity torques linearly. A mass dm at a point p of link k
adds dm g J_p,z(q) to the generalized gravity (Pinocchio's sign, tau = M a + h); a first
moment ds (a vector in the frame of joint j) adds g (J_omega,j x R_j ds)_z. The measurement
is the torque the controller applied less what its nominal model says the motion takes, on the
reduced pitch row (-tau_w, the wheel motor's reaction on the body) and the arm rows
(tau_arm): y = tau - S^T RNEA(q, v, a) = Phi(q) theta, with a the mean measured acceleration
since the last update (as :class:`PayloadRLS`).

Estimator. Exponentially weighted least squares in information form with a prior, every
``period`` ticks while the robot is quasi-static (:class:`PayloadRLS`'s gate); the covariance
P = Lambda^-1 is logged (its diagonal). An estimate that is not finite or out of bounds is
never applied; the applied values follow the estimate rate-limited, and the model changes only
when one moved more than its resolution (``apply_*``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .chart import _apply, _pin_state
from .errors import TwmmInputError
from .estimation import PayloadRLSConfig, _gate, payload_axis
from .interfaces import Estimator, EstimatorInput
from .registry import register_estimator
from .validation import positive_fields

__all__ = ["InertialRLS", "InertialRLSConfig", "inertial_regressor"]


@dataclass(frozen=True)
class InertialRLSConfig(PayloadRLSConfig):
    """Settings of :class:`InertialRLS`: those of :class:`PayloadRLSConfig` (gate, forgetting,
    the payload's prior, bounds and rate) and, for the link masses and the body:

    Attributes:
        prior_std_link [kg]: prior standard deviation of each link mass correction.
        max_link_factor [-]: bound of |dm_k| as a fraction of the link's modelled mass.
        max_link_rate [kg/s]: the applied link masses follow the estimate at most this fast.
        apply_link [kg]: resolution of a link mass change written into the model.
        prior_std_body [kg m]: prior standard deviation of each body first-moment component.
        max_body_moment [kg m]: bound of each body first-moment correction.
        max_body_rate [kg m/s]: the applied body moment follows the estimate at most this fast.
        apply_body [kg m]: resolution of a body moment change written into the model.
        pitch_torque_std [N m]: the pitch row's noise (the body's dynamics the gate lets by).
    """

    prior_std_link: float = 0.2
    max_link_factor: float = 0.5
    max_link_rate: float = 1.0
    apply_link: float = 0.002
    prior_std_body: float = 0.05
    max_body_moment: float = 0.2
    max_body_rate: float = 0.1
    apply_body: float = 0.003
    pitch_torque_std: float = 0.2

    def __post_init__(self) -> None:
        super().__post_init__()
        positive_fields(self, "prior_std_link", "max_link_factor", "max_link_rate",
                        "apply_link", "prior_std_body", "max_body_moment", "max_body_rate",
                        "apply_body", "pitch_torque_std")  # fmt: skip


def inertial_regressor(
    robot, q: np.ndarray, axis: np.ndarray, out: np.ndarray, rows: np.ndarray | None = None
) -> np.ndarray:
    """Phi(q): the reduced gravity torques on the pitch and the arm joints [N m] per unit of
    each parameter (dm_1..dm_{n-1} [kg], m [kg], m d [kg m], ds_x, ds_z [kg m]).

    Args:
        robot: the nominal :class:`~twmm_wbc.model.Robot` (its data's kinematics are
            overwritten); q: its Pinocchio configuration.
        axis: the payload offset's direction in the ``ee`` frame (unit vector).
        out: the (1 + n_arm) x (n_arm + 3) result; rows pitch, q1..qn.
        rows: the velocity indices of those rows (None: from ``robot``).

    Returns:
        ``out``.
    """
    m, d, g = robot.model, robot.data, robot.gravity
    if rows is None:
        rows = np.concatenate(([robot.idx_pitch], robot.idx_arm))
    pin.computeJointJacobians(m, d, q)
    pin.updateFramePlacements(m, d)
    n = robot.n_arm
    for k, j in enumerate(robot.arm_ids[:-1]):  # a point mass at the link's modelled CoM
        J = pin.getJointJacobian(m, d, j, pin.LOCAL_WORLD_ALIGNED)
        r = d.oMi[j].rotation @ m.inertias[j].lever
        out[:, k] = g * (J[2, rows] + J[3, rows] * r[1] - J[4, rows] * r[0])
    ee = robot.ee_frame
    J = pin.getFrameJacobian(m, d, ee, pin.LOCAL_WORLD_ALIGNED)
    u = d.oMf[ee].rotation @ axis
    out[:, n - 1] = g * J[2, rows]
    out[:, n] = g * (J[3, rows] * u[1] - J[4, rows] * u[0])
    J = pin.getJointJacobian(m, d, robot.pitch_id, pin.LOCAL_WORLD_ALIGNED)
    R = d.oMi[robot.pitch_id].rotation
    for c, e in ((n + 1, R[:, 0]), (n + 2, R[:, 2])):  # first moments along body x and z
        out[:, c] = g * (J[3, rows] * e[1] - J[4, rows] * e[0])
    return out


@register_estimator("inertial-rls")
class InertialRLS(Estimator):
    """Link mass corrections, payload and body first moment by recursive least squares with
    forgetting on the static pitch and arm torques (see the module docstring).

    Args:
        config: settings; dt: control period [s].

    Attributes:
        theta: the least-squares estimate (dm_1..dm_{n-1} [kg], m [kg], m d [kg m],
            ds_x, ds_z [kg m]); applied: the values written into the model (rate-limited).
        P: covariance of theta. converged: whether it has settled since the reset.
        rejected: estimates not applied; updates: least-squares updates since the reset.
    """

    def __init__(self, config: InertialRLSConfig | None = None, dt: float = 1e-3):
        self.config = config or InertialRLSConfig()
        self.dt = dt
        self._robot = None
        self.converged = False
        self.rejected = self.updates = 0
        self.residual = 0.0
        self._tick = 0

    @classmethod
    def from_config(cls, robot, config) -> InertialRLS:
        """The controller's ``inertial_rls`` settings at its period."""
        return cls(config.inertial_rls, config.dt)

    # ------------------------------------------------------------------ setup
    def bind(self, robot) -> None:
        """Estimate the errors of ``robot`` (changed in place) against its model as it is now
        (a copy of which is the nominal base)."""
        #: the last link's direction in the ee frame (the payload offset's axis)
        self.axis = payload_axis(robot)
        c, n = self.config, robot.n_arm
        self._robot = robot
        self._base = base = robot.copy()
        m = base.model
        self._ee_joint = m.frames[robot.ee_frame].parentJoint
        self._inertias = [m.inertias[j].copy() for j in range(m.njoints)]
        link_masses = np.array([m.inertias[j].mass for j in robot.arm_ids[:-1]])
        self._link_bound = c.max_link_factor * link_masses
        self._max_mass = c.max_mass_factor * base.arm_mass
        self.n_par = n + 3
        std = np.concatenate((np.full(n - 1, c.prior_std_link),
                              [c.prior_std_mass, c.prior_std_moment],
                              [c.prior_std_body, c.prior_std_body]))  # fmt: skip
        self._lam0 = np.diag(1.0 / std**2)
        self._P0 = np.diag(std**2)
        self._w = np.concatenate(([1.0 / c.pitch_torque_std**2], np.full(n, 1 / c.torque_std**2)))
        self._rate = np.concatenate((np.full(n - 1, c.max_link_rate), [c.max_mass_rate, math.inf],
                                     [c.max_body_rate, c.max_body_rate]))  # fmt: skip
        self._res = np.concatenate((np.full(n - 1, c.apply_link), [c.apply_mass, c.apply_offset],
                                    [c.apply_body, c.apply_body]))  # fmt: skip
        self._q = np.zeros(m.nq)
        self._v = np.zeros(m.nv)
        self._a = np.zeros(m.nv)
        self._ar = np.zeros(robot.n)
        self._v_prev = np.zeros(robot.n)
        self._phi = np.zeros((1 + n, self.n_par))
        self._rows = np.concatenate(([base.idx_pitch], base.idx_arm)).astype(np.int64)
        self._y = np.zeros(1 + n)
        self._clear()

    def reset(self, terms, meas) -> None:
        """Back to the prior (the nominal model), written into the model."""
        if self._robot is None:
            raise TwmmInputError("estimator: bind(robot) before reset")
        self._clear()
        self._v_prev[:] = meas.reduced(self._robot.R)[1]
        self._write(self.applied)

    def _clear(self) -> None:
        """The prior's state (no correction, nothing learnt)."""
        self._lam = self._lam0.copy()
        self._b = np.zeros(self.n_par)
        self.theta = np.zeros(self.n_par)
        self.P = self._P0.copy()
        self.applied = np.zeros(self.n_par)  # the model's values (payload: m, d)
        self._ramp = np.zeros(self.n_par)  # the rate-limited (m, m d) form of the estimate
        self.converged = False
        self.rejected = self.updates = 0
        self.residual = 0.0
        self._tick = 0
        self._ar[:] = 0.0

    # ------------------------------------------------------------------ per tick
    def update(self, qr: np.ndarray, vr: np.ndarray, signals: EstimatorInput) -> bool:
        """Every ``period`` ticks, when the robot is quasi-static: one least-squares update;
        True when a new estimate was written into the model."""
        self._tick += 1
        if self._tick < self.config.period:
            return False
        self._tick = 0
        c = self.config
        inv_T = 1.0 / (c.period * self.dt)
        if not _gate(vr, self._v_prev, self._ar, inv_T, self._robot.R, c.max_rate,
                     c.max_joint_accel, c.max_base_accel):  # fmt: skip
            return False
        y = self._measurement(qr, vr, signals)
        if y is None:
            self.rejected += 1
            return False  # never learn from a non-finite sample
        return self._learn(y)

    def _measurement(self, qr, vr, signals: EstimatorInput) -> np.ndarray | None:
        """y = tau - S^T RNEA on the pitch and arm rows [N m] (Phi refilled); None when not
        finite."""
        base = self._base
        ch = base.chart
        _pin_state(ch.S, qr, vr, ch.lin, ch.rot, self._q, self._v)
        _apply(ch.S, self._ar, self._a)
        f = pin.rnea(base.model, base.data, self._q, self._v, self._a)
        y = self._y
        y[0] = -signals.tau_w
        y[1:] = signals.tau_arm
        y -= f[self._rows]
        inertial_regressor(base, self._q, self.axis, self._phi, self._rows)
        if not (np.all(np.isfinite(y)) and np.all(np.isfinite(self._phi))):
            return None
        return y

    def _learn(self, y: np.ndarray) -> bool:
        """One weighted least-squares update; apply the estimate when it is trustworthy."""
        c, phi = self.config, self._phi
        self.residual = float(np.max(np.abs(y - phi @ self.theta)))
        wphi = phi.T * self._w
        f = c.forgetting
        self._lam = f * self._lam + wphi @ phi + (1.0 - f) * self._lam0
        self._b = f * self._b + wphi @ y
        self.updates += 1
        try:
            P = np.linalg.inv(self._lam)
        except np.linalg.LinAlgError:
            self.rejected += 1
            return False
        theta = P @ self._b
        if not (np.all(np.isfinite(theta)) and self._in_bounds(theta)):
            self.rejected += 1
            return False
        self.theta, self.P = theta, P
        step = self._rate * c.period * self.dt
        self._ramp = np.clip(theta, self._ramp - step, self._ramp + step)
        target = self._ramp.copy()
        mass = max(target[self.n_par - 4], 0.0)
        target[self.n_par - 4] = mass
        target[self.n_par - 3] = theta[self.n_par - 3] / mass if mass >= c.min_mass else 0.0
        self.converged = self.updates >= c.min_updates and self.residual <= c.jump_torque
        if self.updates < c.apply_after or np.all(np.abs(target - self.applied) <= self._res):
            return False
        self.applied = target
        self._write(target)
        return True

    def _in_bounds(self, theta: np.ndarray) -> bool:
        """Whether an estimate may be applied (masses, offset and moments within bounds)."""
        c, n = self.config, self._robot.n_arm
        mass = theta[n - 1]
        offset = theta[n] / mass if mass >= c.min_mass else 0.0
        return bool(
            np.all(np.abs(theta[: n - 1]) <= self._link_bound)
            and -c.mass_tolerance <= mass <= self._max_mass
            and abs(offset) <= c.max_offset
            and np.all(np.abs(theta[n + 1 :]) <= c.max_body_moment)
        )

    def _write(self, values: np.ndarray) -> None:
        """Write applied values into the controller's model: link masses scaled about their
        modelled CoMs, the payload point at the ee, the body's CoM moved by ds / m_body."""
        r, n = self._robot, self._robot.n_arm
        model, base = r.model, self._inertias
        for k, j in enumerate(r.arm_ids[:-1]):
            b = base[j]
            scale = (b.mass + values[k]) / b.mass
            model.inertias[j] = pin.Inertia(b.mass * scale, b.lever, b.inertia * scale)
        mass, offset = float(values[n - 1]), float(values[n])
        point = r.payload_point(offset * self.axis)
        j = self._ee_joint
        model.inertias[j] = base[j] + pin.Inertia(mass, point, np.zeros((3, 3)))
        b = base[r.pitch_id]
        lever = b.lever + np.array([values[n + 1], 0.0, values[n + 2]]) / b.mass
        model.inertias[r.pitch_id] = pin.Inertia(b.mass, lever, b.inertia)
        r.payload_mass = mass
        r.payload_offset[:] = offset * self.axis
        r._mass_properties()

    # ------------------------------------------------------------------ diagnostics
    def log(self) -> dict[str, float]:
        """The applied values (link_dm_k [kg], payload_mass [kg], payload_offset [m],
        body_dsx, body_dsz [kg m]), the covariance diagonal (``*_var``), inertial_converged
        (1/0), inertial_residual [N m], inertial_rejected."""
        n, a, P = self._robot.n_arm, self.applied, self.P
        out = {}
        names = [f"link{k + 1}_dm" for k in range(n - 1)]
        names += ["payload_mass", "payload_offset", "body_dsx", "body_dsz"]
        for i, name in enumerate(names):
            out[name] = float(a[i])
            out[name + "_var"] = float(P[i, i])
        out["inertial_converged"] = 1.0 if self.converged else 0.0
        out["inertial_residual"] = self.residual
        out["inertial_rejected"] = float(self.rejected)
        return out
