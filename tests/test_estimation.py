"""The payload estimator (issue 14): its model, its safety, and the closed-loop figures."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from twmm_wbc.control.command import Command
from twmm_wbc.control.controller import Controller
from twmm_wbc.control.estimation import SpatialPayloadRLS, payload_axis, payload_regressor
from twmm_wbc.control.interfaces import EstimatorInput
from twmm_wbc.control.payload_config import PayloadRLSConfig
from twmm_wbc.control.registry import ESTIMATORS
from twmm_wbc.robot.loading import load_robot
from twmm_wbc.robot.state import State
from twmm_wbc.sim.plant.sagittal import PayloadEvent, Plant
from twmm_wbc.sim.plant.sagittal_model import sagittal_model
from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import load_scenario

POSTURE = np.radians([-30.0, 88.0, 55.0])
QR = np.concatenate(([0.0, 0.02], POSTURE))


def test_registered():
    assert "payload-rls" in ESTIMATORS


def test_regressor_is_the_payload_gravity():
    r = sagittal_model(load_robot())
    axis = payload_axis(r)
    q = r.q_pin(QR)
    phi = payload_regressor(r.model, r.model.createData(), q, r.ee_frame, axis, r.idx_arm,
                            r.gravity, np.zeros((3, 2)))  # fmt: skip
    g0 = r.generalized_gravity(QR)[2:]
    for m, d in ((0.5, 0.0), (0.8, 0.05), (0.3, -0.04)):
        c = r.copy()
        c.set_payload(m, d * axis)
        np.testing.assert_allclose(c.generalized_gravity(QR)[2:] - g0, phi @ [m, m * d],
                                   atol=1e-12)  # fmt: skip


def test_set_payload_keeps_the_caches_and_the_original():
    r = sagittal_model(load_robot())
    c = r.copy()
    c.set_payload(0.7, (0.0, 0.0, 0.01))
    arm, total = c.arm_mass, c.total_mass
    c._mass_properties()
    assert (arm, total) == pytest.approx((c.arm_mass, c.total_mass), abs=1e-12)
    assert c.arm_mass == pytest.approx(r.arm_mass + 0.7)
    assert r.arm_cog(QR, np.zeros(5)).pos == pytest.approx(
        sagittal_model(load_robot()).arm_cog(QR, np.zeros(5)).pos
    )
    c.set_payload(0.0)
    np.testing.assert_allclose(c.generalized_gravity(QR), r.generalized_gravity(QR), atol=1e-12)
    w = r.with_payload(0.4)
    c.set_payload(0.4)
    np.testing.assert_allclose(c.arm_cog(QR, np.zeros(5)).pos, w.arm_cog(QR, np.zeros(5)).pos)


def _static_input(robot, mass):
    """The estimator's input at rest with a payload ``mass`` the model lacks."""
    sig = EstimatorInput(np.zeros(3), np.zeros(3), 3)
    sig.tau_arm[:] = robot.with_payload(mass).generalized_gravity(QR)[2:]
    return sig


@pytest.mark.parametrize("measurement", ["tick", "window"])
def test_learns_a_static_payload_and_never_applies_nan(measurement):
    """On the paper robot's 3D model at rest, with either measurement (the same at rest)."""
    r = load_robot().copy()
    est = SpatialPayloadRLS(PayloadRLSConfig(measurement=measurement))
    est.bind(r)
    meas = State(q0=QR[1], q=POSTURE.copy(), dq=np.zeros(3))
    est.reset(None, meas)
    sig = _static_input(sagittal_model(load_robot()), 0.6)
    c, vr = meas.chart(), np.zeros(r.n)  # the chart (x, y, psi, q0, wheels, arm), rates
    rate = est.config.max_mass_rate
    for k in range(1, 1001):
        est.update(c, vr, sig)
        # the applied mass follows the estimate at most max_mass_rate fast (2 kg/s: 0.3 s)
        assert est.mass <= rate * k * 1e-3 + 1e-12
        if k == 150:  # the estimate is there, the applied mass still on its way
            assert est.estimate == pytest.approx(0.6, abs=1e-3) and not est.converged
    assert est.mass == pytest.approx(0.6, abs=est.config.apply_mass)
    assert est.converged
    assert r.payload_mass == est.mass
    good = est.mass
    sig.tau_arm[1] = np.nan  # a non-finite torque (e.g. from a NaN disturbance estimate)
    for _ in range(100):
        assert not est.update(c, vr, sig)
    assert est.mass == good and r.payload_mass == good and est.rejected > 0
    assert np.isfinite(list(est.log().values())).all()
    sig.tau_arm[:] = 1e6  # an absurd torque: out of bounds, never applied
    for _ in range(100):
        est.update(c, vr, sig)
    assert est.mass == good and r.payload_mass == good


