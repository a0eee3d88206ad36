"""The end-effector task's compiled kernels: its reference accelerations and the correction.

The law is :mod:`twmm_wbc.control.ee_task`'s (the correction (J2 P1)+ (b2 - J2 q_ddot_1) in the CoG
task's null space); here are its closed-form solves on preallocated work arrays (the CoG
task's m1 x m1 inverse by its adjugate, the 3 x 3 or 6 x 6 by Cholesky), the reference
accelerations of the position (a world target seen from the moving vehicle frame) and of the
orientation (the rotation vector of the error), and one call per tick (:func:`ee_tick`,
:func:`ee_pose_tick`).
"""

from __future__ import annotations

import math

from ..control.rotations import rotation_log
from .jit import kernel


@kernel
def cholesky(A, L):
    """L L^T = A (L lower, A's size) for a symmetric A; False if A is not positive definite."""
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
    return True


@kernel
def cholesky_back(L, r, y):
    """Solve L L^T y = r into ``y`` with :func:`cholesky`'s ``L``."""
    m = L.shape[0]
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


@kernel
def packed_correction(J1, w_inv, J2, m2, b2, qdd1, damping, work, out):
    """out = qdd1 + (J2 P1)+ (b2 - J2 qdd1) (module docstring) on the first ``m2`` rows of
    ``J2``, its work arrays packed in ``work`` and read there by their offsets (no view of each:
    each would cost the tick a reference count): A1, A1inv (m1 x m1), C, D (m2 x m1), J2P1
    (m2 x n1), A2, L (m2 x m2), r, y (m2), in that order, then a caller's own arrays. A1's
    inverse by its adjugate (m1 = 2 or 3), the damped A2 by Cholesky (:func:`cholesky`'s
    arithmetic, on the packed entries). Returns False (``out`` = qdd1) if the CoG rows or the
    damped J2 P1 are singular."""
    m1, n1 = J1.shape
    k1, k2 = m1 * m1, m2 * m1
    a1, a1i, oc, od = 0, k1, 2 * k1, 2 * k1 + k2
    oj = 2 * k1 + 2 * k2
    oa2 = oj + m2 * n1
    ol = oa2 + m2 * m2
    orr = ol + m2 * m2
    oy = orr + m2
    for i in range(m1):
        for j in range(m1):
            s = 0.0
            for k in range(n1):
                s += J1[i, k] * w_inv[k] * J1[j, k]
            work[a1 + i * m1 + j] = s
    # A1's inverse by its adjugate
    if m1 == 2:
        det = work[a1] * work[a1 + 3] - work[a1 + 1] * work[a1 + 1]
        work[a1i] = work[a1 + 3] / det
        work[a1i + 3] = work[a1] / det
        work[a1i + 1] = work[a1i + 2] = -work[a1 + 1] / det
    else:
        a, b, c = work[a1], work[a1 + 1], work[a1 + 2]
        d, e, f = work[a1 + 4], work[a1 + 5], work[a1 + 8]
        c00 = d * f - e * e
        c01 = c * e - b * f
        c02 = b * e - c * d
        det = a * c00 + b * c01 + c * c02
        work[a1i] = c00 / det
        work[a1i + 1] = work[a1i + 3] = c01 / det
        work[a1i + 2] = work[a1i + 6] = c02 / det
        work[a1i + 4] = (a * f - c * c) / det
        work[a1i + 5] = work[a1i + 7] = (b * c - a * e) / det
        work[a1i + 8] = (a * d - b * b) / det
    for k in range(n1):
        out[k] = qdd1[k]
    if not abs(det) > 0.0 or not math.isfinite(det):
        return False
    for i in range(m2):  # C = J2 W^-1 J1^T
        for j in range(m1):
            s = 0.0
            for k in range(n1):
                s += J2[i, k] * w_inv[k] * J1[j, k]
            work[oc + i * m1 + j] = s
    for i in range(m2):  # D = C A1^-1, then J2 P1 = J2 - D J1
        for j in range(m1):
            t = 0.0
            for p in range(m1):
                t += work[oc + i * m1 + p] * work[a1i + p * m1 + j]
            work[od + i * m1 + j] = t
        for k in range(n1):
            s = J2[i, k]
            for j in range(m1):
                s -= work[od + i * m1 + j] * J1[j, k]
            work[oj + i * n1 + k] = s
    lam2 = damping * damping
    for i in range(m2):
        for j in range(i + 1):
            s = 0.0
            for k in range(n1):
                s += work[oj + i * n1 + k] * w_inv[k] * work[oj + j * n1 + k]
            work[oa2 + i * m2 + j] = s
            work[oa2 + j * m2 + i] = s
        work[oa2 + i * m2 + i] += lam2
        s = b2[i]
        for k in range(n1):
            s -= J2[i, k] * qdd1[k]
        work[orr + i] = s
    # A2 = L L^T, then L L^T y = r (cholesky, cholesky_back)
    for i in range(m2):
        for j in range(i + 1):
            s = work[oa2 + i * m2 + j]
            for k in range(j):
                s -= work[ol + i * m2 + k] * work[ol + j * m2 + k]
            if i == j:
                if not s > 0.0:
                    return False
                work[ol + i * m2 + i] = math.sqrt(s)
            else:
                work[ol + i * m2 + j] = s / work[ol + j * m2 + j]
    for i in range(m2):  # L z = r
        s = work[orr + i]
        for k in range(i):
            s -= work[ol + i * m2 + k] * work[oy + k]
        work[oy + i] = s / work[ol + i * m2 + i]
    for i in range(m2 - 1, -1, -1):  # L^T y = z
        s = work[oy + i]
        for k in range(i + 1, m2):
            s -= work[ol + k * m2 + i] * work[oy + k]
        work[oy + i] = s / work[ol + i * m2 + i]
    for k in range(n1):
        s = 0.0
        for i in range(m2):
            s += work[oj + i * n1 + k] * work[oy + i]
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
def ee_tick(kp, kv, world, c, nu, R, dv, dw, target, pos, J, dJdq, dq, err, b2, J1, w_inv, qdd1,
            damping, work, out):  # fmt: skip
    """One tick of the task in one call: :func:`ee_reference` (J, dJdq: the end effector's 6
    rows; the position's are used) and :func:`packed_correction` on the position's 3 rows with
    its work arrays packed in ``work``. Returns its flag."""
    ee_reference(kp, kv, world, c, nu, R, dv, dw, target, pos, J, dJdq, dq, err, b2)
    return packed_correction(J1, w_inv, J, 3, b2, qdd1, damping, work, out)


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
    :func:`packed_correction` on the six rows, the angular ones scaled by sqrt(w_rot).

    Args:
        gains: (kp, kv, kp_rot, kv_rot, w_rot, damping); the others as
            :func:`ee_reference` and :func:`ee_rot_reference`; ``work`` packs the work arrays
            (:func:`packed_correction`'s, then J2 (6 x n1) and E (3 x 3)). Returns the solve's
            flag."""
    ee_reference(gains[0], gains[1], world, c, nu, R, dv, dw, target, pos, J, dJdq, dq, err, b2)
    m1, n1 = J1.shape
    p = 2 * m1 * m1 + 12 * m1 + 6 * n1 + 84  # where packed_correction's arrays end (m2 = 6)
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
    return packed_correction(J1, w_inv, J2, 6, b2, qdd1, gains[5], work, out)
