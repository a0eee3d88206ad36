"""Invalid measurements: screened, predicted through, a controlled stop, a latched fault."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from twmm_wbc import PhysicalState, TwmmInputError
from twmm_wbc.measurement_guard import GuardConfig, MeasurementGuard
from twmm_wbc.sim import Plant
from twmm_wbc.sim.experiments import run_scenario
from twmm_wbc.sim.scenario import load_scenario
from twmm_wbc.sim.sensors import PitchSensor, SignalSpec


def _guard(robot, table4, **config):
    g = MeasurementGuard(robot, GuardConfig(**config))
    st = PhysicalState(q0=0.01, q=table4, dq=np.zeros(3))
    g.reset(st)
    return g, st


def test_a_good_sample_is_loaded_as_it_is(robot, table4):
    g, _ = _guard(robot, table4)
    qr, vr = np.zeros(5), np.zeros(5)
    meas = PhysicalState(x=0.3, theta_w=1.5, q0=0.0105, q=table4 + 0.01, dx=0.2, dq0=0.1,
                         dq=np.ones(3))  # fmt: skip
    assert g.load(meas, qr, vr) == 0 and g.status == "ok"
    np.testing.assert_array_equal(qr, [1.5, 0.0105, *(table4 + 0.01)])
    np.testing.assert_allclose(vr, [0.2 / robot.R, 0.1, 1.0, 1.0, 1.0], rtol=1e-15)
    assert g.x == 0.3 and g.dx == 0.2 and g.faults == []


@pytest.mark.parametrize(
    "change, field, kind",
    [
        ({"q0": math.nan}, "q0", "non-finite"),
        ({"dq0": math.inf}, "dq0", "non-finite"),
        ({"q0": 0.3}, "q0", "jump"),  # 0.29 rad in 1 ms
        ({"dq0": 5.0}, "dq0", "jump"),
        ({"x": math.nan}, "x/theta_w/dx", "non-finite"),
    ],
)
def test_rejected_samples_are_replaced_and_logged(robot, table4, change, field, kind):
    g, st = _guard(robot, table4)
    qr, vr = np.zeros(5), np.zeros(5)
    meas = dataclasses.replace(st)
    meas.__dict__.update(change)
    assert g.load(meas, qr, vr) != 0
    assert np.all(np.isfinite(qr)) and np.all(np.isfinite(vr))
    assert abs(qr[1] - 0.01) < 1e-3  # the prediction, not the bad value
    assert g.status == "predicting" and g.faults[0].fields == field
    assert g.faults[0].kind == kind and g.faults[0].t == 0.0


def test_statuses_follow_the_dropout_and_the_fault_latches(robot, table4):
    g, st = _guard(robot, table4, predict_time=0.01, fault_time=0.03)
    qr, vr = np.zeros(5), np.zeros(5)
    bad = dataclasses.replace(st)
    bad.__dict__["q0"] = math.nan
    seen = []
    for _ in range(5):
        g.load(bad, qr, vr)
        seen.append(g.status)
    g.load(st, qr, vr)  # back before the fault time: ok again
    assert seen == ["predicting"] * 5 and g.status == "ok" and not g.stopping
    assert g.faults[0].duration == pytest.approx(0.005)
    for _ in range(40):
        g.load(bad, qr, vr)
    assert g.status == "sensor-fault" and g.stopping
    g.load(st, qr, vr)
    assert g.status == "sensor-fault"  # latched until reset
    assert g.fault_count == 2 and g.faults[1].t == pytest.approx(0.006)


def test_the_pitch_prediction_follows_the_true_motion(robot, table4):
    """20 ms of predicted pitch (from the exact dynamics and the encoders) during a free fall
    stays within 1e-5 rad of the plant."""
    plant = Plant(robot)
    st = PhysicalState(q0=0.05, q=table4, dq=np.zeros(3))
    plant.reset(st)
    g = MeasurementGuard(robot)
    g.reset(st)
    qr, vr = np.zeros(5), np.zeros(5)
    worst = 0.0
    for k in range(60):
        plant.step(0.3, robot.generalized_gravity(plant.reduced_state()[0])[2:])
        true = plant.state
        meas = dataclasses.replace(true)
        if k >= 40:
            meas.__dict__.update(q0=math.nan, dq0=math.nan)
        g.load(meas, qr, vr)
        worst = max(worst, abs(qr[1] - true.q0))
    assert g.faults and g.faults[0].duration == pytest.approx(0.02)
    assert abs(true.q0 - 0.05) > 1e-3  # the pitch did move
    assert worst < 1e-5


def test_bad_guard_limits_are_named():
    with pytest.raises(TwmmInputError, match="fault_time"):
        GuardConfig(fault_time=0.0)


def _run(exp, balancer, arm_task, drop_q0=(), drop_dq0=(), duration=4.0):
    sc = dataclasses.replace(load_scenario(exp), duration=duration)
    sensor = PitchSensor(q0=SignalSpec(dropouts=drop_q0), dq0=SignalSpec(dropouts=drop_dq0),
                         dt=sc.dt)  # fmt: skip
    options = {"balancer": balancer} | ({"arm_task": arm_task} if arm_task else {})
    return run_scenario(sc, sensor=sensor, **options)


FAULTS = {
    "one NaN pitch sample": {"drop_q0": ((1.0, 0.001),)},
    "20 NaN pitch samples": {"drop_q0": ((1.0, 0.02),)},
    "a NaN pitch rate": {"drop_dq0": ((1.0, 0.001),)},
}


@pytest.mark.parametrize("fault", sorted(FAULTS))
@pytest.mark.parametrize("exp, arm_task", [("exp1", "cog"), ("exp1", "cog-qp"), ("exp2", None)])
@pytest.mark.parametrize("balancer", ["backstepping", "pd", "lqr"])
def test_a_bad_sample_never_drops_the_robot(exp, arm_task, balancer, fault):
    """Faults at t = 1 s in exp1 (CoG task, pseudo-inverse and QP) and exp2 (arm held), the
    first 4 s (the fault, the recovery and the start of the motion): never fallen, pitch
    error < 1 deg, no NaN and no saturated torque, the fault logged at its time."""
    res = _run(exp, balancer, arm_task, **FAULTS[fault])
    log, ctrl = res.log, res.controller
    assert not res.metrics["fallen"]
    err = np.degrees(np.max(np.abs(log["q0"] - log["q0_cmd"])))
    assert err < 1.0
    torques = np.column_stack([log["tau_w"], *(log[f"tau{i}"] for i in (1, 2, 3))])
    assert np.all(np.isfinite(torques))
    assert np.max(np.abs(log["tau_w"])) < 0.5 * robot_wheel_limit()
    assert ctrl.guard.fault_count == 1
    fault0 = ctrl.guard.faults[0]
    assert fault0.t == pytest.approx(1.0) and fault0.kind == "non-finite"


def robot_wheel_limit() -> float:
    from twmm_wbc import load_robot

    return load_robot().wheel_effort


@pytest.mark.parametrize("exp", ["exp1", "exp2", "exp3"])
@pytest.mark.parametrize("length", [0.1, 0.3, 0.9])
def test_a_pitch_sensor_dropout_is_survived(exp, length):
    """The whole pitch sensor (angle and rate) gone for 100, 300 and 900 ms at t = 1 s
    (exp3: with the controller's wrong l0): predicted from the encoders and the model, a
    controlled stop past 250 ms and a smooth hand-back to the command; never fallen, never
    NaN, the pitch within 1 deg of its reference."""
    drop = ((1.0, length),)
    res = _run(exp, "backstepping", None, drop_q0=drop, drop_dq0=drop, duration=3.5)
    assert not res.metrics["fallen"] and res.controller.status == "ok"
    assert np.all(np.isfinite(res.log["tau_w"]))
    err = np.degrees(np.max(np.abs(res.log["q0"] - res.log["q0_cmd"])))
    assert err < 1.0


def test_past_the_fault_time_the_controller_latches_sensor_fault():
    drop = ((1.0, 1.2),)
    res = _run("exp1", "backstepping", None, drop_q0=drop, drop_dq0=drop, duration=2.5)
    assert res.controller.status == "sensor-fault"
    # the run ends there, reported, like a fall ends it
    assert res.log.status == "sensor-fault" and res.log.t_end == pytest.approx(2.0, abs=0.01)
    assert np.all(np.isfinite(res.log["tau_w"])) and not res.metrics["fallen"]