def test_controller_log_and_own_model():
    r = load_robot()
    ctrl = Controller(r, sagittal=True, estimator="payload-rls", arm_task="cog")
    assert ctrl.robot is not r
    meas = State.planar(q=POSTURE.copy(), dq=np.zeros(3))
    ctrl.reset(meas)
    ctrl.step(meas)
    log = ctrl.log()
    for key in ("payload_mass", "payload_offset", "payload_var_mass", "payload_var_moment",
                "payload_converged"):  # fmt: skip
        assert key in log
    off = Controller(r, sagittal=True, estimator=None)
    # the robot as given; with an estimator the controller's own copy
    assert off.robot is r and off.planar_robot is None and off.estimator is None
    assert off.robot is off._nominal_robot and ctrl.robot is not ctrl._nominal_robot
    on = Controller(r, sagittal=True).estimator
    assert isinstance(on, SpatialPayloadRLS)  # on by default ("auto")
    # "auto": on with the CoG tasks, and with the posture hold in velocity mode
    assert isinstance(Controller(r, sagittal=True, arm_task="cog", estimator="auto").estimator,
                      SpatialPayloadRLS)  # fmt: skip
    hold = Controller(r, sagittal=True, estimator="auto")
    assert isinstance(hold.estimator, SpatialPayloadRLS) and hold._estimate_in_velocity_mode_only
    # the one estimator, on the controller's 3D model; the paper robot's measurement by default
    assert ctrl.estimator.measurement == "tick" and ctrl.estimator._robot is ctrl.robot


def _exp1(payload, **options):
    sc = dataclasses.replace(load_scenario("exp1"), payload=payload)
    res = run_scenario(sc, **options)
    t = res.log["t"]
    k = t >= 3.0
    ex = res.log["x_cog"][k] - res.log["x_cog_cmd"][k]
    return res, 1e3 * float(np.sqrt(np.mean(ex**2)))


@pytest.mark.slow
@pytest.mark.parametrize(("payload", "rms_mm", "pitch_deg"), [(0.5, 3.0, 0.5), (1.0, 5.0, 0.5)])
def test_exp1_with_an_unknown_payload(payload, rms_mm, pitch_deg):
    res, rms = _exp1(payload, estimator="payload-rls")
    assert not res.log.fallen
    assert rms < rms_mm
    assert res.metrics["pitch_err_max_deg"] < pitch_deg
    assert res.controller.estimator.mass == pytest.approx(payload, rel=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["exp1", "exp2", "exp3"])
@pytest.mark.parametrize("estimator", ["payload-rls", "auto"])
def test_no_payload_changes_little(name, estimator):
    """With no payload the estimate stays within 0.01 kg of zero and the figures move < 5%,
    for "payload-rls" and for "auto"."""
    sc = load_scenario(name)
    off = run_scenario(sc, estimator=None)
    on = run_scenario(sc, estimator=estimator)
    if on.controller.estimator is None:  # pragma: no cover - the shipped robot has an ee
        pytest.fail(f"{estimator!r} builds no estimator for the shipped robot")
    # over the whole run, not only at its end: the mass the model carries; the raw
    # least-squares mass once the start is past (apply_after updates: it learns from the
    # controller's own start-up, e.g. 0.043 kg at 0.04 s in exp2, and applies none of it)
    assert np.max(np.abs(on.log["payload_mass"])) <= 0.01
    cfg = on.controller.estimator.config
    k = on.log["t"] >= cfg.apply_after * cfg.period * sc.dt
    assert np.max(np.abs(on.log["payload_estimate"][k])) <= 0.01
    for key in ("pitch_err_rms_deg", "cog_x_err_rms_mm", "pitch_err_max_deg", "cog_x_err_max_mm"):
        a, b = off.metrics[key], on.metrics[key]
        if np.isfinite(a):
            assert abs(b - a) <= 0.05 * abs(a) + 1e-9, (key, a, b)


@pytest.mark.slow
def test_station_keeping_through_a_grasp_and_a_release():
    robot = load_robot()
    plant = Plant(robot, payloads=[PayloadEvent(0.5, start=4.0, stop=10.0)])
    ctrl = Controller(robot, sagittal=True, estimator="payload-rls")
    init = State.planar(q=POSTURE.copy(), dq=np.zeros(3))
    plant.reset(init)
    ctrl.reset(init)
    cmd = Command(v=0.0)
    t, m, x, dx = [], [], [], []
    for k in range(16001):
        st = plant.state
        tau = ctrl.step(st, cmd)
        t.append(k * 1e-3)
        m.append(ctrl.estimator.mass)
        x.append(st.x)
        dx.append(st.dx)
        plant.step(tau)
    t, m, x, dx = map(np.asarray, (t, m, x, dx))
    assert not ctrl.fallen
    for ev, end, truth in ((4.0, 10.0, 0.5), (10.0, 16.0, 0.0)):
        w = (t >= ev + 1.5) & (t < end)
        assert np.max(np.abs(m[w] - truth)) <= 0.05 * 0.5
        w = (t >= ev + 2.0) & (t < end)
        assert np.max(np.abs(x[w])) < 0.1
        assert np.max(np.abs(dx[w])) < 0.02


