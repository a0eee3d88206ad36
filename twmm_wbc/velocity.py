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
from .jit import kernel
from .packed import KeptArrays, kept_arrays
from .validation import positive_fields

#: Indices of the loop's state array (:attr:`VelocityLoop.state`): the reference's position
#: [m] and speed [m/s], the position error's integral [m s], the filtered lean [rad] and its
#: rate [rad/s], the learnt lean [rad], the last measured speed [m/s] and the low-passed
#: measured acceleration [m/s^2].
X_REF, V_REF, V_INT, LEAN, DLEAN, LEAN_BIAS, DX_LAST, A_MEAS = range(8)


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


def gain_array(g: VelocityGains) -> np.ndarray:
    """The gains as the kernels read them: (kx, kv, ki, omega_f, max_lean, max_accel, k_lean,
    omega_a, max_lean_bias)."""
    return np.array([g.kx, g.kv, g.ki, g.omega_f, g.max_lean, g.max_accel, g.k_lean, g.omega_a,
                     g.max_lean_bias])  # fmt: skip


@kernel
def lean_filter(omega_f, dt, st, target, out):
    """One tick of the critically damped lean filter (bandwidth omega_f [rad/s]) towards
    ``target`` [rad], on the state ``st`` (:data:`LEAN`, :data:`DLEAN`); fills ``out`` with
    (lean [rad], rate [rad/s], acceleration [rad/s^2])."""
    w = omega_f
    lean = st[LEAN]
    dlean = st[DLEAN]
    ddlean = w * w * (target - lean) - 2.0 * w * dlean
    dlean_new = dlean + ddlean * dt
    lean_new = lean + dlean_new * dt
    st[LEAN] = lean_new
    st[DLEAN] = dlean_new
    out[0] = lean_new
    out[1] = dlean_new
    out[2] = ddlean


@kernel
def velocity_tick(g, dt, gravity, q0_eq, ff, st, x, dx, v_cmd, out):
    """One tick of the loop (module docstring) on its state ``st`` with the gains ``g``
    (:func:`gain_array`), towards ``v_cmd`` [m/s] at the measured x [m], dx [m/s], about the
    equilibrium pitch q0_eq [rad] with the feed-forward of its motion ``ff`` [rad] added to
    the filter's input: fills ``out`` with the pitch reference (q0 [rad], dq0 [rad/s],
    ddq0 [rad/s^2])."""
    kx, kv, ki, omega_f, max_lean, max_accel = g[0], g[1], g[2], g[3], g[4], g[5]
    k_lean, omega_a, max_lean_bias = g[6], g[7], g[8]
    dv = v_cmd - st[V_REF]
    step = max_accel * dt
    a_ref = (max(-step, min(step, dv))) / dt
    st[V_REF] += a_ref * dt
    st[X_REF] += st[V_REF] * dt
    ex = st[X_REF] - x
    st[V_INT] += ex * dt
    a_des = a_ref + kx * ex + kv * (st[V_REF] - dx) + ki * st[V_INT]
    lean = max(-max_lean, min(max_lean, math.atan(a_des / gravity)))
    if k_lean > 0.0:  # the integral on the equilibrium lean (module docstring)
        alpha = min(1.0, omega_a * dt)
        st[A_MEAS] += alpha * ((dx - st[DX_LAST]) / dt - st[A_MEAS])
        st[DX_LAST] = dx
        bias = st[LEAN_BIAS] + k_lean * (math.tan(lean) - st[A_MEAS] / gravity) * dt
        st[LEAN_BIAS] = max(-max_lean_bias, min(max_lean_bias, bias))
        lean += st[LEAN_BIAS]
    target = q0_eq + lean + ff
    lean_filter(omega_f, dt, st, target, out)


@kernel
def equilibrium_feedforward(dq0_eq, ddq0_eq, omega_f):
    """The lean filter's extra input for an equilibrium moving at dq0_eq [rad/s] with ddq0_eq
    [rad/s^2]: (2 / omega_f) dq0_eq + ddq0_eq / omega_f^2 [rad], 0 at rest (module
    docstring)."""
    if dq0_eq == 0.0 and ddq0_eq == 0.0:
        return 0.0
    w = omega_f
    return 2.0 * dq0_eq / w + ddq0_eq / (w * w)


