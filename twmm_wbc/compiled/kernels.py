"""The 3D controller's own small kernels, which its compiled tick and its general path share.

The measurement into the chart, the rates and the sagittal (planar) state; the inverse
dynamics' feed-forward of the arm; the velocity loop's slow coordinates (the reduced dynamics
in the planar coordinates are :func:`~twmm_wbc.robot.sagittal.sagittal_dynamics`, beside the
sagittal view). None of them knows the compiled tick's buffer (:mod:`twmm_wbc.compiled.tick`).
"""

from __future__ import annotations

import math

import numpy as np

from .jit import kernel

#: The x and z rows of the arm CoG: its sagittal projection, which the pitch model reads.
XZ = np.array([0, 2], dtype=np.int64)


@kernel
def load_planar(c, nu, R, qr, vr, q):
    """The sagittal (planar) reduced state (theta_w, q0, arm) and rates, and the task's
    angles (q0, arm), from the chart and rates; False if any value is not finite."""
    ok = True
    for i in range(c.shape[0]):
        ok = ok and math.isfinite(c[i])
    for i in range(nu.shape[0]):
        ok = ok and math.isfinite(nu[i])
    qr[0] = 0.5 * (c[4] + c[5])
    qr[1] = c[3]
    vr[0] = nu[0] / R
    vr[1] = nu[2]
    q[0] = c[3]
    for k in range(c.shape[0] - 6):
        qr[2 + k] = c[6 + k]
        vr[2 + k] = nu[3 + k]
        q[1 + k] = c[6 + k]
    return ok


@kernel(inline=True)
def load_measurement(x, y, psi, q0, theta_r, theta_l, q_arm, v, dpsi, dq0, dq_arm, R, c, nu, qr,
                     vr, q):  # fmt: skip
    """The chart c and rates nu of a measurement's fields, then :func:`load_planar` (the
    sagittal state and the task's angles); False if any value is not finite."""
    c[0] = x
    c[1] = y
    c[2] = psi
    c[3] = q0
    c[4] = theta_r
    c[5] = theta_l
    nu[0] = v
    nu[1] = dpsi
    nu[2] = dq0
    for k in range(q_arm.shape[0]):
        c[6 + k] = q_arm[k]
        nu[3 + k] = dq_arm[k]
    return load_planar(c, nu, R, qr, vr, q)


@kernel
def id_feedforward(M, h, dv, dw, ddq0, ddq_arm, nominal, ddnu, out):
    """The arm rows of the 3D inverse dynamics at the predicted accelerations
    ddnu = (dv, dw, ddq0, ddq_arm), less the joint DOB's nominal part: the feed-forward the
    DOB then corrects [N m]."""
    ddnu[0] = dv
    ddnu[1] = dw
    ddnu[2] = ddq0
    n = ddq_arm.shape[0]
    for k in range(n):
        ddnu[3 + k] = ddq_arm[k]
    for i in range(n):
        acc = h[3 + i] - nominal[i] * ddq_arm[i]
        for j in range(ddnu.shape[0]):
            acc += M[3 + i, j] * ddnu[j]
        out[i] = acc


@kernel
def slow_coordinates(R, L, s0, c, nu, lean, dlean):
    """The velocity loop's path length and speed [m, m/s] (see the 3D controller's
    ``_slow``) from the chart ``c``, rates ``nu``, the lever L [m], the path length at reset
    s0 [m], the lean the speed reference asks [rad] (the loop's state[LEAN_FF]) and the
    planned pitch rate dlean [rad/s] (the equilibrium follower's): s + L (q0 - lean) and
    v + L (dq0 - dlean)."""
    s = R * 0.5 * (c[4] + c[5]) + L * (c[3] - lean) - s0
    return s, nu[0] + L * (nu[2] - dlean)


__all__ = [
    "XZ",
    "id_feedforward",
    "load_measurement",
    "load_planar",
    "slow_coordinates",
]
