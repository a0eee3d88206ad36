"""The motors: torque limits, and the generalized torque the motor torques give.

A formulation of the dynamics (:mod:`.dynamics`) says where the motor torques enter its torque
vector: the wheel motor torque ``tau_w`` as ``tau0[w_idx[k]] += w_gain[k] tau_w``, the arm
torques as ``tau0[arm_idx[k]] = tau_arm[k]``. Friction is not part of ``tau0``: it depends on
the rates and is added at each integrator stage.
"""

from __future__ import annotations

import math

from twmm_wbc.compiled.jit import kernel


@kernel
def _torque0(tau_w, tau_arm, w_idx, w_gain, arm_idx, tau0):
    """The torque vector without friction: tau0[w_idx[k]] = w_gain[k] tau_w, tau0[arm] = tau_arm."""
    for i in range(tau0.shape[0]):
        tau0[i] = 0.0
    for k in range(w_idx.shape[0]):
        tau0[w_idx[k]] += w_gain[k] * tau_w
    for k in range(arm_idx.shape[0]):
        tau0[arm_idx[k]] = tau_arm[k]


@kernel
def saturate(tau_w, tau_arm, wheel_limit, arm_effort, limit, out_arm, sat_arm, w_idx, w_gain,
             arm_idx, tau0):  # fmt: skip
    """Clip the torques at the actuator limits (when ``limit``) and fill the plant's torque
    vector without friction.

    Args:
        tau_w: wheel motor torque, both wheels together [N m].
        tau_arm: arm joint torques [N m].
        wheel_limit: the wheel motor's limit [N m]; arm_effort: the arm joints' limits [N m].
        limit: clip at the limits (False: only fill ``tau0``).
        out_arm: receives the arm torques applied [N m]; sat_arm: which of them were clipped.
        w_idx, w_gain, arm_idx: where the torques enter ``tau0`` (module docstring).
        tau0: receives the generalized torque without friction [N, N m].

    Returns:
        (tau_w applied [N m], wheel clipped, any arm clipped, all torques finite).
    """
    finite = math.isfinite(tau_w)
    any_arm = False
    for i in range(tau_arm.shape[0]):
        t = tau_arm[i]
        finite = finite and math.isfinite(t)
        lim = arm_effort[i]
        s = limit and abs(t) > lim
        sat_arm[i] = s
        any_arm = any_arm or s
        out_arm[i] = (lim if t > 0 else -lim) if s else t
    sat_w = limit and abs(tau_w) > wheel_limit
    if sat_w:
        tau_w = wheel_limit if tau_w > 0 else -wheel_limit
    _torque0(tau_w, out_arm, w_idx, w_gain, arm_idx, tau0)
    return tau_w, sat_w, any_arm, finite
