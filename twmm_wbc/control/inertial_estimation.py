"""Online estimation of the arm's and the body's inertial errors (issue 25), planar robot.

:class:`InertialRLS` extends what :class:`~twmm_wbc.control.planar_estimation.PayloadRLS` learns (a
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
(as :class:`PayloadRLS`; S^T brings the wheels' reaction into the pitch row). The torque is the
last tick's and the acceleration a mean, which agree only while the acceleration is steady: a
window whose mean arm acceleration jumped from the previous one's is left out (an outlier
against the recent changes, so that a noisy pitch, which makes the arm's accelerations change in
every window, still lets the estimator learn).

Estimator. Exponentially weighted least squares in information form with a prior, every
``period`` ticks while the robot is quasi-static (:class:`PayloadRLS`'s gate); the covariance P
= Lambda^-1 is logged (its diagonal). An estimate that is not finite or out of bounds is never
applied; the applied values follow the estimate rate-limited, and the model changes only when
one moved more than its resolution (``apply_*``). Every applied value is written exactly (the
model's gravity is the nominal one plus Phi theta): the payload's first moment as a shift of the
last link's CoM, so a light payload's moment is not lost to dividing by its mass.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..compiled.ee_kernels import cholesky, cholesky_back
from ..compiled.jit import kernel
from ..errors import TwmmInputError
from ..robot.planar_chart import _apply, _pin_state
from ..validation import positive_fields
from .interfaces import Estimator, EstimatorInput
from .planar_estimation import PayloadRLSConfig, _gate, payload_axis
from .registry import register_estimator

__all__ = [
    "InertialRLS",
    "InertialRLSConfig",
    "inertial_regressor",
    "link_axes",
    "mapped_regressor",
    "planar_moments",
    "regressor_map",
]


@dataclass(frozen=True)
class InertialRLSConfig(PayloadRLSConfig):
    """Settings of :class:`InertialRLS`: those of :class:`PayloadRLSConfig` (gate, forgetting,
    the payload's prior, bounds and rate) and, for the link masses and the body:

    Attributes:
        period: ticks between two updates (50: the errors it learns are constant, and an
            update, its regressor and the (2 n + 3)-square solve, is what it costs).
        forgetting: lambda per update [-] (0.97: a memory of about 1.7 s; a shorter one lets
            the pitch row's body moment follow the pitch's sway: exp3's controller, whose l0 is
            wrong, then moved its model by 6 g m back and forth).
        prior_link_factor [-]: prior standard deviation of each link mass correction, as a
            fraction of the link's modelled mass.
        prior_moment_factor [-]: prior standard deviation of each link's first-moment
            correction along it (links 1..n-1), as a fraction of its modelled first moment
            about its joint (its own and what it carries).
        apply_moment [kg m]: resolution of a change of the payload's first moment written
            into the model.
        max_link_factor [-]: bound of |dm_k| as a fraction of the link's modelled mass, and of
            a link's first-moment correction as a fraction of its modelled moment.
        max_link_rate [kg/s]: the applied link masses follow the estimate at most this fast
            (their first moments at this times the link's length [kg m/s]).
        apply_link [kg]: resolution of a link mass change written into the model (3 g: the
            nominal exp1 and exp2 move link 1's estimate by up to 2.1 g, and 3 g at link 1's
            CoM moves the arm CoG by at most 0.14 mm).
        prior_std_body [kg m]: prior standard deviation of each body first-moment component.
        max_body_moment [kg m]: bound of each body first-moment correction.
        max_body_rate [kg m/s]: the applied body moment follows the estimate at most this fast.
        apply_body [kg m]: resolution of a body moment change written into the model.
        pitch_torque_std [N m]: the pitch row's noise (the body's dynamics the gate lets by).
        max_accel_change [rad/s^2]: a further gate: the mean arm accelerations may differ
            from the previous update's by at most the larger of this and ``accel_change_k``
            times the recent typical change (an average over ``accel_change_memory``
            windows). A command's start or stop (exp1's sine) taught a nominal robot 7 g on
            link 1 without it; a 60 Hz noisy pitch changes the mean arm accelerations by
            about 1.7 rad/s^2 in every window, which a fixed bound would all refuse.
        accel_change_k [-], accel_change_memory [-]: see ``max_accel_change``.
        pitch_noise_floor [rad^2/s^4]: on a 3D robot, the tracked variance of the windows' mean
            pitch acceleration less this is the variance of its error that the rows'
            covariance takes (0.1: below it the changes are the pitch's own; the nominal Z1's
            exp1 reaches 0.09 at most, a 60 Hz noisy pitch 1-4).
        learn_after: the windows after :meth:`InertialRLS.reset` that pass the gates and are
            still left out of the least squares (10: the controller's own start; not applying
            them, as ``apply_after`` does, is not enough: exp3's first window taught link 1
            23 g, which the forgetting had brought down to only 4.2 g when the first estimate
            was applied, and the CoG x RMS after 1 s went 0.093 -> 0.110 mm).
    """

    period: int = 50
    forgetting: float = 0.97
    prior_link_factor: float = 0.15
    prior_moment_factor: float = 0.05
    apply_moment: float = 0.0005
    max_link_factor: float = 0.5
    max_link_rate: float = 1.0
    apply_link: float = 0.003
    prior_std_body: float = 0.05
    max_body_moment: float = 0.2
    max_body_rate: float = 0.1
    apply_body: float = 0.003
    pitch_torque_std: float = 0.2
    max_accel_change: float = 0.05
    accel_change_k: float = 3.0
    accel_change_memory: float = 10.0
    pitch_noise_floor: float = 0.1
    learn_after: int = 10

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (isinstance(self.pitch_noise_floor, (int, float))
                and self.pitch_noise_floor >= 0.0):  # fmt: skip
            raise TwmmInputError(
                f"estimator.pitch_noise_floor: a number >= 0 [rad^2/s^4], got "
                f"{self.pitch_noise_floor!r}"
            )
        if not isinstance(self.learn_after, int) or self.learn_after < 0:
            raise TwmmInputError(
                f"estimator.learn_after: an integer >= 0, got {self.learn_after!r}"
            )
        positive_fields(self, "prior_link_factor", "prior_moment_factor", "apply_moment",
                        "max_link_factor", "max_link_rate",
                        "apply_link", "prior_std_body", "max_body_moment", "max_body_rate",
                        "apply_body", "pitch_torque_std", "max_accel_change",
                        "accel_change_k", "accel_change_memory")  # fmt: skip


def link_axes(robot, axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each arm link's direction and length: from its joint to the next (the last link: to
    the ``ee`` frame), in the link's joint frame.

    Args:
        robot: a :class:`~twmm_wbc.robot.planar.PlanarRobot`; axis: the last link's direction in the
            ``ee`` frame (:func:`~twmm_wbc.control.planar_estimation.payload_axis`).

    Returns:
        (n_arm x 3 unit vectors, n_arm lengths [m]).
    """
    m, ids = robot.model, robot.arm_ids
    ee = m.frames[robot.ee_frame].placement
    vecs = [np.array(m.jointPlacements[j].translation) for j in ids[1:]]
    vecs.append(np.linalg.norm(ee.translation) * (ee.rotation @ axis))
    lengths = np.array([np.linalg.norm(v) for v in vecs])
    return np.array([v / n for v, n in zip(vecs, lengths, strict=True)]), lengths


