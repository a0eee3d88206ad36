"""The velocity-mode outer loop: the compiled tick is the loop's formula, bit for bit, and a
moving equilibrium's feed-forward."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc.velocity import VelocityGains, VelocityLoop, velocity_tick


class _Oracle:
    """The loop as plain Python (its formula before it was compiled), the tests' reference."""

    def __init__(self, g: VelocityGains, dt: float, gravity: float):
        self.g, self.dt, self.gravity = g, dt, gravity

    def reset(self, x, dx, q0, q0_eq):
        self.q0_eq, self.x_ref, self.v_ref, self.v_int = q0_eq, x, dx, 0.0
        self.lean, self.dlean, self.bias, self.dx_last, self.a_meas = q0, 0.0, 0.0, dx, 0.0

    def pitch_reference(self, x, dx, v_cmd):
        g, dt = self.g, self.dt
        dv = v_cmd - self.v_ref
        step = g.max_accel * dt
        a_ref = (max(-step, min(step, dv))) / dt
        self.v_ref += a_ref * dt
        self.x_ref += self.v_ref * dt
        ex = self.x_ref - x
        self.v_int += ex * dt
        a_des = a_ref + g.kx * ex + g.kv * (self.v_ref - dx) + g.ki * self.v_int
        lean = max(-g.max_lean, min(g.max_lean, math.atan(a_des / self.gravity)))
        if g.k_lean > 0.0:
            alpha = min(1.0, g.omega_a * dt)
            self.a_meas += alpha * ((dx - self.dx_last) / dt - self.a_meas)
            self.dx_last = dx
            bias = self.bias + g.k_lean * (math.tan(lean) - self.a_meas / self.gravity) * dt
            self.bias = max(-g.max_lean_bias, min(g.max_lean_bias, bias))
            lean += self.bias
        return self.follow(self.q0_eq + lean)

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


def test_kernel_equals_its_python_source() -> None:
    g = VelocityLoop(VelocityGains(k_lean=0.5), 1e-3, 9.81)
    a, b = np.zeros(3), np.zeros(3)
    sa = np.array([0.1, 0.3, 0.01, 0.02, -0.1, 0.003, 0.25, 0.4])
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
    from twmm_wbc.velocity import DLEAN, LEAN, follow_equilibrium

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
        follow_equilibrium(wf, dt, st, q, dq, ddq, out)
        if t > 1.0:
            worst = max(worst, abs(st[DLEAN] - dq))  # its rate is the equilibrium's
    assert worst < 0.01 * 0.1 * w
    st[:] = 0.0  # at rest: the state is the equilibrium, no motion
    follow_equilibrium(wf, dt, st, 0.2, 0.0, 0.0, out)
    assert st[LEAN] == 0.2 and st[DLEAN] == 0.0
