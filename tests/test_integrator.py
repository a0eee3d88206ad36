"""RK4 with adaptive sub-steps: fourth order, friction, sub-step count, stage times."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc import State
from twmm_wbc.control.command import Torques
from twmm_wbc.errors import PlantError
from twmm_wbc.sim import Plant
from twmm_wbc.sim.plant.integrator import RK4, with_friction

#: both formulations of the plant must pass the physics checks
methods = pytest.mark.parametrize("method", ["rolling", "constrained"])


def table4_state(table4, q0=0.0):
    return State.planar(q0=q0, q=table4, dq=np.zeros(3))


@methods
def test_rk4_converges_at_fourth_order(table4, method):
    """Halving the step cuts the energy error ~16x: the integrator, not the model, limits it."""
    errs = []
    for sub in (1, 2):
        p = Plant(dt=2e-3, substeps=sub, max_step_angle=None, method=method, joint_stops=False)
        p.reset(table4_state(table4, 0.3))
        e0 = sum(p.energy())
        for _ in range(500):
            p.step(Torques.sagittal(0.0, np.zeros(3)))
        errs.append(abs(sum(p.energy()) - e0))
    assert errs[0] / errs[1] > 10.0


def _oscillator(k: float = 4.0):
    """accel of y'' = -k y + tau (a unit mass on a spring of stiffness k)."""

    def accel(y, v, tau, t):
        return -k * y + tau

    return accel


def test_rk4_alone_is_fourth_order_on_an_oscillator():
    """Halving the step cuts the error of a harmonic oscillator ~16x (no robot involved)."""
    errs = []
    for dt in (0.02, 0.01):
        rk = RK4(np.zeros((1, 1)), np.array([0]))
        rk.y[:] = 1.0
        t = 0.0
        for _ in range(round(2.0 / dt)):
            t = rk.advance(_oscillator(), t, dt)
        assert t == pytest.approx(2.0, abs=1e-12)
        errs.append(abs(rk.y[0] - math.cos(2.0 * 2.0)))
    assert 14.0 < errs[0] / errs[1] < 18.0


def test_friction_and_held_torque():
    """tau = tau0 + D v: a damped oscillator pushed by a held force follows the exact solution."""
    k, c, f = 4.0, 0.5, 2.0
    rk = RK4(np.array([[-c]]), np.array([0]))
    rk.tau0[:] = f
    t = 0.0
    for _ in range(500):
        t = rk.advance(_oscillator(k), t, 0.01)
    # x(0) = v(0) = 0: x = f / k (1 - e^(-z t) (cos w t + z / w sin w t)), z = c / 2
    z, w = c / 2, math.sqrt(k - c * c / 4)
    exact = f / k * (1.0 - math.exp(-z * t) * (math.cos(w * t) + z / w * math.sin(w * t)))
    assert rk.y[0] == pytest.approx(exact, abs=1e-8)  # RK4 at h = 0.01 s: ~2e-9
    assert abs(rk.y[0] - f / k) > 1e-3  # still ringing: the friction term is tested, not its end
    tau = np.empty(2)
    with_friction(np.array([1.0, 2.0]), np.array([[0.0, -1.0], [3.0, 0.0]]), np.array([5, 7.0]),
                  tau)  # fmt: skip
    np.testing.assert_array_equal(tau, [1.0 - 7.0, 2.0 + 15.0])


def test_substeps_follow_the_fastest_angle():
    """ceil(w dt / max_step_angle) sub-steps, w the largest angular rate (not the others)."""
    rk = RK4(np.zeros((2, 2)), np.array([1]), substeps=2, max_step_angle=0.05)
    rk.v[:] = [1000.0, 120.0]  # coordinate 0 is not an angle: it does not count
    rk.moved()
    accel = lambda y, v, tau, t: np.zeros(2)  # noqa: E731
    rk.advance(accel, 0.0, 1e-3)
    assert rk.last_substeps == math.ceil(120.0 * 1e-3 / 0.05) == 3
    rk.v[:] = 0.0
    rk.moved()
    rk.advance(accel, 0.0, 1e-3)
    assert rk.last_substeps == 2  # the minimum
    rk.max_step_angle = None
    rk.v[:] = [0.0, 1e6]
    rk.moved()
    rk.advance(accel, 0.0, 1e-3)
    assert rk.last_substeps == 2


def test_stage_times_and_torque_per_stage():
    """Stages at s, s + h/2, s + h/2, s + h; each stage gets tau0 + D v afresh, even when the
    acceleration wrote into tau; the end time is the sum of the sub-steps."""
    seen = []

    def accel(y, v, tau, t):
        seen.append((t, tau[0]))
        tau[0] += 100.0  # a formulation may add to tau: it must not leak into the next stage
        return np.zeros(1)

    rk = RK4(np.zeros((1, 1)), np.array([0]), substeps=2)
    rk.tau0[:] = 3.0
    t_end = rk.advance(accel, 1.0, 0.1)
    h = 0.05
    s1 = 1.0 + h  # the second sub-step's start
    assert [s for s, _ in seen] == [1.0, 1.0 + h / 2, 1.0 + h / 2, s1, s1, s1 + h / 2, s1 + h / 2,
                                    s1 + h]  # fmt: skip
    assert all(tau == 3.0 for _, tau in seen)
    assert t_end == s1 + h


@pytest.mark.parametrize("substeps", [1, 3])
def test_a_step_that_is_not_finite_raises_and_keeps_the_state(substeps):
    """A step whose update is not finite raises PlantError, with (y, v) as before the step
    (one sub-step or several); the integrator goes on from there."""
    rk = RK4(np.zeros((2, 2)), np.array([1]), substeps=substeps)
    rk.y[:] = [1.0, 2.0]
    rk.v[:] = [0.5, -0.5]
    rk.moved()
    calls = []

    def blows_up(y, v, tau, t):
        calls.append(t)
        return np.array([0.0, np.inf]) if len(calls) > 4 * (substeps - 1) else np.zeros(2)

    with pytest.raises(PlantError, match=r"not finite.*left as it was"):
        rk.advance(blows_up, 0.0, 0.01)
    np.testing.assert_array_equal(rk.y, [1.0, 2.0])
    np.testing.assert_array_equal(rk.v, [0.5, -0.5])
    assert rk.advance(lambda y, v, tau, t: np.zeros(2), 0.0, 0.01) == pytest.approx(0.01)
    np.testing.assert_allclose(rk.y, [1.005, 1.995])


def test_substeps_are_capped_and_the_rate_is_named():
    """A rate that needs more than max_substeps sub-steps raises before integrating, naming
    the coordinate and its rate; None lifts the cap."""
    rk = RK4(np.zeros((2, 2)), np.array([0, 1]), max_step_angle=0.05, max_substeps=1000,
             names=["x", "joint 'elbow'"])  # fmt: skip
    rk.v[:] = [3.0, -1e5]
    rk.moved()
    zero = lambda y, v, tau, t: np.zeros(2)  # noqa: E731
    with pytest.raises(PlantError, match=r"joint 'elbow' turns at -1e\+05 rad/s.* 2000 RK4 sub"):
        rk.advance(zero, 0.0, 1e-3)
    np.testing.assert_array_equal(rk.y, [0.0, 0.0])  # nothing integrated
    assert rk.last_substeps == 0
    rk.max_substeps = None
    rk.advance(zero, 0.0, 1e-3)
    assert rk.last_substeps == 2000
