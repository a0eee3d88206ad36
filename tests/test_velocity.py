"""The velocity mode's outer loop (twmm_wbc.velocity): a moving equilibrium's feed-forward."""

from __future__ import annotations

import math

import numpy as np

from twmm_wbc.velocity import VelocityGains, VelocityLoop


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
