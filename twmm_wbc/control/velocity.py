"""Velocity mode: an outer loop that turns a base velocity command into the pitch reference.

The paper's eq. 36 feeds back no wheel position or velocity, so after any net lean the base
keeps rolling (docs/paper-notes.md). This loop closes it: a reference model
(:func:`speed_reference`) moves v_ref towards v_cmd with at most ``max_accel`` and integrates
x_ref; the desired base acceleration
``a_des = lean_gain a_ref + kv (v_ref - dx) + kx (x_ref - x) + ki * integral(x_ref - x)``
becomes a lean ``q0_cmd = q0_eq + atan(a_des / g)`` about the static equilibrium q0_eq,
smoothed by a critically damped second-order filter of bandwidth ``omega_f`` that also gives
the reference's rate and acceleration.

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

A realisable reference (issue 21: a speed command means speed). With ``max_jerk`` finite the
reference model is the speed the closed loop can follow: a_ref moves by at most ``max_jerk``
per second towards the command's own rate plus (max_jerk / max_accel) (v_cmd - v_ref), within
+-``max_accel``, so a step becomes an S-curve without overshoot and a ramp is followed without
lag; and the lean that a_ref needs, atan(a_ref / g), also enters the filter's input with the
same lag-free lead as a moving equilibrium. The base then follows x_ref = integral of v_ref
closely, so the position and integral terms stay small instead of making up a lag by an
overshoot. ``max_jerk`` = inf is the rate-limited reference whose lean lags by the filter
(the planar loop).

The lean an acceleration needs. atan(a / g) is a rigid pendulum's; a robot whose CoG task
holds the arm's CoG while the body leans gets 3-5 times less acceleration per lean
(:meth:`~twmm_wbc.robot.sagittal.SagittalView.lean_acceleration`). :attr:`VelocityLoop.lean_gain`
(1 unless set; the 3D controller sets it at reset) multiplies a_ref in a_des, so the
reference asks the lean it needs; the feedback terms keep their gains. With
:attr:`VelocityLoop.lean_planned` the loop also keeps that lean (state[LEAN_FF]) and it with
its lead (state[PLAN]) for the caller, which takes it out of the point it feeds back, as a
moving equilibrium's. The caller also keeps there the equilibrium's planned pitch
(state[EQ_PLAN]: q0_eq at reset plus the integral of the rate dq0_eq a CoG plan commands; a
target moved without rates is not planned) and measures the lever point about EQ_PLAN +
LEAN_FF: the base then holds its reference while the body re-leans as planned (the figures
and the alternatives: docs/robot-3d.md, "Speed or position").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..compiled.jit import kernel
from ..compiled.packed import KeptArrays, kept_arrays
from ..errors import TwmmInputError
from ..validation import positive_fields

#: Indices of the loop's state array (:attr:`VelocityLoop.state`): the reference's position
#: [m] and speed [m/s], the position error's integral [m s], the filtered lean [rad] and its
#: rate [rad/s], the learnt lean [rad], the last measured speed [m/s] and the low-passed
#: measured acceleration [m/s^2], the reference's acceleration [m/s^2], the last speed
#: command [m/s], the lean the reference's acceleration asks with its lead and without [rad]
#: (:func:`speed_reference`), the equilibrium's planned pitch [rad] (the caller's; module
#: docstring).
(X_REF, V_REF, V_INT, LEAN, DLEAN, LEAN_BIAS, DX_LAST, A_MEAS, A_REF, V_CMD, PLAN,
 LEAN_FF, EQ_PLAN) = range(13)  # fmt: skip

#: The indices of :attr:`VelocityLoop.lean_gain` and :attr:`VelocityLoop.lean_planned` in the
#: kernels' gains (:func:`gain_array`).
LEAN_GAIN, LEAN_PLANNED = 10, 11


@dataclass(frozen=True)
class VelocityGains:
    """Gains of the velocity-mode outer loop.

    Attributes:
        kx [1/s^2], kv [1/s], ki [1/s^3], omega_f [rad/s], max_lean [rad],
        max_accel [m/s^2].
        k_lean [1/s]: rate of the equilibrium-lean integral (0: none); omega_a [rad/s]:
            low-pass of the measured base acceleration it compares with a_des;
        max_lean_bias [rad]: bound of the learnt lean.
        max_jerk [m/s^3]: the reference's jerk limit (module docstring, "A realisable
            reference"); inf: the rate-limited reference (the planar loop).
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
    max_jerk: float = math.inf

    def __post_init__(self) -> None:
        positive_fields(self, "kx", "kv", "ki", "omega_f", "max_lean", "max_accel", "omega_a",
                        "max_lean_bias")  # fmt: skip
        if not (math.isfinite(self.k_lean) and self.k_lean >= 0.0):
            raise TwmmInputError(f"velocity.k_lean: a number >= 0, got {self.k_lean!r}")
        if not (isinstance(self.max_jerk, (int, float)) and self.max_jerk > 0.0):
            raise TwmmInputError(
                f"velocity.max_jerk: a number > 0 [m/s^3] (inf: no jerk limit), got "
                f"{self.max_jerk!r}"
            )


