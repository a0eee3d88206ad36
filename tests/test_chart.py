"""The reduced coordinates' maps against plain NumPy and Pinocchio (the oracles live here)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import random_state

from twmm_wbc import TwmmInputError
from twmm_wbc.robot.reduction import _congruence, _project, _reduce_dynamics
from twmm_wbc.sim.plant.sagittal_assembly import _pin_state

RNG = np.random.default_rng(2468)


def symmetric(A):
    """The symmetric matrix whose upper triangle Pinocchio filled."""
    return np.triu(A) + np.triu(A, 1).T


def test_S_is_rolling_without_slip(robot):
    """v = S vr: x = R theta_w, each wheel turns by theta_w - q0 relative to the body."""
    vr = RNG.normal(size=robot.n)
    v = robot.S @ vr
    assert v[robot.idx_x] == pytest.approx(robot.R * vr[0])
    assert v[robot.idx_pitch] == vr[1]
    np.testing.assert_allclose(v[robot.idx_wheels], vr[0] - vr[1], atol=0)
    np.testing.assert_array_equal(v[robot.idx_arm], vr[2:])


def test_chart_to_q_is_pinocchio_integrate(robot):
    """The chart is the displacement from Pinocchio's neutral configuration."""
    m = robot.model
    for _ in range(10):
        y = RNG.uniform(-4.0, 4.0, m.nv)
        expected = pin.integrate(m, pin.neutral(m), y)
        np.testing.assert_allclose(robot.chart_to_q(y), expected, atol=1e-14)
        out = np.zeros(m.nq)
        assert robot.chart_to_q(list(y), out) is out
        np.testing.assert_allclose(out, expected, atol=1e-14)


def test_q_and_v_of_the_reduced_state(robot):
    for _ in range(10):
        qr, vr = random_state(RNG, robot, 3.0)
        expected = pin.integrate(robot.model, pin.neutral(robot.model), robot.S @ qr)
        np.testing.assert_allclose(robot.q_pin(qr), expected, atol=1e-14)
        q, v = robot.chart.qv(qr, vr)
        np.testing.assert_array_equal(q, robot.q_pin(qr))
        np.testing.assert_allclose(v, robot.S @ vr, atol=1e-15)


def test_reduced_dynamics_equal_numpy_products(robot):
    """S^T M S, S^T h, S^T g and S^T C S through the kernels equal the NumPy products."""
    m, d = robot.model, robot.model.createData()
    S = robot.S
    for _ in range(10):
        qr, vr = random_state(RNG, robot)
        q, v = robot.q_pin(qr), S @ vr
        M = symmetric(pin.crba(m, d, q).copy())
        h = pin.nonLinearEffects(m, d, q, v).copy()
        g = pin.computeGeneralizedGravity(m, d, q).copy()
        C = pin.computeCoriolisMatrix(m, d, q, v).copy()
        np.testing.assert_allclose(robot.mass_matrix(qr), S.T @ M @ S, rtol=0, atol=1e-13)
        np.testing.assert_allclose(robot.nonlinear_effects(qr, vr), S.T @ h, rtol=0, atol=1e-12)
        np.testing.assert_allclose(robot.generalized_gravity(qr), S.T @ g, rtol=0, atol=1e-12)
        np.testing.assert_allclose(robot.coriolis_matrix(qr, vr), S.T @ C @ S, atol=1e-12)
        t = robot.terms(qr, vr)
        np.testing.assert_allclose(t.M, S.T @ M @ S, rtol=0, atol=1e-13)
        np.testing.assert_allclose(t.h, S.T @ h, rtol=0, atol=1e-12)


def test_congruence_reads_only_the_upper_triangle(robot):
    c = robot.chart
    A = RNG.normal(size=(c.nv, c.nv))
    np.testing.assert_allclose(c.congruence(A, upper=False), c.S.T @ A @ c.S, atol=1e-13)
    np.testing.assert_allclose(c.congruence(A, upper=True), c.S.T @ symmetric(A) @ c.S, atol=1e-13)
    np.testing.assert_allclose(c.project(A[0]), c.S.T @ A[0], atol=1e-14)


def test_compiled_kernels_compute_what_their_source_says(robot):
    c = robot.chart
    qr, vr = random_state(RNG, robot)
    A, b = RNG.normal(size=(c.nv, c.nv)), RNG.normal(size=c.nv)
    q, v, q_py, v_py = np.zeros(c.nq), np.zeros(c.nv), np.zeros(c.nq), np.zeros(c.nv)
    _pin_state(c.S, qr, vr, c.lin, c.rot, q, v)
    _pin_state.py_func(c.S, qr, vr, c.lin, c.rot, q_py, v_py)
    np.testing.assert_allclose(q, q_py, atol=1e-15)
    np.testing.assert_allclose(v, v_py, atol=1e-15)
    for upper in (True, False):
        out, out_py = np.zeros((c.n, c.n)), np.zeros((c.n, c.n))
        _congruence(A, c.s_idx, c.s_val, upper, out)
        _congruence.py_func(A, c.s_idx, c.s_val, upper, out_py)
        np.testing.assert_allclose(out, out_py, atol=1e-14)
    hr, hr_py = np.zeros(c.n), np.zeros(c.n)
    _project(b, c.s_idx, c.s_val, hr)
    _project.py_func(b, c.s_idx, c.s_val, hr_py)
    np.testing.assert_allclose(hr, hr_py, atol=1e-15)
    Mr, hr2 = np.zeros((c.n, c.n)), np.zeros(c.n)
    _reduce_dynamics(A, b, c.s_idx, c.s_val, Mr, hr2)
    np.testing.assert_array_equal(Mr, c.congruence(A, upper=True))
    np.testing.assert_array_equal(hr2, hr)


def test_bad_shapes_are_named_and_nan_passes(robot):
    with pytest.raises(TwmmInputError, match="y"):
        robot.chart_to_q(np.zeros(3))
    with pytest.raises(TwmmInputError, match="out"):
        robot.chart_to_q(np.zeros(robot.model.nv), np.zeros(2))
    with pytest.raises(TwmmInputError, match="qr"):
        robot.q_pin(np.zeros(robot.n + 1))
    with pytest.raises(TwmmInputError, match="vr"):
        robot.nonlinear_effects(np.zeros(robot.n), [0.0])
    # a logged fall may hold NaN: the maps pass it on rather than refuse it
    assert np.isnan(robot.q_pin(np.full(robot.n, np.nan))).all()
