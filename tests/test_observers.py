"""Disturbance observers (eq. 45) and the wheel DOB (eq. 5-6)."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import TwmmInputError
from twmm_wbc.control.command import Torques
from twmm_wbc.control.observers import DisturbanceObserver, WheelDOB, wheel_nominal_inertia


def simulate(J, Jn, cutoff, dist, a_ref, dt=1e-3, n=3000):
    """A pure inertia J with a disturbance torque dist(t), driven through a DOB."""
    dob = DisturbanceObserver([Jn], cutoff, dt)
    v, accs = 0.0, []
    for k in range(n):
        tau = dob.command(np.array([a_ref]), np.array([v]))
        dob.applied(tau)
        acc = (tau[0] - dist(k * dt)) / J
        v += acc * dt
        accs.append(acc)
    return np.array(accs), dob


def test_constant_disturbance_is_rejected():
    accs, dob = simulate(J=0.5, Jn=0.5, cutoff=80.0, dist=lambda t: 2.0, a_ref=1.0)
    assert accs[-1] == pytest.approx(1.0, abs=1e-6)
    assert dob.d_hat[0] == pytest.approx(2.0, abs=1e-5)


def test_wrong_nominal_still_tracks_slow_references():
    """An inertia error is a disturbance too: the DOB absorbs it at low frequency."""
    accs, _ = simulate(J=0.8, Jn=0.5, cutoff=80.0, dist=lambda t: 0.3, a_ref=2.0)
    assert accs[-1] == pytest.approx(2.0, rel=1e-4)


def test_discretisation_is_exact_for_held_input():
    """The estimate follows a step disturbance as 1 - e^{-g t} at the samples."""
    g, dt = 50.0, 1e-3
    dob = DisturbanceObserver([1.0], g, dt)
    v = 0.0
    est = []
    for _ in range(200):
        tau = dob.command(np.array([0.0]), np.array([v]))
        dob.applied(tau)
        acc = tau[0] - 1.0  # unit step disturbance, J = Jn = 1
        v += acc * dt
        est.append(dob.d_hat[0])
    # a first-order loop: estimate rises monotonically to 1 with time constant ~1/g
    assert est[-1] == pytest.approx(1.0, abs=1e-3)
    assert np.all(np.diff(est) >= -1e-12)
    k63 = int(np.argmax(np.asarray(est) >= 1 - np.exp(-1.0)))
    assert abs(k63 * dt - 1.0 / g) < 3 * dt


def test_bad_parameters_are_named():
    with pytest.raises(TwmmInputError, match="nominal"):
        DisturbanceObserver([0.0], 10.0, 1e-3)
    with pytest.raises(TwmmInputError, match="cutoff"):
        DisturbanceObserver([1.0], -10.0, 1e-3)
    with pytest.raises(TwmmInputError, match="dt"):
        DisturbanceObserver([1.0], 10.0, 0.0)
    with pytest.raises(TwmmInputError, match="cutoff_translational"):
        WheelDOB(0.2, 0.86, 0.1, 0.1, cutoff_translational=0.0)


def test_wheel_dob_maps_translation_and_rotation():
    dob = WheelDOB(0.2, 0.86, nominal_translational=0.1, nominal_rotational=0.3)
    tr, tl = dob.torques(dv=1.0, dw=0.0, dtheta_r=0.0, dtheta_l=0.0)
    assert tr == pytest.approx(tl)
    assert tr + tl == pytest.approx(0.1 * 1.0 / 0.2)  # J_n * (dv / R), both wheels
    dob.reset()
    tr, tl = dob.torques(dv=0.0, dw=1.0, dtheta_r=0.0, dtheta_l=0.0)
    assert tr == pytest.approx(-tl)
    assert tr - tl == pytest.approx(0.3 * 0.86 / (2 * 0.2))  # eq. 6, differential channel


def test_model_nominal_inertia_and_true_coupling(robot, table4):
    """The wheel feels far less than (M + m0 + m_d) R^2; the true coupling is ~1.16, not 1.43."""
    M = robot.mass_matrix(np.concatenate(([0.0, 0.0], table4)))
    j_n, beta = wheel_nominal_inertia(M)
    assert beta == pytest.approx(1.16, abs=0.01)
    assert 0.2 / 0.14 == pytest.approx(1.43, abs=0.01)
    paper = 11.35 * 0.2**2
    assert j_n < 0.3 * paper
    # Check on the plant: hold the arm (solve for the arm torques that give zero arm
    # acceleration) and push the wheels with 1 N m; the wheels accelerate by 1 / J_n more.
    from twmm_wbc import State
    from twmm_wbc.sim import Plant

    p = Plant(robot)
    p.reset(State.planar(q=table4, dq=np.zeros(3)))
    qr, vr = p.reduced_state()
    h = robot.nonlinear_effects(qr, vr)

    def held(tau_w):
        A = np.zeros((5, 5))
        A[:, :2] = M[:, :2]
        A[2:, 2:] = -np.eye(3)
        sol = np.linalg.solve(A, np.array([tau_w, -tau_w, 0.0, 0.0, 0.0]) - h)
        acc = p.acceleration(Torques.sagittal(tau_w, sol[2:]))
        np.testing.assert_allclose(acc[2:], 0.0, atol=1e-9)  # the arm is really held
        return acc

    a1, a0 = held(1.0), held(0.0)
    assert a1[0] - a0[0] == pytest.approx(1.0 / j_n, rel=1e-9)
    assert a1[1] - a0[1] == pytest.approx(-beta * (a1[0] - a0[0]), rel=1e-9)


def test_clipped_wheel_torques_equal_torques_clip_and_feedback():
    """The one-call wheel DOB of the controller equals torques(), a clip and applied()."""
    rng = np.random.default_rng(5)
    a = WheelDOB(0.2, 0.86, 0.1, 0.3)
    b = WheelDOB(0.2, 0.86, 0.1, 0.3)
    for _ in range(200):
        dv, dw, vr, vl = rng.normal(size=4) * (20.0, 5.0, 3.0, 3.0)
        tr, tl = a.torques(dv, dw, vr, vl)
        tr, tl = float(np.clip(tr, -5.0, 5.0)), float(np.clip(tl, -5.0, 5.0))
        a.applied(tr, tl)
        assert b.clipped_torques(dv, dw, vr, vl, 5.0) == pytest.approx((tr, tl), abs=1e-12)
    np.testing.assert_allclose(a.dob.d_hat, b.dob.d_hat, atol=1e-12)
    assert np.abs(a.dob.d_hat).max() > 0.1  # the clip was active and the DOB saw it


def test_dob_inputs_are_checked():
    dob = DisturbanceObserver([1.0, 2.0], 10.0, 1e-3)
    with pytest.raises(TwmmInputError, match="v"):
        dob.command(np.zeros(2), [0.0, 1.0, 2.0])
    with pytest.raises(TwmmInputError, match="a_ref"):
        dob.command([0.0], np.zeros(2))
    out = dob.command([1.0, 1.0], [0.0, 0.0])  # lists are accepted
    assert out.tolist() == [1.0, 2.0]
