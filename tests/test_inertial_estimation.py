"""The inertial estimator (issue 25) on the paper robot's 3D model with the paper robot's
settings (the last tick's torques, no pitch-acceleration weighting, one first moment along each
link but the last; ``PAPER``): its regressor, what it learns at rest, its safety, and a
closed-loop run on a robot built otherwise than the controller believes."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from twmm_wbc.control.inertial_estimation import (
    InertialRLSConfig,
    SpatialInertialRLS,
    inertial_regressor,
    link_axes,
)
from twmm_wbc.control.interfaces import EstimatorInput
from twmm_wbc.control.registry import ESTIMATORS
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.loading import load_robot
from twmm_wbc.robot.state import State
from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import parse_scenario

POSTURES = [np.radians(q) for q in ([-30.0, 88.0, 55.0], [10.0, 40.0, -30.0], [-60.0, 110.0, 80.0])]
PITCHES = (0.02, 0.12, -0.1)
#: the plant's errors: link 1 and 2 masses x 1.15 and x 0.85, a payload 0.3 kg 3 cm along
#: the last link, the body's CoM 1 cm forward
LINK_FACTORS = (1.15, 0.85)
PAYLOAD, OFFSET, BODY_DX = 0.3, 0.03, 0.01
#: the paper robot's settings (what a controller driving it through its sagittal view takes)
PAPER = InertialRLSConfig(measurement="tick", weigh_pitch_accel=False, first_moments="along-links")
#: the rates at rest, nu = (v, dpsi, dq0, dq_arm)
REST = np.zeros(6)


def _qr(k: int) -> np.ndarray:
    """The chart c = (x, y, psi, q0, theta_r, theta_l, q_arm) at rest at posture k."""
    return np.concatenate(([0.0, 0.0, 0.0, PITCHES[k], 0.0, 0.0], POSTURES[k]))


def _estimator() -> SpatialInertialRLS:
    return SpatialInertialRLS(PAPER)


def _true_robot(axis: np.ndarray):
    """The robot as built: the errors above, set on the Pinocchio model directly."""
    r = load_robot().copy()
    m = r.model
    for f, j in zip(LINK_FACTORS, r.arm_ids[:2], strict=True):
        i = m.inertias[j]
        m.inertias[j] = pin.Inertia(i.mass * f, i.lever, i.inertia * f)
    b = m.inertias[r.pitch_id]
    m.inertias[r.pitch_id] = pin.Inertia(b.mass, b.lever + np.array([BODY_DX, 0.0, 0.0]), b.inertia)
    r.inertias_changed()
    r.set_payload(PAYLOAD, OFFSET * axis)
    return r


def _gravity_rows(robot, qr):
    """The reduced gravity torques on the pitch [N m] and on the arm joints [N m]."""
    g = robot.generalized_gravity(qr)
    return float(g[2]), g[3:]


def _rows(robot, qr):
    g_pitch, g_arm = _gravity_rows(robot, qr)
    return np.concatenate(([g_pitch], g_arm))


def test_registered_and_bad_fields_named():
    assert "inertial-rls" in ESTIMATORS
    for field in (
        "prior_link_factor",
        "prior_moment_factor",
        "apply_moment",
        "apply_body",
        "pitch_torque_std",
    ):
        with pytest.raises(TwmmInputError, match=field):
            InertialRLSConfig(**{field: -1.0})
    with pytest.raises(TwmmInputError, match="forgetting"):
        InertialRLSConfig(forgetting=1.5)
    for bad in (-0.1, float("nan"), "0.1"):
        with pytest.raises(TwmmInputError, match="pitch_noise_floor"):
            InertialRLSConfig(pitch_noise_floor=bad)
    assert InertialRLSConfig(pitch_noise_floor=0.0).pitch_noise_floor == 0.0
    for field, bad in (("measurement", "mean"), ("first_moments", "along"),
                       ("weigh_pitch_accel", 1)):  # fmt: skip
        with pytest.raises(TwmmInputError, match=field):
            InertialRLSConfig(**{field: bad})


def test_regressor_is_the_gravity_of_the_written_model():
    """Phi theta equals the change of the pitch and arm gravity torques that writing theta
    into the model makes (link masses, payload, body moment: each linear)."""
    r = load_robot()
    est = _estimator()
    est.bind(r.copy())
    # dm1..3, m, m d, the body's ds_x, ds_z, the first moments along links 1 and 2
    theta = np.array([0.12, -0.07, 0.03, 0.4, 0.008, 0.015, -0.01, 0.006, -0.004])
    est._write(theta)
    axes, lengths = link_axes(r, est.axis)
    np.testing.assert_allclose(lengths, [0.2, 0.2, 0.14], atol=1e-12)
    for k in range(3):
        qr = _qr(k)
        phi = inertial_regressor(est._base, r.q_pin(qr), est.axis, axes, np.zeros((4, 9)))
        np.testing.assert_allclose(_rows(est._robot, qr) - _rows(r, qr), phi @ theta,
                                   atol=1e-12)  # fmt: skip
    assert est._robot.arm_mass == pytest.approx(r.arm_mass + 0.12 - 0.07 + 0.03 + 0.4)
    assert est.log()["payload_offset"] == 0.0  # (nothing applied yet: the estimate's log)


def _static_input(true, k):
    """The estimator's input at rest at posture k: the torques that hold the true robot."""
    sig = EstimatorInput(np.zeros(3), np.zeros(3), 3)
    g_pitch, g_arm = _gravity_rows(true, _qr(k))
    sig.tau_arm[:] = g_arm
    sig.tau_w = -g_pitch  # the wheel motor's reaction holds the body
    return sig


