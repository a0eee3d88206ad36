"""The velocity-mode outer loop: the compiled tick is the loop's formula, bit for bit, a
moving equilibrium's feed-forward and the jerk-limited speed reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc.control.velocity import (
    A_REF,
    PLAN,
    VelocityGains,
    VelocityLoop,
    speed_reference,
    velocity_tick,
)
from twmm_wbc.errors import TwmmInputError


class _Oracle:
    """The loop as plain Python (its formula before it was compiled), the tests' reference."""

    def __init__(self, g: VelocityGains, dt: float, gravity: float, lean_gain: float = 1.0):
        self.g, self.dt, self.gravity, self.lean_gain = g, dt, gravity, lean_gain

    def reset(self, x, dx, q0, q0_eq):
        self.q0_eq, self.x_ref, self.v_ref, self.v_int = q0_eq, x, dx, 0.0
        self.lean, self.dlean, self.bias, self.dx_last, self.a_meas = q0, 0.0, 0.0, dx, 0.0
        self.a_ref, self.v_cmd = 0.0, dx

    def reference(self, v_cmd):
        """The speed reference's tick: a_ref and the lead of the lean it asks."""
        g, dt = self.g, self.dt
        if math.isinf(g.max_jerk):  # rate limited, its lean through the filter
            dv = v_cmd - self.v_ref
            step = g.max_accel * dt
            a_ref, lead = (max(-step, min(step, dv))) / dt, 0.0
        else:  # jerk limited towards the command's rate plus (j / a_max) of the gap
            goal = (v_cmd - self.v_cmd) / dt + g.max_jerk / g.max_accel * (v_cmd - self.v_ref)
            goal = max(-g.max_accel, min(g.max_accel, goal))
            step = g.max_jerk * dt
            a_ref = self.a_ref + max(-step, min(step, goal - self.a_ref))
            u = self.lean_gain * a_ref / self.gravity
            du = self.lean_gain * (a_ref - self.a_ref) / (self.gravity * dt)
            k = 1.0 / (1.0 + u * u)
            d, dd = du * k, -2.0 * u * du * du * k * k
            w = g.omega_f
            lead = 0.0 if d == 0.0 and dd == 0.0 else 2.0 * d / w + dd / (w * w)
        self.v_ref += a_ref * dt
        self.a_ref, self.v_cmd = a_ref, v_cmd
        return a_ref, lead

    def pitch_reference(self, x, dx, v_cmd):
        g, dt = self.g, self.dt
        a_ref, lead = self.reference(v_cmd)
        a_lean = a_ref if self.lean_gain == 1.0 else self.lean_gain * a_ref
        self.x_ref += self.v_ref * dt
        ex = self.x_ref - x
        self.v_int += ex * dt
        a_des = a_lean + g.kx * ex + g.kv * (self.v_ref - dx) + g.ki * self.v_int
        lean = max(-g.max_lean, min(g.max_lean, math.atan(a_des / self.gravity)))
        if g.k_lean > 0.0:
            alpha = min(1.0, g.omega_a * dt)
            self.a_meas += alpha * ((dx - self.dx_last) / dt - self.a_meas)
            self.dx_last = dx
            want = math.tan(lean) - (a_lean - a_ref) / self.gravity
            bias = self.bias + g.k_lean * (want - self.a_meas / self.gravity) * dt
            self.bias = max(-g.max_lean_bias, min(g.max_lean_bias, bias))
            lean += self.bias
        return self.follow(self.q0_eq + lean + (0.0 + lead))

    def follow(self, target):
        w, dt = self.g.omega_f, self.dt
        dd = w * w * (target - self.lean) - 2.0 * w * self.dlean
        self.dlean = self.dlean + dd * dt
        self.lean = self.lean + self.dlean * dt
        return self.lean, self.dlean, dd


@pytest.mark.parametrize("k_lean", [0.0, 0.7])
def test_compiled_loop_equals_the_formula_on_random_inputs(k_lean: float) -> None:
    rng = np.random.default_rng(3)
    g = VelocityGains(kx=4.0, kv=6.0, ki=0.5, k_lean=k_lean, max_accel=0.8)
    loop, ref = VelocityLoop(g, 1e-3, 9.81), _Oracle(g, 1e-3, 9.81)
    loop.reset(0.1, 0.2, 0.03, 0.01)
    ref.reset(0.1, 0.2, 0.03, 0.01)
    out = np.zeros(3)
    for k in range(400):
        x, dx, v_cmd = rng.normal(0.0, 0.5, 3)
        if k % 50 == 0:  # the caller moves the equilibrium
            loop.q0_eq = ref.q0_eq = float(rng.normal(0.0, 0.05))
        if k % 7 == 3:
            want = ref.follow(float(x))
            loop.follow(float(x), out)
        else:
            want = ref.pitch_reference(float(x), float(dx), float(v_cmd))
            loop.pitch_reference(x, dx, v_cmd, out)
        assert tuple(out) == want
    assert (loop.x_ref, loop.v_ref, loop.lean_bias) == (ref.x_ref, ref.v_ref, ref.bias)
    assert k_lean == 0.0 or loop.lean_bias != 0.0


