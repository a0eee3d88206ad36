"""The end-effector task in 3D: its position and orientation, below the CoG task, in the CoG
task's null space.

Priority by the recursive null-space projection: with the CoG task's solution q_ddot_1 (its own
null-space term, the posture, inside it) and its W-weighted projector P1 = I - J1+ J1,

    q_ddot = q_ddot_1 + (J2 P1)+ (b2 - J2 q_ddot_1)

with (J2 P1)+ = W^-1 (J2 P1)^T (J2 P1 W^-1 (J2 P1)^T + lambda^2 I)^-1 and
b2 = a_ref - J2_dot q_dot. The correction lies in the range of P1 W^-1, so J1 q_ddot is the
CoG task's exactly: the end effector never moves the CoG off its target, and when the two
conflict (or the arm has too few joints for both) the end effector gives. Chosen over a
weighted QP: a strict priority with the CoG task's closed form kept (no solver in the tick),
two small closed-form solves (the CoG task's m1 x m1 inverse by its adjugate, the 3 x 3 by
Cholesky), and the posture stays the lowest task, the part of q_ddot_1 neither task uses.

The target (:meth:`EETask.set_target`) is a point in the world frame or the vehicle frame (or a
:class:`~twmm_wbc.trajectory.Trajectory` of points, read at the time given). A
world point is brought into the vehicle frame every tick with the frame's motion: its
velocity relative to the turning frame, -(v, 0, 0) - w x p, and its acceleration with the
frame's (dv, v w, 0), the Coriolis and centrifugal terms and dw x p.

An orientation (``set_target(..., orientation=...)``: a rotation matrix or a quaternion
(w, x, y, z), in the same frame as the point) adds the three angular rows of the end effector's
Jacobian to the same level as the position's, one damped least-squares solve of six rows in the
CoG task's null space, the angular rows scaled by sqrt(``w_rot``). One level, not a third one
below the position: the solve stays the one closed form (the 6 x 6 by Cholesky), and where the
arm has the joints for both (a roll about the tool axis, a wrist) both are met exactly; where it
has not, ``w_rot`` says how much orientation is worth against position (the default 1: 1 rad/s^2
against 1 m/s^2). The orientation error is the rotation vector log(R_target R^T) in the vehicle
frame's axes; its reference acceleration alpha_t + kv_rot (omega_t - omega) + kp_rot e. A world
orientation is seen from the vehicle frame as Rz(psi)^T R_target, its angular velocity relative
to the turning frame Rz^T Omega - w z and its acceleration Rz^T Omega_dot - w z x Rz^T Omega -
dw z. Without an orientation the task is the position's alone, the tick unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import TwmmInputError
from .jit import kernel
from .rotations import as_rotation, rotation_log
from .trajectory import Trajectory
from .validation import as_vector, non_negative, one_of, positive_fields

#: Frames a target can be given in.
FRAMES = ("world", "vehicle")


@dataclass(frozen=True)
class EETaskGains:
    """Parameters of the end-effector task.

    Attributes:
        kp [1/s^2], kv [1/s]: the position PD in the vehicle frame.
        damping [m/s^2]: lambda of the damped inverse (near the arm's reach, a singular
            J2 P1 gives a bounded, not an infinite, acceleration).
        kp_rot [1/s^2], kv_rot [1/s]: the orientation PD (with an orientation target).
        w_rot [m^2/rad^2]: the orientation rows' weight against the position rows' (1) in
            the one damped least-squares solve (module docstring).
    """

    kp: float = 400.0
    kv: float = 40.0
    damping: float = 0.05
    kp_rot: float = 400.0
    kv_rot: float = 40.0
    w_rot: float = 1.0

    def __post_init__(self) -> None:
        positive_fields(self, "kp", "kv", "kp_rot", "kv_rot", "w_rot")
        non_negative("damping", self.damping)


@kernel
def symmetric_inverse(A, out):
    """The inverse of a symmetric 2 x 2 or 3 x 3 ``A`` by its adjugate; returns det(A)."""
    if A.shape[0] == 2:
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[0, 1]
        out[0, 0] = A[1, 1] / det
        out[1, 1] = A[0, 0] / det
        out[0, 1] = out[1, 0] = -A[0, 1] / det
        return det
    a, b, c = A[0, 0], A[0, 1], A[0, 2]
    d, e, f = A[1, 1], A[1, 2], A[2, 2]
    c00 = d * f - e * e
    c01 = c * e - b * f
    c02 = b * e - c * d
    det = a * c00 + b * c01 + c * c02
    out[0, 0] = c00 / det
    out[0, 1] = out[1, 0] = c01 / det
    out[0, 2] = out[2, 0] = c02 / det
    out[1, 1] = (a * f - c * c) / det
    out[1, 2] = out[2, 1] = (b * c - a * e) / det
    out[2, 2] = (a * d - b * b) / det
    return det


@kernel
def cholesky_solve(A, r, L, y):
    """Solve A y = r for a symmetric positive definite A (m <= 6) by Cholesky into ``y``
    (``L`` is work space); False if A is not positive definite."""
    m = A.shape[0]
    for i in range(m):
        for j in range(i + 1):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if not s > 0.0:
                    return False
                L[i, i] = math.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    for i in range(m):  # L z = r
        s = r[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    for i in range(m - 1, -1, -1):  # L^T y = z
        s = y[i]
        for k in range(i + 1, m):
            s -= L[k, i] * y[k]
        y[i] = s / L[i, i]
    return True


@kernel
def prioritized_correction(J1, w_inv, J2, b2, qdd1, damping, A1, A1inv, C, D, J2P1, A2, L, r,
                           y, out):  # fmt: skip
    """out = qdd1 + (J2 P1)+ (b2 - J2 qdd1) (module docstring), the work arrays sized
    A1, A1inv (m1 x m1), C, D (m2 x m1), J2P1 (m2 x n1), A2, L (m2 x m2), r, y (m2).
    Returns False (``out`` = qdd1) if the CoG rows or the damped J2 P1 are singular."""
    m1, n1 = J1.shape
    m2 = J2.shape[0]
    for i in range(m1):
        for j in range(m1):
            s = 0.0
            for k in range(n1):
                s += J1[i, k] * w_inv[k] * J1[j, k]
            A1[i, j] = s
    det = symmetric_inverse(A1, A1inv)
    for k in range(n1):
        out[k] = qdd1[k]
    if not abs(det) > 0.0 or not math.isfinite(det):
        return False
    for i in range(m2):  # C = J2 W^-1 J1^T
        for j in range(m1):
            s = 0.0
            for k in range(n1):
                s += J2[i, k] * w_inv[k] * J1[j, k]
            C[i, j] = s
    for i in range(m2):  # D = C A1^-1, then J2 P1 = J2 - D J1
        for j in range(m1):
            t = 0.0
            for p in range(m1):
                t += C[i, p] * A1inv[p, j]
            D[i, j] = t
        for k in range(n1):
            s = J2[i, k]
            for j in range(m1):
                s -= D[i, j] * J1[j, k]
            J2P1[i, k] = s
    lam2 = damping * damping
    for i in range(m2):
        for j in range(i + 1):
            s = 0.0
            for k in range(n1):
                s += J2P1[i, k] * w_inv[k] * J2P1[j, k]
            A2[i, j] = s
            A2[j, i] = s
        A2[i, i] += lam2
        s = b2[i]
        for k in range(n1):
            s -= J2[i, k] * qdd1[k]
        r[i] = s
    if not cholesky_solve(A2, r, L, y):
        return False
    for k in range(n1):
        s = 0.0
        for i in range(m2):
            s += J2P1[i, k] * y[i]
        out[k] = qdd1[k] + w_inv[k] * s
    return True


@kernel
def ee_reference(kp, kv, world, c, nu, R, dv, dw, target, pos, J, dJdq, dq, err, b2):
    """The end effector's b2 = a_ref - J2_dot q_dot [m/s^2] (rows 0-2 of J and dJdq) in the
    vehicle frame, and the position error ``err`` [m].

    Args:
        world: whether ``target`` = (position, velocity, acceleration) is in the world frame
            (else in the vehicle frame); c, nu: the chart and rates; R: the axle's height
            [m] (the vehicle frame's origin); dv [m/s^2], dw
            [rad/s^2]: the frame's accelerations (the last tick's references); pos: the
            origin in the vehicle frame; dq: rates over (q0, arm)."""
    cp = math.cos(c[2])
    sp = math.sin(c[2])
    v = nu[0]
    w = nu[1]
    if world:
        d0 = target[0] - c[0]
        d1 = target[1] - c[1]
        p0 = cp * d0 + sp * d1
        p1 = -sp * d0 + cp * d1
        p2 = target[2] - R
        u0 = cp * target[3] + sp * target[4]
        u1 = -sp * target[3] + cp * target[4]
        # the relative velocity in the turning frame: Rv^T (p_dot - base) - w x p
        r0 = u0 - v + w * p1
        r1 = u1 - w * p0
        r2 = target[5]
        g0 = cp * target[6] + sp * target[7]
        g1 = -sp * target[6] + cp * target[7]
        # relative acceleration: Rv^T (p_ddot - base_ddot) - 2 w x p_rel' - w x (w x p) - dw x p
        a0 = g0 - dv + 2.0 * w * r1 + w * w * p0 + dw * p1
        a1 = g1 - v * w - 2.0 * w * r0 + w * w * p1 - dw * p0
        a2 = target[8]
    else:
        p0, p1, p2 = target[0], target[1], target[2]
        r0, r1, r2 = target[3], target[4], target[5]
        a0, a1, a2 = target[6], target[7], target[8]
    pt = (p0, p1, p2)
    vt = (r0, r1, r2)
    at = (a0, a1, a2)
    for i in range(3):
        vel = 0.0
        for k in range(J.shape[1]):
            vel += J[i, k] * dq[k]
        err[i] = pt[i] - pos[i]
        b2[i] = at[i] + kv * (vt[i] - vel) + kp * err[i] - dJdq[i]


@kernel
def correction_work(work, m1, n1, m2):
    """:func:`prioritized_correction`'s work arrays as views of the packed ``work``: A1,
    A1inv (m1 x m1), C, D (m2 x m1), J2P1 (m2 x n1), A2, L (m2 x m2), r, y (m2), and where
    they end (a caller's own arrays follow)."""
    k1, k2 = m1 * m1, m2 * m1
    A1 = work[0:k1].reshape((m1, m1))
    A1inv = work[k1 : 2 * k1].reshape((m1, m1))
    C = work[2 * k1 : 2 * k1 + k2].reshape((m2, m1))
    D = work[2 * k1 + k2 : 2 * k1 + 2 * k2].reshape((m2, m1))
    p = 2 * k1 + 2 * k2
    J2P1 = work[p : p + m2 * n1].reshape((m2, n1))
    p += m2 * n1
    q = m2 * m2
    A2 = work[p : p + q].reshape((m2, m2))
    L = work[p + q : p + 2 * q].reshape((m2, m2))
    r = work[p + 2 * q : p + 2 * q + m2]
    y = work[p + 2 * q + m2 : p + 2 * q + 2 * m2]
    return A1, A1inv, C, D, J2P1, A2, L, r, y, p + 2 * q + 2 * m2


@kernel
def ee_tick(kp, kv, world, c, nu, R, dv, dw, target, pos, J, dJdq, dq, err, b2, J1, w_inv, qdd1,
            damping, work, out):  # fmt: skip
    """One tick of the task in one call: :func:`ee_reference` (J, dJdq: the end effector's 6
    rows; the position's are used) and :func:`prioritized_correction` with its work arrays
    packed in ``work`` (:func:`correction_work`'s layout). Returns its flag."""
    ee_reference(kp, kv, world, c, nu, R, dv, dw, target, pos, J, dJdq, dq, err, b2)
    m1, n1 = J1.shape
    A1, A1inv, C, D, J2P1, A2, L, r, y, _ = correction_work(work, m1, n1, 3)
    return prioritized_correction(J1, w_inv, J[:3], b2, qdd1, damping, A1, A1inv, C, D, J2P1,
                                  A2, L, r, y, out)  # fmt: skip


@kernel
def ee_rot_reference(kp, kv, world, c, nu, dw, rtarget, wtarget, rot, J, dJdq, dq, E, err, b2):
    """The orientation rows' b2 = alpha_ref - J_dot q_dot [rad/s^2] (rows 3-5 of J and dJdq)
    in the vehicle frame, and the rotation error ``err`` = log(R_t R^T) [rad].

    Args:
        world: whether the target rotation ``rtarget`` (3 x 3) and ``wtarget`` = (angular
            velocity [rad/s], acceleration [rad/s^2]) are in the world frame (else the
            vehicle frame's); c, nu: the chart and rates; dw [rad/s^2]: the frame's yaw
            acceleration; rot: the end effector's rotation in the vehicle frame; dq: rates
            over (q0, arm); E: 3 x 3 work space."""
    cp = math.cos(c[2])
    sp = math.sin(c[2])
    w = nu[1]
    if world:  # Rz(psi)^T R_t, and the rates relative to the turning frame (module docstring)
        u0 = cp * wtarget[0] + sp * wtarget[1]
        u1 = -sp * wtarget[0] + cp * wtarget[1]
        u2 = wtarget[2]
        g0 = cp * wtarget[3] + sp * wtarget[4]
        g1 = -sp * wtarget[3] + cp * wtarget[4]
        wt = (u0, u1, u2 - w)
        at = (g0 + w * u1, g1 - w * u0, wtarget[5] - dw)
    else:
        wt = (wtarget[0], wtarget[1], wtarget[2])
        at = (wtarget[3], wtarget[4], wtarget[5])
    for i in range(3):  # E = Rv^T R_t R^T
        for j in range(3):
            s = 0.0
            for k in range(3):
                if world and i < 2:
                    t = (cp * rtarget[0, k] + sp * rtarget[1, k] if i == 0
                         else -sp * rtarget[0, k] + cp * rtarget[1, k])  # fmt: skip
                else:
                    t = rtarget[i, k]
                s += t * rot[j, k]
            E[i, j] = s
    rotation_log(E, err)
    for i in range(3):
        vel = 0.0
        for k in range(J.shape[1]):
            vel += J[3 + i, k] * dq[k]
        b2[3 + i] = at[i] + kv * (wt[i] - vel) + kp * err[i] - dJdq[3 + i]


@kernel
def ee_pose_tick(gains, world, c, nu, R, dv, dw, target, rtarget, wtarget, pos, rot, J, dJdq,
                 dq, err, err_rot, b2, J1, w_inv, qdd1, work, out):  # fmt: skip
    """One tick of the pose task: the position's and the orientation's references and
    :func:`prioritized_correction` on the six rows, the angular ones scaled by sqrt(w_rot).

    Args:
        gains: (kp, kv, kp_rot, kv_rot, w_rot, damping); the others as
            :func:`ee_reference` and :func:`ee_rot_reference`; ``work`` packs the work arrays
            (:func:`correction_work`'s, then J2 (6 x n1) and E (3 x 3)). Returns the solve's
            flag."""
    ee_reference(gains[0], gains[1], world, c, nu, R, dv, dw, target, pos, J, dJdq, dq, err, b2)
    m1, n1 = J1.shape
    A1, A1inv, C, D, J2P1, A2, L, r, y, p = correction_work(work, m1, n1, 6)
    J2 = work[p : p + 6 * n1].reshape((6, n1))
    E = work[p + 6 * n1 : p + 6 * n1 + 9].reshape((3, 3))
    ee_rot_reference(gains[2], gains[3], world, c, nu, dw, rtarget, wtarget, rot, J, dJdq, dq,
                     E, err_rot, b2)  # fmt: skip
    sw = math.sqrt(gains[4])
    for i in range(6):
        f = 1.0 if i < 3 else sw
        for k in range(n1):
            J2[i, k] = f * J[i, k]
        b2[i] *= f
    return prioritized_correction(J1, w_inv, J2, b2, qdd1, gains[5], A1, A1inv, C, D, J2P1, A2,
                                  L, r, y, out)  # fmt: skip


class EETask:
    """The end-effector pose task: a position, and optionally an orientation (module docstring).

    Args:
        n_arm: arm joints; m1: the CoG task's rows; gains: parameters.
    """

    def __init__(self, n_arm: int, m1: int, gains: EETaskGains | None = None):
        self.gains = g = gains or EETaskGains()
        n1 = 1 + n_arm
        self._target = np.zeros(9)
        self.world = True
        self.active = False
        self.err = np.zeros(3)
        self._b2 = np.zeros(3)
        # the orientation: its target rotation and (angular velocity, acceleration), the error
        self.oriented = False
        self._rtarget = np.eye(3)
        self._wtarget = np.zeros(6)
        self.err_rot = np.zeros(3)
        self._b6 = np.zeros(6)
        self._gains6 = np.array([g.kp, g.kv, g.kp_rot, g.kv_rot, g.w_rot, g.damping])
        # ee_pose_tick's work arrays: A1, A1inv (m1 x m1), C, D (6 x m1), J2P1 (6 x n1), A2,
        # L (6 x 6), r, y (6), then J2 (6 x n1), E (3 x 3)
        self._work6 = np.zeros(2 * m1 * m1 + 12 * m1 + 12 * n1 + 93)
        # prioritized_correction's work arrays, packed (ee_tick): A1, A1inv (m1 x m1), C, D
        # (3 x m1), J2P1 (3 x n1), A2, L (3 x 3), r, y (3)
        self._work = np.zeros(2 * m1 * m1 + 6 * m1 + 3 * n1 + 24)
        self._out = np.zeros(n1)
        self.ok = True
        self._kp, self._kv, self._damping = g.kp, g.kv, g.damping

    def set_target(self, position, velocity=None, acceleration=None,
                   frame: str = "world", t: float | None = None, *, orientation=None,
                   angular_velocity=None, angular_acceleration=None) -> None:  # fmt: skip
        """Hold the end effector's origin at ``position`` [m] (with its ``velocity`` [m/s]
        and ``acceleration`` [m/s^2], None = 0) in the ``frame`` "world" or "vehicle", and
        with an ``orientation`` its frame's rotation too (None: position only, as before).

        Args:
            position: the point [m], or a 3-vector :class:`~twmm_wbc.trajectory.Trajectory`
                [m] whose position, velocity and acceleration at ``t`` are the target
                (``velocity`` and ``acceleration`` then None).
            velocity, acceleration: the point's rates [m/s, m/s^2] (None = 0).
            frame: "world" or "vehicle".
            t: the time [s] at which a trajectory is read (only with a trajectory).
            orientation: the end-effector frame's rotation in ``frame``: a 3 x 3 rotation
                matrix or a unit quaternion (w, x, y, z); None = no orientation rows.
            angular_velocity, angular_acceleration: its rates [rad/s, rad/s^2] in ``frame``'s
                axes (None = 0; only with an orientation).

        Raises:
            TwmmInputError: a bad frame, vector, rotation, a trajectory without ``t`` (or with
                rates), or angular rates without an orientation.
        """
        one_of("frame", frame, FRAMES)
        if isinstance(position, Trajectory):
            if t is None or velocity is not None or acceleration is not None:
                raise TwmmInputError(
                    "t: a Trajectory target is read at the time t [s] (set_target(traj, "
                    "t=...)), and gives its own velocity and acceleration (leave them None)"
                )
            position, velocity, acceleration = position.at(t)
        elif t is not None:
            raise TwmmInputError("t: only a Trajectory target is read at a time; got a point")
        p = as_vector("position", position, 3)
        vel = 0.0 if velocity is None else as_vector("velocity", velocity, 3)
        acc = 0.0 if acceleration is None else as_vector("acceleration", acceleration, 3)
        self._set_orientation(orientation, angular_velocity, angular_acceleration)
        tgt = self._target
        tgt[0:3], tgt[3:6], tgt[6:9] = p, vel, acc
        self.world = frame == "world"
        self.active = True

    def _set_orientation(self, orientation, angular_velocity, angular_acceleration) -> None:
        """The orientation part of :meth:`set_target` (checked before anything is kept)."""
        if orientation is None:
            if angular_velocity is not None or angular_acceleration is not None:
                raise TwmmInputError("orientation: angular_velocity and angular_acceleration "
                                     "need an orientation target")  # fmt: skip
            self.oriented = False
            self.err_rot[:] = 0.0
            return
        rot = as_rotation("orientation", orientation)
        zero = np.zeros(3)
        wv = (
            zero if angular_velocity is None else as_vector("angular_velocity", angular_velocity, 3)
        )
        wa = (zero if angular_acceleration is None
              else as_vector("angular_acceleration", angular_acceleration, 3))  # fmt: skip
        self._wtarget[0:3], self._wtarget[3:6] = wv, wa
        self._rtarget[:] = rot
        self.oriented = True

    def clear_target(self) -> None:
        """Stop the task (the arm's null space goes back to the posture)."""
        self.active = False
        self.oriented = False
        self.err[:] = 0.0
        self.err_rot[:] = 0.0

    @property
    def target(self) -> np.ndarray:
        """(position, velocity, acceleration) of the target (a copy)."""
        return self._target.copy()

    @property
    def orientation(self) -> np.ndarray | None:
        """The target rotation matrix (a copy; None without an orientation target)."""
        return self._rtarget.copy() if self.oriented else None

    def step(self, terms, c, nu, dq, dv, dw, J1, w_inv, qdd1) -> np.ndarray:
        """The accelerations over (q0, arm) with the task below the CoG task's (a buffer).

        Args:
            terms: the tick's :class:`~twmm_wbc.spatial_terms.SpatialTerms` (with the end
                effector); c, nu: chart and rates; dq: rates over (q0, arm); dv, dw: the
                frame's accelerations [m/s^2, rad/s^2]; J1, w_inv, qdd1: the CoG task's rows,
                weights and solution.
        """
        if self.oriented:
            self.ok = ee_pose_tick(self._gains6, self.world, c, nu, terms.robot.R, dv, dw,
                                   self._target, self._rtarget, self._wtarget, terms.ee_pos,
                                   terms.ee_rot, terms.ee_J, terms.ee_dJdq, dq, self.err,
                                   self.err_rot, self._b6, J1, w_inv, qdd1, self._work6,
                                   self._out)  # fmt: skip
            return self._out
        self.ok = ee_tick(self._kp, self._kv, self.world, c, nu, terms.robot.R, dv, dw,
                          self._target, terms.ee_pos, terms.ee_J, terms.ee_dJdq, dq, self.err,
                          self._b2, J1, w_inv, qdd1, self._damping, self._work,
                          self._out)  # fmt: skip
        return self._out

    def log(self) -> dict[str, float]:
        """The position error [m] and the orientation error's angle [rad] of the last tick
        (0 without a target, or without an orientation)."""
        e, r = self.err, self.err_rot
        return {"ee_err": float(math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2)),
                "ee_ex": float(e[0]), "ee_ey": float(e[1]), "ee_ez": float(e[2]),
                "ee_rot_err": float(math.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2))}  # fmt: skip


__all__ = ["EETask", "EETaskGains", "ee_pose_tick", "ee_rot_reference", "prioritized_correction"]