def gain_array(g: VelocityGains) -> np.ndarray:
    """The gains as the kernels read them: (kx, kv, ki, omega_f, max_lean, max_accel, k_lean,
    omega_a, max_lean_bias, max_jerk, lean_gain, lean_planned), lean_gain 1 and lean_planned 0
    (:attr:`VelocityLoop.lean_gain` and :attr:`VelocityLoop.lean_planned` set them)."""
    return np.array([g.kx, g.kv, g.ki, g.omega_f, g.max_lean, g.max_accel, g.k_lean, g.omega_a,
                     g.max_lean_bias, g.max_jerk, 1.0, 0.0])  # fmt: skip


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
def equilibrium_feedforward(dq0_eq, ddq0_eq, omega_f):
    """The lean filter's extra input for an equilibrium (or any lean it should follow without
    lag) moving at dq0_eq [rad/s] with ddq0_eq [rad/s^2]: (2 / omega_f) dq0_eq + ddq0_eq /
    omega_f^2 [rad], 0 at rest (module docstring)."""
    if dq0_eq == 0.0 and ddq0_eq == 0.0:
        return 0.0
    w = omega_f
    return 2.0 * dq0_eq / w + ddq0_eq / (w * w)


@kernel
def speed_reference(g, dt, gravity, st, v_cmd):
    """One tick of the reference model (module docstring) towards ``v_cmd`` [m/s] on the
    loop's state ``st`` with the gains ``g`` (:func:`gain_array`): moves v_ref and a_ref
    (:data:`V_REF`, :data:`A_REF`) and returns the lead [rad] the lean filter's input needs
    for the lean atan(lean_gain a_ref / g) to come out without the filter's lag (0 with no
    jerk limit: that lean lags)."""
    max_accel, max_jerk = g[5], g[9]
    if math.isinf(max_jerk):
        dv = v_cmd - st[V_REF]
        step = max_accel * dt
        a_ref = (max(-step, min(step, dv))) / dt
        st[V_REF] += a_ref * dt
        st[A_REF] = a_ref
        st[V_CMD] = v_cmd
        st[PLAN] = st[LEAN_FF] = 0.0
        return 0.0
    a_last = st[A_REF]
    rate = (v_cmd - st[V_CMD]) / dt  # the command's own rate: a ramp is followed without lag
    goal = rate + (max_jerk / max_accel) * (v_cmd - st[V_REF])
    goal = max(-max_accel, min(max_accel, goal))
    step = max_jerk * dt
    a_ref = a_last + max(-step, min(step, goal - a_last))
    st[V_REF] += a_ref * dt
    st[A_REF] = a_ref
    st[V_CMD] = v_cmd
    u = g[LEAN_GAIN] * a_ref / gravity
    du = g[LEAN_GAIN] * (a_ref - a_last) / (gravity * dt)
    k = 1.0 / (1.0 + u * u)
    # the lean atan(u) and its rates (the jerk taken as constant over the tick)
    lead = equilibrium_feedforward(du * k, -2.0 * u * du * du * k * k, g[3])
    if g[LEAN_PLANNED] != 0.0:
        st[LEAN_FF] = math.atan(u)
        st[PLAN] = st[LEAN_FF] + lead
    return lead


@kernel
def velocity_tick(g, dt, gravity, q0_eq, ff_eq, st, x, dx, v_cmd, out):
    """One tick of the loop (module docstring) on its state ``st`` with the gains ``g``
    (:func:`gain_array`), towards ``v_cmd`` [m/s] at the measured x [m], dx [m/s], about the
    equilibrium pitch q0_eq [rad] with the feed-forward of its motion ``ff_eq`` [rad] added to
    the filter's input: fills ``out`` with the pitch reference (q0 [rad], dq0 [rad/s],
    ddq0 [rad/s^2])."""
    kx, kv, ki, omega_f, max_lean = g[0], g[1], g[2], g[3], g[4]
    k_lean, omega_a, max_lean_bias = g[6], g[7], g[8]
    lead = speed_reference(g, dt, gravity, st, v_cmd)
    a_ref = st[A_REF]
    ff = g[LEAN_GAIN]
    a_lean = a_ref if ff == 1.0 else ff * a_ref  # what the reference's acceleration asks
    st[X_REF] += st[V_REF] * dt
    ex = st[X_REF] - x
    st[V_INT] += ex * dt
    a_des = a_lean + kx * ex + kv * (st[V_REF] - dx) + ki * st[V_INT]
    lean = max(-max_lean, min(max_lean, math.atan(a_des / gravity)))
    if k_lean > 0.0:  # the integral on the equilibrium lean (module docstring)
        alpha = min(1.0, omega_a * dt)
        st[A_MEAS] += alpha * ((dx - st[DX_LAST]) / dt - st[A_MEAS])
        st[DX_LAST] = dx
        # the lean's share a_ref does not buy as (lean_gain - 1) a_ref is not a model error
        want = math.tan(lean) - (a_lean - a_ref) / gravity
        bias = st[LEAN_BIAS] + k_lean * (want - st[A_MEAS] / gravity) * dt
        st[LEAN_BIAS] = max(-max_lean_bias, min(max_lean_bias, bias))
        lean += st[LEAN_BIAS]
    target = q0_eq + lean + (ff_eq + lead)
    lean_filter(omega_f, dt, st, target, out)