def test_learns_the_static_errors_and_the_cog_error_drops():
    nominal = load_robot()
    r = nominal.copy()
    est = _estimator()
    est.bind(r)
    true = _true_robot(est.axis)
    est.reset(None, State.planar(q0=PITCHES[0], q=POSTURES[0].copy(), dq=np.zeros(3)))
    vr = REST
    period = est.config.period
    for k in range(150 * period):  # 150 updates, the posture changing every 10
        i = (k // (10 * period)) % 3
        est.update(_qr(i), vr, _static_input(true, i))
    # the model holds the estimate to within each parameter's resolution (apply_*); below,
    # the estimate itself, written into the model
    assert np.all(np.abs(est.applied - est.theta) <= est._res)
    est._write(est.theta)
    # what the torques identify: the arm's gravity torques (its augmented first moments) at
    # every posture, an unseen one too, to 2 mN m, and the pitch's at the postures seen, to 20 mN m
    unseen = np.concatenate(([0.0, 0.0, 0.0, 0.05, 0.0, 0.0], np.radians([20.0, -50.0, 90.0])))
    for qr in (_qr(0), _qr(1), _qr(2), unseen):
        np.testing.assert_allclose(_gravity_rows(r, qr)[1], _gravity_rows(true, qr)[1], atol=2e-3)
    for k in range(3):
        assert _gravity_rows(r, _qr(k))[0] == pytest.approx(_gravity_rows(true, _qr(k))[0],
                                                             abs=2e-2)  # fmt: skip
    # the body's moment across its axis, to 2 g m (along the axis it merges with the arm's
    # mass times l0: docs/inertial-estimation.md)
    assert est.theta[5] == pytest.approx(nominal.body_mass * BODY_DX, abs=2e-3)
    assert est.converged and est.rejected == 0
    # the arm CoG the CoG task holds: its error falls to under a third (the arm's total mass,
    # which it divides by, is not identifiable)
    v = REST
    err = max(np.abs(r.arm_cog(_qr(k), v).pos - true.arm_cog(_qr(k), v).pos).max()
              for k in range(3))  # fmt: skip
    err0 = max(np.abs(nominal.arm_cog(_qr(k), v).pos - true.arm_cog(_qr(k), v).pos).max()
               for k in range(3))  # fmt: skip
    assert err < 0.3 * err0
    log = est.log()
    assert {"link1_dm", "payload_mass", "body_dsx", "body_dsx_var", "payload_mass_var"} <= set(log)
    assert 0.0 < log["body_dsx_var"] < est.config.prior_std_body**2


def test_light_links_are_learnt_not_rejected_as_a_negative_payload():
    """Links 2 and 3 lighter than modelled and no payload: the unbounded least squares read a
    negative payload; the estimate is the one with the payload's mass at 0, applied (before,
    every estimate was rejected and the model stayed nominal)."""
    nominal = load_robot()
    r = nominal.copy()
    est = _estimator()
    est.bind(r)
    true = nominal.copy()
    m = true.model
    for f, j in zip((0.8, 0.8), true.arm_ids[1:], strict=True):
        i = m.inertias[j]
        m.inertias[j] = pin.Inertia(i.mass * f, i.lever, i.inertia * f)
    true.inertias_changed()
    est.reset(None, State.planar(q0=PITCHES[0], q=POSTURES[0].copy(), dq=np.zeros(3)))
    vr, period = REST, est.config.period
    for k in range(150 * period):
        i = (k // (10 * period)) % 3
        est.update(_qr(i), vr, _static_input(true, i))
    n = r.n_arm
    assert est.rejected == 0 and est.applied[n] == 0.0 == est.theta[n]
    for qr in (_qr(0), _qr(1), _qr(2)):  # the model's arm gravity is the robot's, to 3 mN m
        np.testing.assert_allclose(_gravity_rows(r, qr)[1], _gravity_rows(true, qr)[1], atol=3e-3)


def test_a_nan_never_reaches_the_model():
    r = load_robot().copy()
    est = _estimator()
    est.bind(r)
    true = _true_robot(est.axis)
    est.reset(None, State.planar(q0=PITCHES[0], q=POSTURES[0].copy(), dq=np.zeros(3)))
    sig = _static_input(true, 0)
    vr = REST
    for _ in range(1000):
        est.update(_qr(0), vr, sig)
    good = est.applied.copy()
    inertias = [r.model.inertias[j].copy() for j in range(r.model.njoints)]
    sig.tau_w = np.nan
    for _ in range(200):
        assert not est.update(_qr(0), vr, sig)
    sig.tau_w, sig.tau_arm[0] = 0.0, np.inf
    for _ in range(200):
        assert not est.update(_qr(0), vr, sig)
    sig.tau_arm[:] = 1e6  # absurd: out of bounds, never applied
    for _ in range(200):
        est.update(_qr(0), vr, sig)
    np.testing.assert_array_equal(est.applied, good)
    for j, inert in enumerate(inertias):
        assert r.model.inertias[j] == inert
    assert est.rejected > 0 and np.isfinite(list(est.log().values())).all()
    nan_rate = np.full(6, np.nan)
    assert not any(est.update(_qr(0), nan_rate, sig) for _ in range(100))


SCENARIO = {
    "name": "model-errors-point",
    "duration": 12.0,
    "initial": {"q0_deg": 0.0, "q_deg": [-30.0, 88.0, 55.0]},
    "commands": {
        "q0": {"kind": "constant", "value": 0.0, "unit": "deg"},
        "x_cog": {"kind": "sine", "amplitude": 0.048, "frequency": 0.1, "start": 3.0,
                  "stop": 8.0},
        "z_cog": {"kind": "hold"},
    },
    "controller": {"balancer": "backstepping", "arm_task": "cog"},
    "plant": {"body_mass": 8.4, "link_masses": [1.25, 0.7, 0.29], "l0": 0.18, "payload": 0.3},
}  # fmt: skip


@pytest.mark.slow
def test_closed_loop_cog_error_drops_against_the_payload_estimator():
    """A robot heavier than its model in the body, link 1 and the payload, lighter in link 2:
    the true CoG x RMS after 3 s (issue 25's window) falls from 1.57 mm (payload only) to
    0.80 mm. (After 1 s it is 1.67 against 1.45 mm: the inertial estimator applies its first
    estimate 0.5 s later, after 10 steady updates of 50 ms.)"""
    rms = {}
    for est in ("payload-rls", "inertial-rls"):
        data = {**SCENARIO, "controller": {**SCENARIO["controller"], "estimator": est}}
        res = run_scenario(parse_scenario(data))
        assert not res.log.fallen
        rms[est] = res.metrics["cog_x_err_rms_after3_mm"]
    assert rms["inertial-rls"] < 1.0 < 1.4 < rms["payload-rls"]


def _parameter_names(est: SpatialInertialRLS) -> list[str]:
    """The log's names of the estimator's parameters, in theta's order."""
    n = est._robot.n_arm
    return ([f"link{k + 1}_dm" for k in range(n)]
            + ["payload_mass", "payload_moment", "body_dsx", "body_dsz"]
            + [f"link{k + 1}_ds" for k in range(n - 1)])  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("name", ["exp1", "exp2", "exp3"])
def test_the_paper_runs_are_unchanged_with_it_on(name):
    """issue 25: the paper's experiments with the estimator on change by < 5 % from it off
    (the pitch errors, the CoG x RMS after 1 s and after 3 s, the issue's window); where the
    controller's model is the robot (exp1, exp2), nothing changes at all: no parameter moves by
    more than its resolution at any tick. (exp3's controller believes a wrong l0, 0.09 m: the
    estimator learns it as the body's moment, 6 g m. Its CoG x RMS after 1 s went 0.093 ->
    0.110 mm, +18 %, while the controller's start was learnt and only its first estimate was
    held back; with the start left out, learn_after, it is 0.092 mm.)"""
    from twmm_wbc.sim.scenario.parse import load_scenario

    off = run_scenario(load_scenario(name), estimator=None).metrics
    res = run_scenario(load_scenario(name), estimator="inertial-rls", keep_rows=None)
    on = res.metrics
    keys = ["pitch_err_rms_deg", "pitch_err_max_deg", "cog_x_err_rms_after3_mm", "cog_x_err_rms_mm"]
    for key in keys:
        if np.isfinite(off[key]):
            assert on[key] == pytest.approx(off[key], rel=0.05), key
    if name != "exp3":
        est = res.controller.estimator
        for key, resolution in zip(_parameter_names(est), est._res, strict=True):
            assert np.max(np.abs(res.log.columns[key])) <= resolution, key


def _numpy_update(lam, b, lam0, phi, w, u, s2, y, f, hold):
    """The update of ``_rls_update`` written with NumPy's inverse: W the inverse of the
    covariance diag(1 / w) + s2 u u^T, the payload held at 0 when its estimate is negative."""
    W = np.linalg.inv(np.diag(1.0 / w) + s2 * np.outer(u, u))
    lam = f * lam + phi.T @ W @ phi + (1.0 - f) * lam0
    b = f * b + phi.T @ W @ y
    P = np.linalg.inv(lam)
    theta = P @ b
    if theta[hold] < 0.0:
        keep = np.delete(np.arange(len(b)), hold)
        theta = np.zeros(len(b))
        theta[keep] = np.linalg.solve(lam[np.ix_(keep, keep)], b[keep])
    return lam, b, P, theta


@pytest.mark.parametrize("s2", [0.0, 2.5])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_the_compiled_update_is_the_weighted_least_squares(s2, sign):
    """One update of the compiled kernel (information, covariance, estimate, and the
    payload-held solve when the payload's mass comes out negative) against NumPy's, with the
    measurement's error along u weighted out (s2 > 0) or not (s2 = 0: W = diag(w))."""
    from twmm_wbc.control.inertial_estimation import _rls_update

    rng = np.random.default_rng(4)
    npar, rows, hold = 9, 4, 3
    A = rng.normal(size=(npar, npar))
    lam0 = np.diag(rng.uniform(1.0, 5.0, npar))
    lam = A @ A.T + lam0
    b = rng.normal(size=npar)
    phi, y = rng.normal(size=(rows, npar)), rng.normal(size=rows)
    w, u = rng.uniform(0.5, 2.0, rows), rng.normal(size=rows)
    # the payload's mass of the sign asked: b chosen so that P b has it
    b[hold] += sign * 50.0
    ref = _numpy_update(lam, b, lam0, phi, w, u, s2, y, 0.97, hold)
    assert (ref[3][hold] == 0.0) == (sign < 0.0)
    work = (np.zeros((npar, npar)), np.zeros(npar), np.zeros((npar - 1, npar - 1)),
            np.zeros((npar - 1, npar - 1)), np.zeros(npar - 1))  # fmt: skip
    P, theta = np.zeros((npar, npar)), np.zeros(npar)
    lam_k, b_k, theta0 = lam.copy(), b.copy(), rng.normal(size=npar)
    res, ok = _rls_update(lam_k, b_k, lam0, phi, w, u, s2, y, 0.97, theta0, hold, *work, P,
                          theta)  # fmt: skip
    assert ok
    assert res == pytest.approx(np.max(np.abs(y - phi @ theta0)), rel=1e-12)
    for got, want in zip((lam_k, b_k, P, theta), ref, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def test_the_compiled_update_refuses_an_information_that_is_not_positive_definite():
    from twmm_wbc.control.inertial_estimation import _rls_update

    n = 3
    lam = -np.eye(n)
    P, theta = np.full((n, n), 7.0), np.full(n, 7.0)
    work = (np.zeros((n, n)), np.zeros(n), np.zeros((n - 1, n - 1)), np.zeros((n - 1, n - 1)),
            np.zeros(n - 1))  # fmt: skip
    _, ok = _rls_update(lam, np.zeros(n), np.zeros((n, n)), np.zeros((1, n)), np.ones(1),
                        np.zeros(1), 0.0, np.zeros(1), 1.0, np.zeros(n), 0, *work, P,
                        theta)  # fmt: skip
    assert not ok
    assert np.all(P == 7.0) and np.all(theta == 7.0)  # not written


def test_the_pitch_accelerations_noise_is_tracked_from_its_changes_between_windows():
    """A mean pitch acceleration that flips between +a and -a (a noisy pitch rate) reads as a
    variance of (2 a)^2 / 2; a steady one decays towards 0; a non-finite one is skipped."""
    from twmm_wbc.control.inertial_estimation import _track_noise

    var, a, prev = np.zeros(1), 1.5, np.zeros(3)
    for k in range(200):
        ar = np.array([0.0, 0.0, a if k % 2 else -a])
        _track_noise(ar, prev, 2, var, 0.1)
        prev = ar
    assert var[0] == pytest.approx(0.5 * (2 * a) ** 2, rel=1e-6)
    before = var[0]
    _track_noise(np.array([0.0, 0.0, np.nan]), prev, 2, var, 0.1)
    assert var[0] == before
    for _ in range(200):
        _track_noise(prev, prev, 2, var, 0.1)
    assert var[0] < 1e-6 * before
