"""The backstepping / sliding-mode balancer (eq. 14-36, 44)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc import TwmmInputError
from twmm_wbc.control.balance import BacksteppingBalancer, BalanceGains, sat
from twmm_wbc.control.controller import ControllerConfig


def test_sat_is_eq44():
    assert sat(0.3) == 0.3
    assert sat(-0.99) == -0.99
    assert sat(2.0) == 1.0
    assert sat(-5.0) == -1.0


@pytest.mark.parametrize("name", ["lam", "c1", "c2", "K", "phi"])
@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_non_positive_or_non_finite_gain_is_named(name, bad):
    with pytest.raises(TwmmInputError, match=name):
        BalanceGains(**{name: bad})


def test_unknown_coupling_lists_allowed():
    with pytest.raises(TwmmInputError, match=r"coupling.*vdip"):
        ControllerConfig(coupling="exact")


def test_closed_loop_sigma_dynamics():
    """On q0_ddot = gamma - beta u - eta, eq. 36 gives the error dynamics of eq. 37."""
    g = BalanceGains()
    b = BacksteppingBalancer(g, dt=1e-3)
    rng = np.random.default_rng(3)
    for _ in range(20):
        b.reset()
        b.xi = rng.normal() * 0.01
        gamma, beta, eta = rng.normal() * 5, 1.0 + rng.random(), rng.normal()
        q0, dq0, q0c, dq0c, ddq0c = rng.normal(size=5) * 0.1
        u = b.wheel_acceleration(q0, dq0, np.array([q0c, dq0c, ddq0c]),
                                 np.array([gamma, beta, eta]))  # fmt: skip
        ddq0 = gamma - beta * u - eta  # eq. 32
        z1, dz1, sigma = q0 - q0c, dq0 - dq0c, b.sigma
        expected = -g.c2 * sigma - g.K * sat(sigma / g.phi) - (1 + g.lam) * z1 - g.c1 * dz1 + ddq0c
        assert ddq0 == pytest.approx(expected, abs=1e-12)
        assert sigma == pytest.approx(dz1 + g.lam * b.xi + g.c1 * z1, abs=1e-12)  # eq. 23, 27


def test_regulates_the_ideal_pendulum_and_V2_decreases():
    """On the linearised VDIP the pitch converges and V2 (eq. 28) decays."""
    g, l0, R = 9.81, 0.14, 0.2
    dt = 1e-3
    b = BacksteppingBalancer(dt=dt)
    q0, dq0 = math.radians(5.0), 0.0
    v2 = []
    for _ in range(4000):
        pm = np.array([g * math.sin(q0) / l0, R * math.cos(q0) / l0, 0.0])
        u = b.wheel_acceleration(q0, dq0, np.zeros(3), pm)
        ddq0 = pm[0] - pm[1] * u
        dq0 += ddq0 * dt
        q0 += dq0 * dt
        v2.append(b.V2)
    assert abs(q0) < math.radians(0.01)
    assert v2[-1] < 1e-4 * v2[0]
    # monotone up to the discretisation: never grows by more than a hair over a tick
    assert max(np.diff(v2)) < 1e-6 * v2[0]