@kernel
def velocity_reference(g, dt, gravity, q0_eq, dq0_eq, ddq0_eq, st, x, dx, v_cmd, out):
    """:func:`velocity_tick` about the equilibrium pitch q0_eq [rad] moving at dq0_eq
    [rad/s] with ddq0_eq [rad/s^2] (its lag-free feed-forward, module docstring)."""
    ff = equilibrium_feedforward(dq0_eq, ddq0_eq, g[3])
    velocity_tick(g, dt, gravity, q0_eq, ff, st, x, dx, v_cmd, out)


@kernel
def follow_equilibrium(omega_f, dt, st, q0_eq, dq0_eq, ddq0_eq, plan, out):
    """One tick of what the pitch reference does with the equilibrium and the speed
    reference's lean alone (no feedback): the lean filter on its own state ``st`` driven by
    q0_eq [rad] and its feed-forward plus ``plan`` (the loop's state[PLAN] [rad]), ``out`` as
    :func:`lean_filter`'s; at rest (no rate, no plan, the filter settled) the state is set to
    q0_eq instead. Its lean and rate are the part of the pitch that is planned motion."""
    if dq0_eq != 0.0 or ddq0_eq != 0.0 or st[DLEAN] != 0.0 or plan != 0.0:
        lean_filter(omega_f, dt, st,
                    q0_eq + equilibrium_feedforward(dq0_eq, ddq0_eq, omega_f) + plan,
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
        lean_gain: the lean the reference's acceleration needs, as a multiple of
            atan(a_ref / g) (module docstring, "The lean an acceleration needs"); 1 (the
            planar loop) unless set.
        state: the loop's state (indices :data:`X_REF` ... :data:`A_MEAS`).
    """

    #: the arrays a compiled tick keeps in its buffer
    # (:class:`~twmm_wbc.compiled.packed.KeptArrays`)
    KEPT = kept_arrays(gains="_g", state="state")

    def __init__(self, gains: VelocityGains, dt: float, gravity: float):
        self.gains = gains
        self.dt = float(dt)
        self.gravity = float(gravity)
        self.q0_eq = 0.0
        #: the rate [rad/s] and acceleration [rad/s^2] of q0_eq (module docstring)
        self.dq0_eq = 0.0
        self.ddq0_eq = 0.0
        self.state = np.zeros(13)
        self._g = gain_array(gains)
        self._omega_f = float(gains.omega_f)

    @property
    def lean_gain(self) -> float:
        """The lean a_ref needs per atan(a_ref / g) (a part of the kernels' gains)."""
        return float(self._g[LEAN_GAIN])

    @lean_gain.setter
    def lean_gain(self, value: float) -> None:
        if not (math.isfinite(value) and value > 0.0):
            raise TwmmInputError(f"velocity.lean_gain: a number > 0, got {value!r}")
        self._g[LEAN_GAIN] = value

    @property
    def lean_planned(self) -> bool:
        """Whether the reference's lean is planned motion the caller takes out of the point
        it feeds back (state[PLAN], state[LEAN_FF]; else they stay 0)."""
        return bool(self._g[LEAN_PLANNED])

    @lean_planned.setter
    def lean_planned(self, value: bool) -> None:
        self._g[LEAN_PLANNED] = 1.0 if value else 0.0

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

    def reference(self, v_cmd: float) -> tuple[float, float]:
        """Advance the speed reference alone one tick towards ``v_cmd`` [m/s] (no feedback:
        the nominal motion a planner sees, :func:`~twmm_wbc.planning.reach.nominal_base`).

        Returns:
            (v_ref [m/s], the lean filter's input the reference asks [rad]: atan(lean_gain
            a_ref / g) with its lead).
        """
        lead = speed_reference(self._g, self.dt, self.gravity, self.state, float(v_cmd))
        st = self.state
        return float(st[V_REF]), math.atan(self._g[LEAN_GAIN] * st[A_REF] / self.gravity) + lead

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
        st[V_CMD] = dx
        st[EQ_PLAN] = q0_eq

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
