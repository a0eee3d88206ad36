"""The heading loop: the yaw acceleration reference of the rotational wheel channel (eq. 5-6).

A reference model moves the yaw rate w_ref towards the command w (at most ``max_yaw_accel``)
and integrates the heading psi_ref; the yaw acceleration reference is

    dw_ref = dw_model + k_w (w_ref - dpsi) + k_psi wrap(psi_ref - psi) + k_i integral(...)

which the rotational channel of :class:`~twmm_wbc.control.observers.WheelDOB` turns into the
differential wheel torque. With w = 0 the loop holds the heading (station keeping). A limit
``w_max`` (the lateral margin, :mod:`twmm_wbc.control.lateral`) caps what the reference model
follows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..compiled.jit import kernel
from ..compiled.packed import KeptArrays, kept_arrays, state_field
from ..validation import positive_fields

#: Indices of the loop's state array (:attr:`YawLoop.state`): the reference's yaw rate
#: [rad/s] and heading [rad], the reference model's acceleration [rad/s^2], the heading
#: error's integral [rad s].
W_REF, PSI_REF, DW_MODEL, INTEGRAL = range(4)


@dataclass(frozen=True)
class YawGains:
    """Gains of the heading loop.

    Attributes:
        k_w [1/s]: yaw-rate error gain; k_psi [1/s^2]: heading error gain;
        k_i [1/s^3]: heading error integral; max_yaw_accel [rad/s^2]: the reference model's
        yaw acceleration bound.
    """

    k_w: float = 20.0
    k_psi: float = 100.0
    k_i: float = 50.0
    max_yaw_accel: float = 10.0

    def __post_init__(self) -> None:
        positive_fields(self, "k_w", "k_psi", "k_i", "max_yaw_accel")


@kernel
def wrap_angle(a: float) -> float:
    """``a`` [rad] into [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@kernel
def yaw_tick(k_w, k_psi, k_i, max_yaw_accel, dt, w_ref, psi_ref, integral, psi, dpsi, w_cmd,
             w_max):  # fmt: skip
    """One tick of the heading loop (module docstring) from its state (w_ref [rad/s],
    psi_ref [rad], the heading error's integral [rad s]). Returns the new (w_ref, psi_ref,
    dw_model, integral) and the yaw acceleration reference [rad/s^2]."""
    target = max(-w_max, min(w_max, w_cmd))
    step = max_yaw_accel * dt
    dw = max(-step, min(step, target - w_ref))
    dw_model = dw / dt
    w_ref += dw
    psi_ref += w_ref * dt
    e_psi = wrap_angle(psi_ref - psi)
    integral += e_psi * dt
    out = dw_model + k_w * (w_ref - dpsi) + k_psi * e_psi + k_i * integral
    return w_ref, psi_ref, dw_model, integral, out


@kernel(inline=True)
def yaw_update(g, st, psi, dpsi, w_cmd, w_max):
    """:func:`yaw_tick` with the gains and sample time ``g`` = (k_w, k_psi, k_i,
    max_yaw_accel, dt) on the state ``st`` (in place). Returns the yaw acceleration
    reference [rad/s^2]."""
    w_ref, psi_ref, dw_model, integral, out = yaw_tick(
        g[0], g[1], g[2], g[3], g[4], st[W_REF], st[PSI_REF], st[INTEGRAL], psi, dpsi, w_cmd,
        w_max)  # fmt: skip
    st[W_REF] = w_ref
    st[PSI_REF] = psi_ref
    st[DW_MODEL] = dw_model
    st[INTEGRAL] = integral
    return out


class YawLoop(KeptArrays):
    """The heading loop (module docstring).

    Args:
        gains: loop gains; dt: sample time [s].
    """

    #: the arrays a compiled tick keeps in its buffer
    # (:class:`~twmm_wbc.compiled.packed.KeptArrays`)
    KEPT = kept_arrays(params="params", state="state")

    def __init__(self, gains: YawGains, dt: float):
        self.gains = gains
        self.dt = dt
        #: the loop's state (indices :data:`W_REF` ... :data:`INTEGRAL`), updated in place
        self.state = np.zeros(4)
        #: (k_w, k_psi, k_i, max_yaw_accel, dt) as the compiled tick reads them
        self.params = np.array([gains.k_w, gains.k_psi, gains.k_i, gains.max_yaw_accel, dt])

    w_ref = state_field(W_REF, "The reference's yaw rate [rad/s].")
    psi_ref = state_field(PSI_REF, "The reference's heading [rad].")
    dw_model = state_field(DW_MODEL, "The reference model's yaw acceleration [rad/s^2].")
    _int = state_field(INTEGRAL, "The heading error's integral [rad s].")

    def reset(self, psi: float, dpsi: float) -> None:
        """Start at the heading psi [rad] and yaw rate dpsi [rad/s]."""
        self.psi_ref = psi
        self.w_ref = dpsi
        self.dw_model = 0.0
        self._int = 0.0

    def yaw_acceleration(self, psi: float, dpsi: float, w_cmd: float, w_max: float) -> float:
        """One tick towards the yaw rate ``w_cmd`` [rad/s], capped at +-``w_max``, at the
        measured heading psi [rad] and rate dpsi [rad/s]: the yaw acceleration reference
        [rad/s^2]."""
        return yaw_update(self.params, self.state, float(psi), float(dpsi), float(w_cmd),
                          float(w_max))  # fmt: skip