@kernel
def velocity_reference(g, dt, gravity, q0_eq, dq0_eq, ddq0_eq, st, x, dx, v_cmd, out):
    """:func:`velocity_tick` about the equilibrium pitch q0_eq [rad] moving at dq0_eq
    [rad/s] with ddq0_eq [rad/s^2] (its lag-free feed-forward, module docstring)."""
    ff = equilibrium_feedforward(dq0_eq, ddq0_eq, g[3])
    velocity_tick(g, dt, gravity, q0_eq, ff, st, x, dx, v_cmd, out)


@kernel
def follow_equilibrium(omega_f, dt, st, q0_eq, dq0_eq, ddq0_eq, out):
    """One tick of what the pitch reference does with the equilibrium alone (no lean asked):
    the lean filter on its own state ``st`` driven by q0_eq [rad] and its feed-forward,
    ``out`` as :func:`lean_filter`'s; at rest (no rate, the filter settled) the state is
    set to q0_eq instead. Its rate st[DLEAN] is the part of the pitch's rate that is the
    equilibrium's planned motion."""
    if dq0_eq != 0.0 or ddq0_eq != 0.0 or st[DLEAN] != 0.0:
        lean_filter(omega_f, dt, st, q0_eq + equilibrium_feedforward(dq0_eq, ddq0_eq, omega_f),
                    out)  # fmt: skip
    else:
        st[LEAN] = q0_eq


class VelocityLoop(KeptArrays):
    """The outer loop of velocity mode (see the module docstring), one compiled kernel per
    tick (:func:`velocity_tick`).

    Args:
        gains: loop gains; dt: sample time [s]; gravity: g [m/s^2].

    Attributes:
        q0_eq: the static-equilibrium pitch the lean is about [rad] (callers may move it).
        state: the loop's state (indices :data:`X_REF` ... :data:`A_MEAS`).
    """

    #: the arrays a compiled tick keeps in its buffer (:class:`~twmm_wbc.packed.KeptArrays`)
    KEPT = kept_arrays(gains="_g", state="state")

    def __init__(self, gains: VelocityGains, dt: float, gravity: float):
        self.gains = gains
        self.dt = float(dt)
        self.gravity = float(gravity)
        self.q0_eq = 0.0
        #: the rate [rad/s] and acceleration [rad/s^2] of q0_eq (module docstring)
        self.dq0_eq = 0.0
        self.ddq0_eq = 0.0
        self.state = np.zeros(8)
        self._g = gain_array(gains)
        self._omega_f = float(gains.omega_f)

    @property
    def x_ref(self) -> float:
        """The reference's position [m]."""
        return float(self.state[X_REF])

    @property
    def v_ref(self) -> float:
        """The reference's speed [m/s]."""
        return float(self.state[V_REF])

    @property
    def lean_bias(self) -> float:
        """The learnt equilibrium lean [rad]."""
        return float(self.state[LEAN_BIAS])

    def reset(self, x: float, dx: float, q0: float, q0_eq: float) -> None:
        """Start at the base position x [m] and velocity dx [m/s], pitch q0 [rad], about the
        static-equilibrium pitch q0_eq [rad]."""
        self.q0_eq = q0_eq
        self.dq0_eq = self.ddq0_eq = 0.0
        st = self.state
        st[:] = 0.0
        st[X_REF] = x
        st[V_REF] = dx
        st[LEAN] = q0
        st[DX_LAST] = dx

    def pitch_reference(self, x: float, dx: float, v_cmd: float, out: np.ndarray) -> None:
        """Advance one tick towards ``v_cmd`` [m/s] at the measured x [m], dx [m/s]; fill
        ``out`` (3 floats) with the pitch reference (q0 [rad], dq0 [rad/s], ddq0 [rad/s^2])."""
        velocity_reference(self._g, self.dt, self.gravity, float(self.q0_eq),
                           float(self.dq0_eq), float(self.ddq0_eq), self.state, float(x),
                           float(dx), float(v_cmd), out)  # fmt: skip

    def follow(self, q0_target: float, out: np.ndarray) -> bool:
        """Move the filtered lean towards a pitch ``q0_target`` [rad] (a handover from this loop
        back to a pitch command), filling ``out`` as :meth:`pitch_reference` does; True once
        the lean has arrived (within 0.1 mrad, at under 1 mrad/s)."""
        lean_filter(self._omega_f, self.dt, self.state, float(q0_target), out)
        return abs(out[0] - q0_target) < 1e-4 and abs(out[1]) < 1e-3