def test_cog_equilibrium_is_the_posture_equilibrium_at_its_cog():
    """Holding the arm CoG where the held posture puts it at the posture's equilibrium pitch
    gives that pitch back (fix 1: the CoG task's equilibrium: the controller's with "cog"),
    also with a payload."""
    from twmm_wbc.control.joint_hold import JointHold

    loaded = load_robot()
    loaded.set_payload(0.5)  # (the point mass with_payload adds, on the Robot)
    for r, robot in ((sagittal_model(load_robot()), load_robot()),
                     (sagittal_model(load_robot()).with_payload(0.5), loaded)):  # fmt: skip
        q0 = r.static_equilibrium_pitch(POSTURE)
        qr = np.concatenate(([0.0, q0], POSTURE))
        x_cog = r.arm_cog(qr, np.zeros(5)).pos[0]
        assert r.cog_equilibrium_pitch(x_cog) == pytest.approx(q0, abs=1e-12)
        assert JointHold(3).equilibrium_pitch(r, qr) == pytest.approx(q0, abs=1e-15)
        ctrl = Controller(robot, sagittal=True, arm_task="cog", estimator=None)
        ctrl.reset(State.planar(q0=q0, q=POSTURE, dq=np.zeros(3)))
        assert ctrl.q0_eq == pytest.approx(q0, abs=1e-12)
    # the whole CoM over the axle: m_body x_body + m_arm x_cog = 0
    r = sagittal_model(load_robot())
    q0 = r.cog_equilibrium_pitch(0.02)
    cx, cz = r.body_com
    assert r.body_mass * (cx * np.cos(q0) + cz * np.sin(q0)) + r.arm_mass * 0.02 == (
        pytest.approx(0.0, abs=1e-12)
    )


def _readme_example():
    from pathlib import Path

    from twmm_wbc.sim.scenario.parse import parse_scenario, tomllib

    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    block = readme.split("### Scenario files")[1].split("```toml")[1].split("```")[0]
    return parse_scenario(tomllib.loads(block))


@pytest.mark.slow
def test_the_readme_example_meets_its_targets_with_the_estimator():
    """0.2 kg payload, l0 = 0.09 m believed, v step, CoG sine, a push, 60 Hz noisy pitch:
    x_cog RMS < 3 mm from 3 s (measured 2.12 mm) and |dx - v| < 0.05 m/s from 3 s except the
    2 s after the push (measured 0.0488 m/s, at 7.055 s: the push's tail)."""
    res = run_scenario(_readme_example(), estimator="auto")
    log = res.log
    t = log["t"]
    assert not log.fallen
    k = t >= 3.0
    rms = float(np.sqrt(np.mean((log["x_cog"][k] - log["x_cog_cmd"][k]) ** 2)))
    assert rms < 3e-3
    w = k & ~((t >= 5.0) & (t < 7.0))
    assert np.max(np.abs(log["dx"][w] - log["v_cmd"][w])) < 0.05
    assert res.controller.estimator.mass == pytest.approx(0.2, abs=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("estimator", [None, "payload-rls"])
def test_station_keeping_with_the_cog_task(estimator):
    """Velocity mode leans about the equilibrium the CoG task implies (the whole CoM over the
    axle), not the posture's: before a grasp the base holds still with the estimator off or
    on; with it on it also holds after the grasp (measured |x| 0.164 m, |dx| 0.026 m/s) and
    after the release (0.040 m, 0.018 m/s). (The bound after the grasp was 0.15 m, measured
    0.103 m, before the applied mass was rate-limited to 2 kg/s, PayloadRLSConfig.max_mass_rate:
    a trade for exp1's pitch with 1 kg, 0.51 -> 0.40 deg.)"""
    robot = load_robot()
    plant = Plant(robot, payloads=[PayloadEvent(0.5, start=4.0, stop=10.0)])
    ctrl = Controller(robot, sagittal=True, arm_task="cog", estimator=estimator)
    init = State.planar(q=POSTURE.copy(), dq=np.zeros(3))
    plant.reset(init)
    ctrl.reset(init)
    cmd = Command(v=0.0)
    steps = 16001 if estimator else 4001
    t, x, dx = np.arange(steps) * 1e-3, np.zeros(steps), np.zeros(steps)
    for k in range(steps):
        st = plant.state
        tau = ctrl.step(st, cmd)
        x[k], dx[k] = st.x, st.dx
        plant.step(tau)
    assert not ctrl.fallen
    w = (t >= 2.0) & (t < 4.0)
    assert np.max(np.abs(x[w])) < 0.03 and np.max(np.abs(dx[w])) < 0.005
    if estimator:
        for start, end, x_max, dx_max in ((6.0, 10.0, 0.2, 0.05), (12.0, 16.0, 0.05, 0.02)):
            w = (t >= start) & (t < end)
            assert np.max(np.abs(x[w])) < x_max and np.max(np.abs(dx[w])) < dx_max