def planar_moments(axes: np.ndarray) -> list:
    """The planar robot's link first moments: one along each link but the last (whose own
    is the payload's moment), as (link index, direction in its joint frame)."""
    return [(k, axes[k]) for k in range(len(axes) - 1)]


#: the links' first-moment parameters: (link index, unit vector in its joint frame) each
Moments = list[tuple[int, np.ndarray]]


def regressor_map(robot, axis: np.ndarray, moments: Moments) -> np.ndarray:
    """C: each parameter of :func:`inertial_regressor` as a combination of Pinocchio's inertial
    parameters (10 per joint, in its frame: m, m c, the rotational inertia), so that the
    parameters' gravity torques are Y(q, 0, 0) C, Y Pinocchio's joint torque regressor. The
    map is constant: a mass at a link's modelled CoM is (1, c), a first moment e of a joint's
    frame is (0, e), the payload's mass sits at the ``ee`` frame and its moment is along
    ``axis``, the body's along the pitch joint's x and z.

    Args:
        robot: the nominal robot (a :class:`~twmm_wbc.robot.planar.PlanarRobot` or a 3D
            :class:`~twmm_wbc.Robot`); axis: the payload offset's direction in the ``ee``
            frame (unit vector); moments: the links' first-moment parameters, (link index,
            unit vector in its joint frame) each.

    Returns:
        The (10 (njoints - 1)) x (n_arm + 4 + len(moments)) map.
    """
    m, n, ids = robot.model, robot.n_arm, robot.arm_ids
    C = np.zeros((10 * (m.njoints - 1), n + 4 + len(moments)))

    def at(j: int, col: int, mass: float, moment: np.ndarray) -> None:
        i = 10 * (j - 1)
        C[i, col] = mass
        C[i + 1 : i + 4, col] = moment

    for k, j in enumerate(ids):  # a point mass at the link's modelled CoM
        at(j, k, 1.0, m.inertias[j].lever)
    ee = m.frames[robot.ee_frame]
    at(ee.parentJoint, n, 1.0, ee.placement.translation)  # the payload's mass at the ee frame
    at(ee.parentJoint, n + 1, 0.0, ee.placement.rotation @ axis)  # its first moment along u
    at(robot.pitch_id, n + 2, 0.0, np.array([1.0, 0.0, 0.0]))  # the body's along its x
    at(robot.pitch_id, n + 3, 0.0, np.array([0.0, 0.0, 1.0]))  # and its z
    for i, (k, e) in enumerate(moments):
        at(ids[k], n + 4 + i, 0.0, e)
    return C


