"""The end-effector task below the CoG task: its prioritized solve, its world-frame target,
and reach-while-driving on the exact plant."""

from __future__ import annotations

import math

import numpy as np
import pytest
from control3d_helpers import reach_while_driving

from twmm_wbc.ee_task import (
    EETask,
    EETaskGains,
    cholesky_solve,
    ee_reference,
    prioritized_correction,
)
from twmm_wbc.errors import TwmmInputError


def _solve(J1, w_inv, J2, b2, qdd1, damping):
    m1, n1 = J1.shape
    m2 = J2.shape[0]
    out = np.empty(n1)
    ok = prioritized_correction(J1, w_inv, J2, b2, qdd1, damping, np.empty((m1, m1)),
                                np.empty((m1, m1)), np.empty((m2, m1)), np.empty((m2, m1)),
                                np.empty((m2, n1)), np.empty((m2, m2)), np.empty((m2, m2)),
                                np.empty(m2), np.empty(m2), out)  # fmt: skip
    return ok, out


@pytest.mark.parametrize("m1", [2, 3])
def test_correction_keeps_the_cog_rows_and_meets_the_ee_rows(m1):
    rng = np.random.default_rng(m1)
    n1 = 8
    J1, J2 = rng.normal(size=(m1, n1)), rng.normal(size=(3, n1))
    w_inv = np.concatenate(([1e-3], rng.uniform(0.5, 2.0, n1 - 1)))
    qdd1, b2 = rng.normal(size=n1), rng.normal(size=3)
    ok, out = _solve(J1, w_inv, J2, b2, qdd1, 0.0)
    assert ok
    np.testing.assert_allclose(J1 @ out, J1 @ qdd1, atol=1e-10)  # the CoG task untouched
    np.testing.assert_allclose(J2 @ out, b2, atol=1e-10)  # redundant enough: met exactly
    # the W-weighted least change: the numpy formula
    Wi = np.diag(w_inv)
    P1 = np.eye(n1) - Wi @ J1.T @ np.linalg.solve(J1 @ Wi @ J1.T, J1)
    J2P1 = J2 @ P1
    want = qdd1 + Wi @ J2P1.T @ np.linalg.solve(J2P1 @ Wi @ J2P1.T, b2 - J2 @ qdd1)
    np.testing.assert_allclose(out, want, atol=1e-10)
    ok, damped = _solve(J1, w_inv, J2, b2, qdd1, 0.5)  # damped: still no CoG change
    np.testing.assert_allclose(J1 @ damped, J1 @ qdd1, atol=1e-10)


def test_cholesky_solve():
    rng = np.random.default_rng(2)
    for m in (1, 3, 6):
        B = rng.normal(size=(m, m))
        A = B @ B.T + m * np.eye(m)
        r = rng.normal(size=m)
        y = np.empty(m)
        assert cholesky_solve(A, r, np.empty((m, m)), y)
        np.testing.assert_allclose(A @ y, r, atol=1e-12)
    assert not cholesky_solve(-np.eye(2), np.ones(2), np.empty((2, 2)), np.empty(2))


def test_world_target_moves_with_the_turning_frame():
    """A world-fixed point seen from the driving, turning vehicle: the reference's velocity
    and acceleration are the finite differences of its vehicle-frame position."""
    R, v, w, dv, dw = 0.2, 0.7, 0.4, 0.3, -0.5
    target = np.array([1.2, -0.4, 0.9, 0, 0, 0, 0, 0, 0], dtype=float)

    def vehicle_point(t):
        psi = 0.1 + w * t + 0.5 * dw * t * t
        # the base: forward speed v + dv t along the heading, integrated to second order
        x0, y0 = 0.3, -0.2
        s = v * t + 0.5 * dv * t * t
        x, y = x0 + s * math.cos(0.1 + 0.5 * w * t), y0 + s * math.sin(0.1 + 0.5 * w * t)
        d = target[:2] - (x, y)
        c_, s_ = math.cos(psi), math.sin(psi)
        return np.array([c_ * d[0] + s_ * d[1], -s_ * d[0] + c_ * d[1], target[2] - R])

    c = np.array([0.3, -0.2, 0.1, 0.0, 0.0, 0.0])
    nu = np.array([v, w, 0.0])
    zeros3, J = np.zeros(3), np.zeros((3, 1))
    err, b_acc, b_vel = np.empty(3), np.empty(3), np.empty(3)
    ee_reference(0.0, 0.0, True, c, nu, R, dv, dw, target, zeros3, J, zeros3, np.zeros(1), err,
                 b_acc)  # fmt: skip
    ee_reference(0.0, 1.0, True, c, nu, R, dv, dw, target, zeros3, J, zeros3, np.zeros(1), err,
                 b_vel)  # fmt: skip
    h = 1e-4
    p_m, p_0, p_p = vehicle_point(-h), vehicle_point(0.0), vehicle_point(h)
    np.testing.assert_allclose(err, p_0, atol=1e-12)
    np.testing.assert_allclose(b_vel - b_acc, (p_p - p_m) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(b_acc, (p_p - 2 * p_0 + p_m) / h**2, atol=2e-3)


def test_set_target_checks_its_input():
    task = EETask(3, 2)
    assert not task.active
    with pytest.raises(TwmmInputError, match="frame"):
        task.set_target((0, 0, 0), frame="body")
    with pytest.raises(TwmmInputError, match="position"):
        task.set_target((0, 0))
    task.set_target((0.1, 0.0, 0.5), velocity=(0.0, 0.1, 0.0), frame="vehicle")
    assert task.active and not task.world
    np.testing.assert_allclose(task.target[:6], [0.1, 0, 0.5, 0, 0.1, 0])
    task.clear_target()
    assert not task.active
    with pytest.raises(TwmmInputError, match="kp"):
        EETaskGains(kp=0.0)


@pytest.mark.slow  # the acceptance runs on the Panda, several simulated seconds each
@pytest.mark.parametrize(("v", "push", "ee_rms_max"), [(0.5, 0.0, 0.02), (0.0, 40.0, 0.005)])
def test_reach_while_driving(v, push, ee_rms_max):
    """Issue 13: the Panda's end effector on a world-frame path while it drives a 1.5 m
    circle at 0.5 m/s (< 2 cm RMS), and on a world-fixed point while it stands and a 40 N
    push moves its base (< 5 mm RMS), the CoG task holding its target to < 3 mm RMS."""
    r, err, moved = reach_while_driving(v=v, push=push)
    assert not r.fallen and r.contact_event is None
    after = r.after(1.0)
    ee_rms = float(np.sqrt(np.mean(err[after] ** 2)))
    assert ee_rms < ee_rms_max, ee_rms  # measured 0.39 mm (driving), 0.86 mm (pushed 9.8 cm)
    cog_rms = float(np.sqrt(np.mean(r.cog_error() ** 2)))
    assert cog_rms < 3e-3, cog_rms  # measured 0.06, 0.37 mm
    if push:  # the base moved; in the vehicle frame, so did the end effector
        assert np.max(np.abs(r.x)) > 0.05
    else:  # the 7 cm offset was reached
        np.testing.assert_allclose(moved, (0.05, 0.03, -0.04), atol=2e-3)