@pytest.mark.parametrize("k_lean", [0.0, 0.7])
def test_compiled_loop_with_a_jerk_limit_equals_the_formula(k_lean: float) -> None:
    """The 3D loop's settings (a jerk limit, a lean gain) on commands that step, ramp and
    rest: bit for bit the formula."""
    g = VelocityGains(kx=4.0, kv=6.0, ki=0.5, max_accel=0.3, max_jerk=0.6, k_lean=k_lean)
    loop, ref = VelocityLoop(g, 1e-3, 9.81), _Oracle(g, 1e-3, 9.81, lean_gain=4.3)
    loop.lean_gain, loop.lean_planned = 4.3, True
    loop.reset(0.0, 0.0, 0.0, 0.0)
    ref.reset(0.0, 0.0, 0.0, 0.0)
    out = np.zeros(3)
    rng = np.random.default_rng(5)
    for k in range(7000):
        v_cmd = 0.4 if k < 1500 else max(0.0, 0.4 - 2e-4 * (k - 1500))
        x, dx = float(rng.normal(0.0, 0.1)), float(rng.normal(0.0, 0.1))
        loop.pitch_reference(x, dx, v_cmd, out)
        assert tuple(out) == ref.pitch_reference(x, dx, v_cmd)
        if k == 200:  # accelerating: the lean is planned
            assert loop.state[PLAN] > 0.0
    assert (loop.x_ref, loop.v_ref) == (ref.x_ref, ref.v_ref)
    # at rest: v_ref back at 0 (past it by a_ref^2 / (2 max_jerk) at the ramp's end), the
    # planned lean gone
    assert abs(loop.v_ref) < 1e-4 and abs(loop.state[PLAN]) < 1e-3


def _reference(v_of, ticks: int, dt: float = 1e-3, v0: float = 0.0):
    """The 3D loop's speed reference driven by ``v_of(k)``: (v_ref, a_ref) per tick."""
    g = VelocityGains(max_accel=0.3, max_jerk=0.6)
    loop = VelocityLoop(g, dt, 9.81)
    loop.reset(0.0, v0, 0.0, 0.0)
    v, a = np.empty(ticks), np.empty(ticks)
    for k in range(ticks):
        speed_reference(loop._g, dt, 9.81, loop.state, v_of(k))
        v[k], a[k] = loop.v_ref, loop.state[A_REF]
    return v, a


def test_a_speed_step_becomes_an_s_curve_without_overshoot() -> None:
    """0 -> 0.4 m/s: the reference rises monotonically to 0.4 and never beyond, its
    acceleration within max_accel and changing by at most max_jerk (issue 21)."""
    v, a = _reference(lambda k: 0.4, 4000)
    assert np.all(np.diff(v) >= 0.0) and v.max() <= 0.4 + 1e-12
    assert abs(a).max() <= 0.3 + 1e-12 and np.abs(np.diff(a)).max() <= 0.6e-3 + 1e-12
    # its tail: exponential at max_accel / max_jerk = 0.5 s (measured 0.376, 0.397 m/s at 2, 3 s)
    assert abs(v[3000] - 0.4) < 0.01 * 0.4 and abs(v[-1] - 0.4) < 1e-3
    assert a[300] < 0.3 and a[1000] == pytest.approx(0.3)  # jerk limited, then at max_accel


def test_a_ramp_is_followed_without_lag() -> None:
    """0.3 -> 0 m/s over 2 s (reach-while-driving's stop): the reference follows the ramp and
    its path ends within 1 mm of the command's (a lag would add 0.3 m/s times the lag); at
    each corner it lags or passes by at most a^2 / (2 max_jerk) = 19 mm/s."""
    dt = 1e-3

    def v_of(k: int) -> float:
        return 0.3 - 0.15 * min(2.0, max(0.0, k * dt - 1.0))

    v, _ = _reference(v_of, 5000, v0=0.3)
    cmd = np.array([v_of(k) for k in range(5000)])
    err = np.abs(v - cmd)
    assert err.max() < 0.02 and err[2500:2900].max() < 0.005  # measured 18.7, 4.3 mm/s
    assert abs(np.sum(v - cmd) * dt) < 1e-3 and abs(v[-1]) < 1e-3  # measured 0.06 mm