def mapped_regressor(robot, q: np.ndarray, C: np.ndarray, rows: np.ndarray,
                     out: np.ndarray) -> np.ndarray:  # fmt: skip
    """Phi(q) = Y(q, 0, 0)[rows] C (:func:`regressor_map`'s ``C``): one Pinocchio pass.

    Args:
        robot: the nominal robot (its data's kinematics are overwritten); q: its Pinocchio
            configuration; C: the map; rows: the velocity indices of the rows; out: the
            result (len(rows) x C's columns).

    Returns:
        ``out``.
    """
    m = robot.model
    zero = np.zeros(m.nv)
    Y = pin.computeJointTorqueRegressor(m, robot.data, q, zero, zero)
    return np.dot(Y[rows], C, out=out)


def inertial_regressor(robot, q: np.ndarray, axis: np.ndarray, axes: np.ndarray | None,
                       out: np.ndarray, rows: np.ndarray | None = None,
                       moments: Moments | None = None) -> np.ndarray:  # fmt: skip
    """Phi(q): the reduced gravity torques on the pitch and the arm joints [N m] per unit of
    each parameter (dm_1..dm_n [kg], m [kg], m d [kg m], ds_x, ds_z [kg m], then the links'
    first moments [kg m], one column per (link, direction) of ``moments``).

    A mass dm at a point p of link k adds dm g J_p,z(q) to the generalized gravity; a first
    moment ds (a vector in the frame of joint j) adds g (J_omega,j x R_j ds)_z. Both are
    Pinocchio's joint torque regressor at rest times :func:`regressor_map`.

    Args:
        robot: the nominal robot (a :class:`~twmm_wbc.robot.planar.PlanarRobot` or a
            3D :class:`~twmm_wbc.Robot`; its data's kinematics are
            overwritten); q: its Pinocchio configuration.
        axis: the payload offset's direction in the ``ee`` frame (unit vector).
        axes: the links' directions in their joint frames (:func:`link_axes`; used when
            ``moments`` is None).
        out: the (1 + n_arm) x (n_arm + 4 + len(moments)) result; rows pitch, q1..qn.
        rows: the velocity indices of those rows (None: from a planar ``robot``).
        moments: the links' first-moment parameters, (link index, unit vector in its joint
            frame) each (None: :func:`planar_moments` of ``axes``).

    Returns:
        ``out``.
    """
    if rows is None:
        rows = np.concatenate(([robot.idx_pitch], robot.idx_arm))
    if moments is None:
        moments = planar_moments(axes)
    return mapped_regressor(robot, q, regressor_map(robot, axis, moments), rows, out)


@kernel
def _track_noise(ar, ar_prev, i, var, alpha):  # pragma: no cover - compiled
    """var[0], the variance of the mean acceleration ``ar[i]`` [rad^2/s^4] (half the mean
    square change between windows), moves towards this window's by ``alpha`` (a finite
    change only)."""
    d = ar[i] - ar_prev[i]
    if math.isfinite(d):
        var[0] += alpha * (0.5 * d * d - var[0])


@kernel
def _steady(ar, ar_prev, start, change, floor, k, alpha):  # pragma: no cover - compiled
    """Whether the mean arm accelerations ``ar[start:]`` [rad/s^2] changed from the previous
    window's by at most max(floor, k change[0]); then change[0], the recent typical change,
    moves towards this one by ``alpha``."""
    d = 0.0
    for i in range(start, ar.shape[0]):
        d = max(d, abs(ar[i] - ar_prev[i]))
    ok = d <= max(floor, k * change[0])
    change[0] += alpha * (d - change[0])
    return ok


