# Long file: the inertial estimator (its two measurements, two kinds of first moments, the
# chart's hooks and the torque window), one least squares.
"""Online estimation of the arm's and the body's inertial errors (issue 25): ``"inertial-rls"``.

:class:`SpatialInertialRLS` (on the controller's 3D model, the paper robot's too) extends what
:class:`~twmm_wbc.control.estimation.SpatialPayloadRLS` learns (a
point payload at the end effector) to the model errors that move the arm CoG and the body's gravity
moment: a mass correction per arm link (at the link's modelled CoM), a first-moment correction
along each link but the last (a length or CoM error: it moves no mass), the payload (its mass at
the end effector and its first moment along the last link, which stands for the last link's
too), and the body's first moment (mass x CoM offset, in the body frame).
docs/inertial-estimation.md derives which combinations the joint torques, the wheel torque and
the pitch can tell apart; the ones they cannot (the arm's total mass among them) are settled by
the prior, whose link terms scale with each link's modelled mass and first moment (a CAD value
is wrong by a share of itself): the light last link's tight prior lets the payload, not a spread
over the heavy links, take what the last joint sees, and a link's length error is a moment, not
a mass the CoG would divide by.

Model. Every parameter enters the gravity torques linearly. A mass dm at a point p of link k
adds dm g J_p,z(q) to the generalized gravity (Pinocchio's sign, tau = M a + h); a first moment
ds (a vector in the frame of joint j) adds g (J_omega,j x R_j ds)_z. The measurement is the
torque the controller applied less what its nominal model says the motion takes, on the reduced
pitch row (-tau_w, the wheel motor's reaction on the body) and the arm rows (tau_arm): y = tau -
S^T RNEA(q, v, a) = Phi(q) theta, with a the mean measured acceleration since the last update
(as the payload estimator's; S^T brings the wheels' reaction into the pitch row). The torque is the
window's mean (``measurement = "window"``, a 3D robot's) or the last tick's (``"tick"``, the
paper robot's), and the acceleration a mean, which agree only while the acceleration is steady: a
window whose mean arm acceleration jumped from the previous one's is left out (an outlier
against the recent changes, so that a noisy pitch, which makes the arm's accelerations change in
every window, still lets the estimator learn).

Estimator. Exponentially weighted least squares in information form with a prior, every
``period`` ticks while the robot is quasi-static (the payload estimator's gate); the covariance P
= Lambda^-1 is logged (its diagonal). An estimate that is not finite or out of bounds is never
applied; the applied values follow the estimate rate-limited, and the model changes only when
one moved more than its resolution (``apply_*``). Every applied value is written exactly (the
model's gravity is the nominal one plus Phi theta): the payload's first moment as a shift of the
last link's CoM, so a light payload's moment is not lost to dividing by its mass.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..compiled.jit import kernel
from ..errors import TwmmInputError
from ..robot.assembly import joint_axis
from .estimation import _flush, _gate
from .inertial_config import FIRST_MOMENTS, InertialRLSConfig
from .inertial_regressor import (  # noqa: F401 (Moments re-exported)
    Moments,
    inertial_regressor,
    link_axes,
    link_moments,
    mapped_regressor,
    planar_moments,
    regressor_map,
)
from .inertial_update import _rls_update, _steady, _track_noise
from .interfaces import Estimator, EstimatorInput
from .payload_regressor import ee_frame, spatial_link_axis
from .registry import register_estimator

__all__ = [
    "InertialRLSConfig",
    "SpatialInertialRLS",
    "inertial_regressor",
    "joint_axis",
    "link_axes",
    "mapped_regressor",
    "planar_moments",
    "regressor_map",
    "spatial_moments",
]


@register_estimator("inertial-rls", robots=("spatial",))
class SpatialInertialRLS(Estimator):
    """Link mass corrections, payload and body first moment by recursive least squares with
    forgetting on the static pitch and arm torques (see the module docstring), on a 3D robot
    (the paper robot's controller runs it on its 3D model); :meth:`update` takes the chart
    ``c`` and the rates ``nu`` [m, rad; m/s, rad/s].

    Three settings of the config say what it compares and learns (None: the 3D robot's
    choice; a robot driven through its sagittal view takes the paper robot's,
    :meth:`ControllerConfig.for_robot <twmm_wbc.control.config.ControllerConfig.for_robot>`):
    ``measurement`` (``"window"``: the window's mean torques against the model's at the
    window's mean chart and rates, the state that mean torque held: at the window's end state,
    the Z1's exp1 sine (joint 2 at 0.13 rad/s) read 0.03 N m of gravity change on joint 2 and
    the pitch as a model error, and the nominal robot learnt 30 g on links 2 and 3;
    ``"tick"``: the last tick's torques at the tick's chart and rates), ``weigh_pitch_accel``
    and ``first_moments`` (``"across-axes"``: per link, the two first moments across its
    joint's axis, :func:`spatial_moments`; ``"along-links"``: one along each link but the
    last, :func:`planar_moments`, the paper robot's planar chain).

    Args:
        config: settings; dt: control period [s].

    Attributes:
        theta: the least-squares estimate (dm_1..dm_n [kg], m [kg], m d [kg m],
            ds_x, ds_z [kg m], then the links' first moments [kg m]); applied: the
            values written into the model (rate-limited, the same parameters).
        P: covariance of theta. converged: whether it has settled since the reset.
        rejected: estimates not applied; updates: least-squares updates since the reset.
    """

    #: nu = (v, dpsi, dq0, dq_arm): the pitch rate is nu[2]
    _pitch_rate = 2

    def __init__(self, config: InertialRLSConfig | None = None, dt: float = 1e-3):
        self.config = c = config or InertialRLSConfig()
        self.dt = dt
        #: what an update compares: the window's mean torques or the last tick's
        self.measurement = c.measurement or "window"
        self._windowed = self.measurement == "window"
        #: whether the rows' covariance takes the pitch acceleration's error along its
        #: coupling (:func:`_rls_update`'s s2, u): measured on the Z1 (the noisy pitch:
        #: docs/inertial-estimation.md); off on the paper robot, whose noisy-pitch study meets
        #: its target without it and whose estimates are pinned (tests/test_sagittal_parity.py)
        self._weigh_pitch_accel = True if c.weigh_pitch_accel is None else c.weigh_pitch_accel
        #: the links' first-moment parameters (one of FIRST_MOMENTS)
        self.first_moments = c.first_moments or FIRST_MOMENTS[0]
        self._robot = None
        self.converged = False
        self.rejected = self.updates = 0
        self.residual = 0.0
        self._tick = 0

    @classmethod
    def from_config(cls, robot, config) -> SpatialInertialRLS:
        """The controller's ``inertial_rls`` settings at its period."""
        return cls(config.inertial_rls, config.dt)

    # ------------------------------------------------------------------ setup
    def bind(self, robot) -> None:
        """Estimate the errors of the 3D ``robot`` (changed in place) against its model as it
        is now (a copy of which is the nominal base)."""
        #: the last link's direction in the ee frame (the payload offset's axis)
        self.axis = self._payload_axis(robot)
        c, n = self.config, robot.n_arm
        self._robot = robot
        self._base = base = robot.copy()
        m = base.model
        frame = m.frames[robot.ee_frame]
        self._ee_joint = frame.parentJoint
        #: the payload's axis in the frame of the ee's joint (its first moment's direction)
        self._axis_joint = frame.placement.rotation @ self.axis
        self._inertias = [m.inertias[j].copy() for j in range(m.njoints)]
        link_masses = np.array([m.inertias[j].mass for j in robot.arm_ids])
        self._link_bound = c.max_link_factor * link_masses
        self._max_mass = c.max_mass_factor * base.arm_mass
        #: the bound of the payload's first moment: the last link and the payload within
        #: max_offset of the ee frame
        self._moment_mass = float(m.inertias[self._ee_joint].mass)
        #: the links' first-moment parameters: (link index, direction in its joint frame),
        #: their log names, their scale [kg m] and their rate's length [m]
        self._moments, self._moment_names, moments, reach = self._moment_parameters(base)
        self._moment_bound = c.max_link_factor * moments
        self.n_par = n + 4 + len(self._moments)
        params = [f"link{k + 1}_dm" for k in range(n)]
        params += ["payload_mass", "payload_moment", "body_dsx", "body_dsz", *self._moment_names]
        #: :meth:`log`'s entries, in its order: each parameter and its variance, then the
        #: payload offset, the converged flag, the residual and the rejections
        pairs = [x for p in params for x in (p, p + "_var")]
        self.log_names = (*pairs, "payload_offset", "inertial_converged", "inertial_residual",
                          "inertial_rejected")  # fmt: skip
        #: the least squares' scratch (:func:`_rls_update`: L, e, and for the problem with
        #: the payload's mass held at 0, Ak, Lk, bk) and their new P and theta
        k = self.n_par
        self._work = (np.zeros((k, k)), np.zeros(k), np.zeros((k - 1, k - 1)),
                      np.zeros((k - 1, k - 1)), np.zeros(k - 1))  # fmt: skip
        self._P_new = np.zeros((k, k))
        self._theta_new = np.zeros(k)
        std = np.concatenate((c.prior_link_factor * link_masses,
                              [c.prior_std_mass, c.prior_std_moment],
                              [c.prior_std_body, c.prior_std_body],
                              c.prior_moment_factor * moments))  # fmt: skip
        self._lam0 = np.diag(1.0 / std**2)
        self._P0 = np.diag(std**2)
        self._w = np.concatenate(([1.0 / c.pitch_torque_std**2], np.full(n, 1 / c.torque_std**2)))
        moment_rate = c.max_mass_rate * c.max_offset
        self._rate = np.concatenate((np.full(n, c.max_link_rate), [c.max_mass_rate, moment_rate],
                                     [c.max_body_rate, c.max_body_rate],
                                     c.max_link_rate * reach))  # fmt: skip
        self._res = np.concatenate((np.full(n, c.apply_link), [c.apply_mass, c.apply_moment],
                                    [c.apply_body, c.apply_body],
                                    np.full(len(self._moments), c.apply_moment)))  # fmt: skip
        self._q = np.zeros(m.nq)
        self._v = np.zeros(m.nv)
        self._a = np.zeros(m.nv)
        self._ar = np.zeros(robot.n)
        self._v_prev = np.zeros(robot.n)
        self._phi = np.zeros((1 + n, self.n_par))
        self._rows = self._torque_rows(base)
        #: the parameters in Pinocchio's inertial parameters (:func:`regressor_map`)
        self._map = regressor_map(base, self.axis, self._moments)
        self._y = np.zeros(1 + n)
        #: S^T's pitch and arm rows: the reduced inverse dynamics of those rows (the pitch's
        #: takes the wheels' reaction, their rotors' inertia, with it)
        self._St = np.ascontiguousarray(base.chart.S[:, self._pitch_rate :].T)
        self._f = np.zeros(1 + n)
        #: the pitch rate's column of S (Pinocchio's rates per unit of it), the rows' coupling
        #: to the pitch's mean acceleration and that acceleration's noise variance (tracked)
        self._S_pitch = np.ascontiguousarray(base.chart.S[:, self._pitch_rate])
        self._coupling = np.zeros(1 + n)
        self._pitch_noise = np.zeros(1)
        self._a1 = np.zeros(m.nv)
        self._df = np.zeros(m.nv)
        self._ar_prev = np.zeros(robot.n)
        #: the recent typical change of the mean arm accelerations between windows [rad/s^2]
        self._change = np.zeros(1)
        #: the window's sums of the applied torques (pitch row, arm), the chart and the
        #: rates, and their means (views of the means: the torques, chart and rates)
        self._sum = np.zeros(1 + n + robot.nc + robot.n)
        self._means = np.zeros_like(self._sum)
        self._tau_mean = self._means[: 1 + n]
        self._c_mean = self._means[1 + n : 1 + n + robot.nc]
        self._nu_mean = self._means[1 + n + robot.nc :]
        self._mean = EstimatorInput(np.zeros(n), np.zeros(n), n)
        self._clear()

    def reset(self, terms, meas) -> None:
        """Back to the prior (the nominal model), written into the model."""
        if self._robot is None:
            raise TwmmInputError("estimator: bind(robot) before reset")
        self._clear()
        self._v_prev[:] = meas.rates()
        self._write(self.applied)

    def _clear(self) -> None:
        """The prior's state (no correction, nothing learnt)."""
        self._lam = self._lam0.copy()
        self._b = np.zeros(self.n_par)
        self.theta = np.zeros(self.n_par)
        self.P = self._P0.copy()
        self.applied = np.zeros(self.n_par)  # the model's values
        self._ramp = np.zeros(self.n_par)  # the rate-limited estimate
        self.converged = False
        self.rejected = self.updates = 0
        self.skipped = 0  # the windows left out since the reset (learn_after)
        self.residual = 0.0
        self._tick = 0
        self._ar[:] = 0.0
        self._ar_prev[:] = 0.0
        self._change[0] = 0.0
        self._pitch_noise[0] = 0.0
        if hasattr(self, "_sum"):
            self._sum[:] = 0.0

    # ------------------------------------------------------------------ the 3D chart
    def _payload_axis(self, robot) -> np.ndarray:
        """The last link's direction in the ``ee`` frame (:func:`spatial_link_axis`)."""
        return spatial_link_axis(robot.model, ee_frame(robot.model, robot))

    def _moment_parameters(self, base) -> tuple[list, list[str], np.ndarray, np.ndarray]:
        """The links' first-moment parameters, their log names, their scale [kg m] (the
        prior's and the bound's) and their rate's length [m]. ``"across-axes"``: two per
        link across its joint's axis (:func:`spatial_moments`), each one's scale the link's
        modelled augmented first moment |m_k c_k + M_beyond l_k| and its length the larger of
        |c_k| and |l_k|; ``"along-links"``: one along each link but the last
        (:func:`planar_moments`), its scale the link's modelled first moment along it
        (:func:`link_moments`) and its length the link's."""
        m, ids = base.model, base.arm_ids
        if self.first_moments == "along-links":
            n = base.n_arm
            axes, lengths = link_axes(base, self.axis)
            moments = link_moments(base, axes, lengths)[: n - 1]
            names = [f"link{k + 1}_ds" for k in range(n - 1)]
            return planar_moments(axes), names, moments, lengths[: n - 1]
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

    def _configure(self, qr: np.ndarray, vr: np.ndarray) -> None:
        """Pinocchio's q, S nu and S a (``self._q``, ``_v``, ``_a``): at the window's mean
        chart and rates (``"window"``; ``qr`` and ``vr``, the window's last, serve the gate)
        or at the tick's (``"tick"``), with the window's mean acceleration ``self._ar``."""
        ch = self._base.chart
        if self._windowed:
            qr, vr = self._c_mean, self._nu_mean
        ch.q(qr, self._q)
        ch.v(vr, self._v)
        ch.v(self._ar, self._a)

    def _model_written(self) -> None:
        """Both models (the free-flyer twin too) take the inertias; the masses follow."""
        self._robot.inertias_changed()

    # ------------------------------------------------------------------ per tick
    def update(self, qr: np.ndarray, vr: np.ndarray, signals: EstimatorInput) -> bool:
        """Every ``period`` ticks, when the robot is quasi-static: one least-squares update
        (``"window"``: on the means of the window's torques, chart and rates, summed here
        every tick); True when a new estimate was written into the model."""
        self._tick += 1
        if self._windowed:
            if not _window_state(signals.tau_w, signals.tau_arm, qr, vr, self._tick,
                                 self.config.period, self._sum, self._means):  # fmt: skip
                return False
            mean = self._mean
            mean.tau_w = -float(self._tau_mean[0])
            mean.tau_arm[:] = self._tau_mean[1:]
            signals = mean
        elif self._tick < self.config.period:
            return False
        self._tick = 0
        return self._update(qr, vr, signals)

    def _update(self, qr: np.ndarray, vr: np.ndarray, signals: EstimatorInput) -> bool:
        """One update (the gates, then the least squares) at the window's end."""
        c = self.config
        inv_T = 1.0 / (c.period * self.dt)
        self._ar_prev[:] = self._ar
        quiet = _gate(vr, self._v_prev, self._ar, inv_T, 1.0, c.max_rate,
                      c.max_joint_accel, c.max_base_accel)  # fmt: skip
        _track_noise(self._ar, self._ar_prev, self._pitch_rate, self._pitch_noise,
                     1.0 / c.accel_change_memory)  # fmt: skip
        if not quiet:
            return False
        if not _steady(self._ar, self._ar_prev, self._pitch_rate + 1, self._change,
                       c.max_accel_change, c.accel_change_k,
                       1.0 / c.accel_change_memory):  # fmt: skip
            return False
        y = self._measurement(qr, vr, signals)
        if y is None:
            self.rejected += 1
            return False  # never learn from a non-finite sample
        return self._learn(y)

    def _measurement(self, qr, vr, signals: EstimatorInput) -> np.ndarray | None:
        """y = tau - S^T RNEA(q, v, a) on the reduced pitch and arm rows [N m] (Phi refilled);
        None when not finite."""
        base = self._base
        self._configure(qr, vr)
        f = pin.rnea(base.model, base.data, self._q, self._v, self._a)
        if self._weigh_pitch_accel:  # the rows' coupling to the pitch's mean acceleration
            self._pitch_coupling(f)
        y = self._y
        y[0] = -signals.tau_w
        y[1:] = signals.tau_arm
        y -= np.dot(self._St, f, out=self._f)
        mapped_regressor(base, self._q, self._map, self._rows, self._phi)
        if not (np.all(np.isfinite(y)) and np.all(np.isfinite(self._phi))):
            return None
        return y

    def _pitch_coupling(self, f: np.ndarray) -> None:
        """u = dy/da_pitch, the rows' change per unit of the pitch's mean acceleration
        [N m / (rad/s^2)], into ``self._coupling``: the model's RNEA at the same state with the
        pitch's acceleration one higher, less ``f`` (the RNEA at the window's)."""
        base = self._base
        a1 = np.add(self._a, self._S_pitch, out=self._a1)
        df = np.subtract(pin.rnea(base.model, base.data, self._q, self._v, a1), f, out=self._df)
        np.dot(self._St, df, out=self._coupling)

    def _learn(self, y: np.ndarray) -> bool:
        """One weighted least-squares update; apply the estimate when it is trustworthy."""
        c, phi = self.config, self._phi
        if self.skipped < c.learn_after:  # the controller's start: left out
            self.skipped += 1
            return False
        n = self._robot.n_arm
        # the payload's mass (n) is held at 0 when it comes out negative: the bounded problem's
        # solution with m >= 0 active (a light last link or link 2 otherwise reads as a negative
        # payload, and rejecting it kept such a robot at the nominal model for the whole run)
        s2 = (
            max(0.0, self._pitch_noise[0] - c.pitch_noise_floor) if self._weigh_pitch_accel else 0.0
        )
        res, ok = _rls_update(self._lam, self._b, self._lam0, phi, self._w, self._coupling,
                              s2, y, c.forgetting, self.theta, n, *self._work,
                              self._P_new, self._theta_new)  # fmt: skip
        self.residual = float(res)
        self.updates += 1
        if not ok:
            self.rejected += 1
            return False
        theta = self._theta_new
        if not (np.all(np.isfinite(theta)) and self._in_bounds(theta)):
            self.rejected += 1
            return False
        self.theta, self.P = theta.copy(), self._P_new.copy()
        step = self._rate * c.period * self.dt
        self._ramp = np.clip(theta, self._ramp - step, self._ramp + step)
        target = self._ramp.copy()
        self.converged = self.updates >= c.min_updates and self.residual <= c.jump_torque
        if self.updates < c.apply_after or np.all(np.abs(target - self.applied) <= self._res):
            return False
        self.applied = target
        self._write(target)
        return True

    def _in_bounds(self, theta: np.ndarray) -> bool:
        """Whether an estimate may be applied (masses, moments within bounds)."""
        c, n = self.config, self._robot.n_arm
        mass = theta[n]
        return bool(
            np.all(np.abs(theta[:n]) <= self._link_bound)
            and -c.mass_tolerance <= mass <= self._max_mass
            and abs(theta[n + 1]) <= c.max_offset * (self._moment_mass + max(mass, 0.0))
            and np.all(np.abs(theta[n + 2 : n + 4]) <= c.max_body_moment)
            and np.all(np.abs(theta[n + 4 :]) <= self._moment_bound)
        )

    def payload_offset(self) -> float:
        """The applied payload's offset along the last link, m d / m [m] (0 below
        ``min_mass``: the moment is then the last link's as much as a payload's)."""
        n, c = self._robot.n_arm, self.config
        mass = self.applied[n]
        return float(self.applied[n + 1] / mass) if mass >= c.min_mass else 0.0

    def _write(self, values: np.ndarray) -> None:
        """Write applied values into the controller's model, each exactly: link masses scaled
        about their modelled CoMs, each link's first moment as a shift of its CoM along it (the
        last link's: the payload's moment, along the payload axis), the payload's mass at the
        ee frame, the body's CoM moved by ds / m_body."""
        r, n = self._robot, self._robot.n_arm
        model, base = r.model, self._inertias
        new = {j: base[j] for j in (*r.arm_ids, self._ee_joint)}
        levers = [base[j].lever for j in r.arm_ids]
        for i, (k, e) in enumerate(self._moments):
            levers[k] = levers[k] + (float(values[n + 4 + i]) / (base[r.arm_ids[k]].mass
                                                                  + values[k])) * e  # fmt: skip
        for k, j in enumerate(r.arm_ids):
            b = base[j]
            mass = b.mass + values[k]
            new[j] = pin.Inertia(mass, levers[k], b.inertia * (mass / b.mass))
        j = self._ee_joint
        e = new[j]
        lever = e.lever + (float(values[n + 1]) / e.mass) * self._axis_joint
        mass = float(values[n])
        point = r.payload_point(np.zeros(3))
        new[j] = pin.Inertia(e.mass, lever, e.inertia) + pin.Inertia(mass, point, np.zeros((3, 3)))
        for j, inert in new.items():
            model.inertias[j] = inert
        b = base[r.pitch_id]
        lever = b.lever + np.array([values[n + 2], 0.0, values[n + 3]]) / b.mass
        model.inertias[r.pitch_id] = pin.Inertia(b.mass, lever, b.inertia)
        r.payload_mass = mass
        r.payload_offset[:] = self.payload_offset() * self.axis
        self._model_written()

    # ------------------------------------------------------------------ diagnostics
    def _log_values(self) -> list[float]:
        """The values of :attr:`log_names` of the last tick."""
        a, P = self.applied, self.P
        out = []
        for i in range(self.n_par):
            out += (float(a[i]), float(P[i, i]))
        out += (self.payload_offset(), 1.0 if self.converged else 0.0, self.residual,
                float(self.rejected))  # fmt: skip
        return out

    def log(self) -> dict[str, float]:
        """The applied values (link_dm_k [kg], payload_mass [kg], payload_moment [kg m],
        body_dsx, body_dsz [kg m], link_ds_k [kg m], k < n), payload_offset (m d / m [m]),
        the covariance diagonal (``*_var``), inertial_converged (1/0), inertial_residual
        [N m], inertial_rejected."""
        return dict(zip(self.log_names, self._log_values(), strict=True))

    def log_into(self, out: np.ndarray | list[float], start: int = 0) -> None:
        """:meth:`log`'s values into ``out[start:]``, in :attr:`log_names`' order."""
        out[start : start + len(self.log_names)] = self._log_values()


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
