"""Velocity mode: an outer loop that turns a base velocity command into the pitch reference.

The paper's eq. 36 feeds back no wheel position or velocity, so after any net lean the base
keeps rolling (docs/paper-notes.md). This loop closes it: a reference model moves v_ref towards
v_cmd with at most ``max_accel`` and integrates x_ref; the desired base acceleration
``a_des = a_ref + kv (v_ref - dx) + kx (x_ref - x) + ki * integral(x_ref - x)`` becomes a lean
``q0_cmd = q0_eq + atan(a_des / g)`` about the static equilibrium q0_eq, smoothed by a
critically damped second-order filter of bandwidth ``omega_f`` that also gives the reference's
rate and acceleration.

Model error (issue 14). A wrong q0_eq (an unknown payload, a CoG task that moves the arm with
the pitch) leans the robot off its true equilibrium by some delta, and the base then
accelerates by about g delta more or less than asked. With ``k_lean > 0`` the loop learns that
lean: delta_hat' = k_lean (a_des - a_meas) / g, a_meas the measured base acceleration low-passed
at ``omega_a``, and the lean commanded is q0_eq + delta_hat + atan(a_des / g) (an integral on
the equilibrium lean). ``k_lean = 0`` is the loop as before.

A moving equilibrium. When q0_eq follows a planned trajectory (a CoG task whose x target moves
with its rate and acceleration), :attr:`VelocityLoop.dq0_eq` and ``ddq0_eq`` carry its rates
and the filter's input gains (2 / omega_f) dq0_eq + ddq0_eq / omega_f^2, the inverse of the
filter on a smooth signal: the reference then follows q0_eq without the filter's lag
(2 / omega_f = 0.13 s by default, a quarter of a period at 0.5 Hz). Both are 0 by default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import TwmmInputError
from .validation import positive_fields


@dataclass(frozen=True)
class VelocityGains:
    """Gains of the velocity-mode outer loop.

    Attributes:
        kx [1/s^2], kv [1/s], ki [1/s^3], omega_f [rad/s], max_lean [rad],
        max_accel [m/s^2].
        k_lean [1/s]: rate of the equilibrium-lean integral (0: none); omega_a [rad/s]:
            low-pass of the measured base acceleration it compares with a_des;
        max_lean_bias [rad]: bound of the learnt lean.
    """

    kx: float = 0.3
    kv: float = 4.0
    ki: float = 0.02
    omega_f: float = 15.0
    max_lean: float = math.radians(12.0)
    max_accel: float = 0.6
    k_lean: float = 0.0
    omega_a: float = 10.0
    max_lean_bias: float = math.radians(8.0)

    def __post_init__(self) -> None:
        positive_fields(self, "kx", "kv", "ki", "omega_f", "max_lean", "max_accel", "omega_a",
                        "max_lean_bias")  # fmt: skip
        if not (math.isfinite(self.k_lean) and self.k_lean >= 0.0):
            raise TwmmInputError(f"velocity.k_lean: a number >= 0, got {self.k_lean!r}")


class VelocityLoop:
    """The outer loop of velocity mode (see the module docstring).

    Args:
        gains: loop gains; dt: sample time [s]; gravity: g [m/s^2].
    """

    def __init__(self, gains: VelocityGains, dt: float, gravity: float):
        self.gains = gains
        self.dt = dt
        self.gravity = gravity
        self.q0_eq = 0.0
        #: the rate [rad/s] and acceleration [rad/s^2] of q0_eq (module docstring)
        self.dq0_eq = 0.0
        self.ddq0_eq = 0.0
        self.x_ref = 0.0
        self.v_ref = 0.0
        self._v_int = 0.0
        self._lean = np.zeros(2)  # filtered lean and its rate
        self.lean_bias = 0.0  # the learnt equilibrium lean [rad]
        self._dx_last = 0.0
        self._a_meas = 0.0  # low-passed measured base acceleration [m/s^2]

    def reset(self, x: float, dx: float, q0: float, q0_eq: float) -> None:
        """Start at the base position x [m] and velocity dx [m/s], pitch q0 [rad], about the
        static-equilibrium pitch q0_eq [rad]."""
        self.q0_eq = q0_eq
        self.dq0_eq = self.ddq0_eq = 0.0
        self.x_ref = x
        self.v_ref = dx
        self._v_int = 0.0
        self._lean[:] = (q0, 0.0)
        self.lean_bias = 0.0
        self._dx_last = dx
        self._a_meas = 0.0

    def pitch_reference(self, x: float, dx: float, v_cmd: float, out: np.ndarray) -> None:
        """Advance one tick towards ``v_cmd`` [m/s] at the measured x [m], dx [m/s]; fill
        ``out`` with the pitch reference (q0 [rad], dq0 [rad/s], ddq0 [rad/s^2])."""
        g, dt = self.gains, self.dt
        dv = v_cmd - self.v_ref
        step = g.max_accel * dt
        a_ref = (max(-step, min(step, dv))) / dt
        self.v_ref += a_ref * dt
        self.x_ref += self.v_ref * dt
        ex = self.x_ref - x
        self._v_int += ex * dt
        a_des = a_ref + g.kx * ex + g.kv * (self.v_ref - dx) + g.ki * self._v_int
        lean = max(-g.max_lean, min(g.max_lean, math.atan(a_des / self.gravity)))
        if g.k_lean > 0.0:  # the integral on the equilibrium lean (module docstring)
            alpha = min(1.0, g.omega_a * dt)
            self._a_meas += alpha * ((dx - self._dx_last) / dt - self._a_meas)
            self._dx_last = dx
            bias = self.lean_bias + g.k_lean * (math.tan(lean) - self._a_meas / self.gravity) * dt
            self.lean_bias = max(-g.max_lean_bias, min(g.max_lean_bias, bias))
            lean += self.lean_bias
        target = self.q0_eq + lean
        if self.dq0_eq != 0.0 or self.ddq0_eq != 0.0:  # a moving equilibrium, lag-free
            w = g.omega_f
            target += 2.0 * self.dq0_eq / w + self.ddq0_eq / (w * w)
        self._filter(target, out)

    def follow(self, q0_target: float, out: np.ndarray) -> bool:
        """Move the filtered lean towards a pitch ``q0_target`` [rad] (a handover from this loop
        back to a pitch command), filling ``out`` as :meth:`pitch_reference` does; True once
        the lean has arrived (within 0.1 mrad, at under 1 mrad/s)."""
        self._filter(q0_target, out)
        return abs(out[0] - q0_target) < 1e-4 and abs(out[1]) < 1e-3

    def _filter(self, target: float, out: np.ndarray) -> None:
        """One tick of the critically damped lean filter towards ``target`` [rad]."""
        w, dt = self.gains.omega_f, self.dt
        lean, dlean = self._lean
        ddlean = w * w * (target - lean) - 2.0 * w * dlean
        dlean_new = dlean + ddlean * dt
        lean_new = lean + dlean_new * dt
        self._lean[0] = lean_new
        self._lean[1] = dlean_new
        out[0] = lean_new
        out[1] = dlean_new
        out[2] = ddlean