@kernel
def _rls_update(lam, b, lam0, phi, w, u, s2, y, f, theta0, hold, L, e, Ak, Lk, bk, P,
                theta):  # fmt: skip  # pragma: no cover - compiled
    """One weighted least-squares update with forgetting ``f`` in information form, in
    place: lam <- f lam + phi^T W phi + (1 - f) lam0, b <- f b + phi^T W y, with W the
    inverse of the measurement's covariance diag(1 / w) + s2 u u^T (an error along ``u`` of
    variance ``s2``: Sherman-Morrison, W = D - k D u u^T D, D = diag(w); s2 = 0: W = D);
    then P = lam^-1 and theta = P b, or, when theta[hold] < 0, the least squares with it held
    at 0 (P stays the full problem's, theta NaN when that one is not positive definite).
    Scratch: L (lam's shape), e (theta's), Ak, Lk (one row and column fewer), bk (one fewer).

    Returns:
        (the largest |y - phi theta0| [N m], whether lam was positive definite: else P and
        theta are not written).
    """
    rows, npar = phi.shape
    res = 0.0
    for r in range(rows):
        s = y[r]
        for j in range(npar):
            s -= phi[r, j] * theta0[j]
        res = max(res, abs(s))
    udu = 0.0
    udy = 0.0
    for r in range(rows):
        udu += u[r] * w[r] * u[r]
        udy += u[r] * w[r] * y[r]
    k = s2 / (1.0 + s2 * udu)
    for i in range(npar):  # e: phi^T D u
        s = 0.0
        for r in range(rows):
            s += phi[r, i] * w[r] * u[r]
        e[i] = s
    for i in range(npar):
        for j in range(npar):
            s = 0.0
            for r in range(rows):
                s += phi[r, i] * w[r] * phi[r, j]
            lam[i, j] = f * lam[i, j] + (s - k * e[i] * e[j]) + (1.0 - f) * lam0[i, j]
        s = 0.0
        for r in range(rows):
            s += phi[r, i] * w[r] * y[r]
        b[i] = f * b[i] + (s - k * e[i] * udy)
    if not cholesky(lam, L):
        return res, False
    for j in range(npar):  # P's row j: lam^-1 e_j (its column j: lam is symmetric)
        for i in range(npar):
            e[i] = 0.0
        e[j] = 1.0
        cholesky_back(L, e, P[j])
    for i in range(npar):
        s = 0.0
        for j in range(npar):
            s += P[i, j] * b[j]
        theta[i] = s
    if theta[hold] < 0.0:  # the problem without the parameter ``hold``
        for i in range(npar - 1):
            ii = i + (i >= hold)
            bk[i] = b[ii]
            for j in range(npar - 1):
                Ak[i, j] = lam[ii, j + (j >= hold)]
        if cholesky(Ak, Lk):
            cholesky_back(Lk, bk, e)
            for i in range(npar):
                theta[i] = 0.0 if i == hold else e[i - (i > hold)]
        else:
            for i in range(npar):
                theta[i] = math.nan
    return res, True