def test_max_jerk_and_lean_gain_are_checked() -> None:
    with pytest.raises(TwmmInputError, match=r"velocity\.max_jerk: a number > 0"):
        VelocityGains(max_jerk=0.0)
    loop = VelocityLoop(VelocityGains(), 1e-3, 9.81)
    assert loop.lean_gain == 1.0  # the planar loop's
    with pytest.raises(TwmmInputError, match=r"velocity\.lean_gain: a number > 0"):
        loop.lean_gain = math.nan


def test_kernel_equals_its_python_source() -> None:
    g = VelocityLoop(VelocityGains(k_lean=0.5), 1e-3, 9.81)
    a, b = np.zeros(3), np.zeros(3)
    sa = np.array([0.1, 0.3, 0.01, 0.02, -0.1, 0.003, 0.25, 0.4, 0.0, 0.3, 0.0, 0.0, 0.0])
    sb = sa.copy()
    velocity_tick(g._g, 1e-3, 9.81, 0.02, 0.004, sa, 0.12, 0.31, 0.6, a)
    velocity_tick.py_func(g._g, 1e-3, 9.81, 0.02, 0.004, sb, 0.12, 0.31, 0.6, b)
    assert (a == b).all() and (sa == sb).all()


def test_follow_reports_arrival() -> None:
    loop = VelocityLoop(VelocityGains(), 1e-3, 9.81)
    loop.reset(0.0, 0.0, 0.05, 0.0)
    out = np.zeros(3)
    arrived = [loop.follow(0.0, out) for _ in range(3000)]
    assert not arrived[0] and arrived[-1]


def _follow(ff: bool) -> float:
    """The largest |pitch reference - q0_eq(t)| [rad] over 3 s of q0_eq = 0.1 sin(pi t), the
    base exactly on its reference (so the loop adds no lean)."""
    dt, w = 1e-3, math.pi
    loop = VelocityLoop(VelocityGains(), dt, 9.81)
    loop.reset(0.0, 0.0, 0.0, 0.0)
    out = np.zeros(3)
    worst = 0.0
    for k in range(3000):
        t = (k + 1) * dt
        loop.q0_eq = 0.1 * math.sin(w * t)
        if ff:
            loop.dq0_eq = 0.1 * w * math.cos(w * t)
            loop.ddq0_eq = -0.1 * w * w * math.sin(w * t)
        loop.pitch_reference(loop.x_ref, loop.v_ref, 0.0, out)
        if t > 1.0:
            worst = max(worst, abs(out[0] - loop.q0_eq))
    return worst


def test_a_moving_equilibrium_is_followed_without_the_filters_lag():
    # the filter alone lags a 0.5 Hz equilibrium by about 2 / omega_f = 0.13 s: 40 % of it
    assert _follow(False) > 0.03
    assert _follow(True) < 0.002


def test_without_rates_the_reference_is_the_filtered_lean():
    loop = VelocityLoop(VelocityGains(), 1e-3, 9.81)
    loop.reset(0.0, 0.0, 0.0, 0.05)
    out = np.zeros(3)
    loop.pitch_reference(0.0, 0.0, 0.0, out)
    w = VelocityGains().omega_f
    assert out[2] == (w * w) * 0.05  # the filter's first step towards q0_eq


def test_the_equilibrium_follower_tracks_a_moving_equilibrium_and_rests_with_it():
    from twmm_wbc.control.velocity import DLEAN, LEAN, follow_equilibrium

    dt, w, wf = 1e-3, math.pi, 15.0
    st, out = np.zeros(8), np.zeros(3)
    worst = 0.0
    for k in range(3000):
        t = (k + 1) * dt
        q, dq, ddq = (
            0.1 * math.sin(w * t),
            0.1 * w * math.cos(w * t),
            -0.1 * w * w * math.sin(w * t),
        )
        follow_equilibrium(wf, dt, st, q, dq, ddq, 0.0, out)
        if t > 1.0:
            worst = max(worst, abs(st[DLEAN] - dq))  # its rate is the equilibrium's
    assert worst < 0.01 * 0.1 * w
    st[:] = 0.0  # at rest: the state is the equilibrium, no motion
    follow_equilibrium(wf, dt, st, 0.2, 0.0, 0.0, 0.0, out)
    assert st[LEAN] == 0.2 and st[DLEAN] == 0.0
    follow_equilibrium(wf, dt, st, 0.2, 0.0, 0.0, 0.05, out)  # a planned lean moves it
    assert st[LEAN] > 0.2 and st[DLEAN] > 0.0