@register_estimator("inertial-rls")
class InertialRLS(Estimator):
    """Link mass corrections, payload and body first moment by recursive least squares with
    forgetting on the static pitch and arm torques (see the module docstring).

    Args:
        config: settings; dt: control period [s].

    Attributes:
        theta: the least-squares estimate (dm_1..dm_n [kg], m [kg], m d [kg m],
            ds_x, ds_z [kg m], the first moments along links 1..n-1 [kg m]); applied: the
            values written into the model (rate-limited, the same parameters).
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
        self._clear()

    @staticmethod
    def _link_moments(robot, axes: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """Each link's modelled first moment along it about its joint [kg m]: its own mass
        times its CoM along it, and the mass beyond it times its length (:func:`link_axes`'s
        ``axes`` and ``lengths``)."""
        m, ids = robot.model, robot.arm_ids
        masses = np.array([m.inertias[j].mass for j in ids])
        own = np.array([m.inertias[j].mass * (m.inertias[j].lever @ u)
                        for j, u in zip(ids, axes, strict=True)])  # fmt: skip
        beyond = np.concatenate((np.cumsum(masses[::-1])[::-1][1:], [0.0]))
        return np.abs(own + beyond * lengths)

    # ------------------------------------------------------------------ the robot's chart
    # (a 3D robot's estimator overrides these: twmm_wbc.control.estimation)
    #: the pitch rate's index in the rates the estimator is given (the planar reduced
    #: rates: theta_w, q0, arm); the arm's follow it
    _pitch_rate = 1
    #: whether the rows' covariance takes the pitch acceleration's error along its coupling
    #: (:func:`_rls_update`'s s2, u): measured on the Z1 (a 3D robot's estimator sets it);
    #: off on the planar robot, whose noisy-pitch study meets its target without it and whose
    #: estimates are pinned (tests/test_sagittal_parity.py)
    _weigh_pitch_accel = False

    def _payload_axis(self, robot) -> np.ndarray:
        """The last link's direction in the ``ee`` frame (:func:`payload_axis`)."""
        return payload_axis(robot)

    def _moment_parameters(self, base) -> tuple[list, list[str], np.ndarray, np.ndarray]:
        """The links' first-moment parameters of the planar robot: one along each link but
        the last (:func:`planar_moments`); their names, their modelled first moments about
        their joints [kg m] (the prior's and the bound's scale) and the links' lengths [m]
        (the rate's)."""
        n = base.n_arm
        axes, lengths = link_axes(base, self.axis)
        moments = self._link_moments(base, axes, lengths)[: n - 1]
        names = [f"link{k + 1}_ds" for k in range(n - 1)]
        return planar_moments(axes), names, moments, lengths[: n - 1]

    def _torque_rows(self, base) -> np.ndarray:
        """Pinocchio's velocity indices of the pitch and the arm joints."""
        return np.concatenate(([base.idx_pitch], base.idx_arm)).astype(np.int64)

    def _rates(self, meas) -> np.ndarray:
        """The rates of a measurement as :meth:`update` receives them (planar: reduced)."""
        return meas.reduced(self._robot.R)[1]

    def _gate_lever(self) -> float:
        """The base's acceleration per unit of the first rate's [m] (planar: R)."""
        return self._robot.R

    def _configure(self, qr: np.ndarray, vr: np.ndarray) -> None:
        """Pinocchio's q, v and the mean acceleration a (``self._q``, ``_v``, ``_a``) of the
        state (qr, vr) and the mean rate change ``self._ar``."""
        ch = self._base.chart
        _pin_state(ch.S, qr, vr, ch.lin, ch.rot, self._q, self._v)
        _apply(ch.S, self._ar, self._a)

    def _model_written(self) -> None:
        """Take up the inertias just written into the model (its masses)."""
        self._robot._mass_properties()

    def reset(self, terms, meas) -> None:
        """Back to the prior (the nominal model), written into the model."""
        if self._robot is None:
            raise TwmmInputError("estimator: bind(robot) before reset")
        self._clear()
        self._v_prev[:] = self._rates(meas)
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

    # ------------------------------------------------------------------ per tick
    def update(self, qr: np.ndarray, vr: np.ndarray, signals: EstimatorInput) -> bool:
        """Every ``period`` ticks, when the robot is quasi-static: one least-squares update;
        True when a new estimate was written into the model."""
        self._tick += 1
        if self._tick < self.config.period:
            return False
        self._tick = 0
        return self._update(qr, vr, signals)

    def _update(self, qr: np.ndarray, vr: np.ndarray, signals: EstimatorInput) -> bool:
        """One update (the gates, then the least squares) at the window's end."""
        c = self.config
        inv_T = 1.0 / (c.period * self.dt)
        self._ar_prev[:] = self._ar
        quiet = _gate(vr, self._v_prev, self._ar, inv_T, self._gate_lever(), c.max_rate,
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
    def log(self) -> dict[str, float]:
        """The applied values (link_dm_k [kg], payload_mass [kg], payload_moment [kg m],
        body_dsx, body_dsz [kg m], link_ds_k [kg m], k < n), payload_offset (m d / m [m]),
        the covariance diagonal (``*_var``), inertial_converged (1/0), inertial_residual
        [N m], inertial_rejected."""
        n, a, P = self._robot.n_arm, self.applied, self.P
        out = {}
        names = [f"link{k + 1}_dm" for k in range(n)]
        names += ["payload_mass", "payload_moment", "body_dsx", "body_dsz"]
        names += self._moment_names
        for i, name in enumerate(names):
            out[name] = float(a[i])
            out[name + "_var"] = float(P[i, i])
        out["payload_offset"] = self.payload_offset()
        out["inertial_converged"] = 1.0 if self.converged else 0.0
        out["inertial_residual"] = self.residual
        out["inertial_rejected"] = float(self.rejected)
        return out
