"""Invalid measurements: screened, predicted through, a controlled stop, a latched fault."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest
from control3d_helpers import robot_and_posture

from twmm_wbc import Command, State, TwmmInputError
from twmm_wbc.control.command import Torques
from twmm_wbc.control.controller import Controller
from twmm_wbc.control.measurement_guard import BAD_DQ0, BAD_Q0, STALE, GuardConfig, MeasurementGuard
from twmm_wbc.sim import Plant
from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.plant.sagittal_model import sagittal_model
from twmm_wbc.sim.run.experiments import TABLE4_POSTURE, run_experiment, run_scenario
from twmm_wbc.sim.run.sensors import PitchSensor, SignalSpec
from twmm_wbc.sim.scenario.parse import load_scenario


def _guard(robot, table4, **config):
    g = MeasurementGuard(robot, GuardConfig(**config))
    st = State.planar(q0=0.01, q=table4, dq=np.zeros(3))
    g.reset(st)
    return g, st


def test_a_good_sample_is_loaded_as_it_is(robot, table4):
    g, _ = _guard(robot, table4)
    qr, vr = np.zeros(5), np.zeros(5)
    meas = State.planar(x=0.3, theta_w=1.5, q0=0.0105, q=table4 + 0.01, dx=0.2, dq0=0.1,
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
    st = State.planar(q0=0.05, q=table4, dq=np.zeros(3))
    plant.reset(st)
    g = MeasurementGuard(robot)
    g.reset(st)
    qr, vr = np.zeros(5), np.zeros(5)
    worst = 0.0
    for k in range(60):
        plant.step(Torques.sagittal(0.3, robot.generalized_gravity(plant.reduced_state()[0])[2:]))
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

    return sagittal_model(load_robot()).wheel_effort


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


# ---------------------------------------------------------------- stale samples, both robots
def test_a_pair_that_repeats_while_its_rate_says_it_moves_is_stale(robot, table4):
    """The pitch (as at reset) and its rate (from the first sample on) repeated bit for bit
    while the rate is not zero: each is rejected as "stale" once it came again stale_ticks
    times, and predicted; the first fresh sample ends the fault."""
    g, st = _guard(robot, table4, stale_ticks=3)
    qr, vr = np.zeros(5), np.zeros(5)
    frozen = dataclasses.replace(st, dq0=0.05)
    bits = [g.load(frozen, qr, vr) for _ in range(5)]
    assert bits[:2] == [0, 0] and bits[2] == BAD_Q0 | STALE
    assert bits[3] == bits[4] == BAD_Q0 | BAD_DQ0 | STALE
    assert g.faults[0].kind == "stale" and g.faults[0].fields == "q0"
    assert qr[1] != frozen.q0  # the prediction moves on at the rate
    fresh = dataclasses.replace(st, q0=float(qr[1]) + 5e-5, dq0=float(vr[1]))
    assert g.load(fresh, qr, vr) == 0 and g.status == "ok" and g.fault_count == 1


def test_a_pair_at_rest_may_repeat(robot, table4):
    """A noise-free robot holding still repeats its sample exactly (zero rates): never stale."""
    g, st = _guard(robot, table4, stale_ticks=2)
    qr, vr = np.zeros(5), np.zeros(5)
    assert all(g.load(st, qr, vr) == 0 for _ in range(50)) and g.faults == []


def test_a_sensor_hold_is_not_a_frozen_sensor(robot, table4):
    """A 100 Hz sensor holds each sample 10 ticks: 9 repeats are allowed on top of the
    guard's own stale_ticks, one more is stale."""
    g, st = _guard(robot, table4, stale_ticks=2)
    g.expect_hold(10)
    qr, vr = np.zeros(5), np.zeros(5)
    held = dataclasses.replace(st, q0=0.0101, dq0=0.05)
    bits = [g.load(held, qr, vr) for _ in range(12)]
    assert bits[:11] == [0] * 11 and bits[11] != 0 and g.faults[0].kind == "stale"


def test_bad_stale_ticks_are_named():
    with pytest.raises(TwmmInputError, match="stale_ticks"):
        GuardConfig(stale_ticks=0)
    with pytest.raises(TwmmInputError, match="stale_ticks"):
        GuardConfig(stale_ticks=2.5)


class _FrozenSample(PitchSensor):
    """An exact sensor whose whole sample (encoders and pitch) repeats in one window [s]."""

    def __init__(self, start: float, length: float, dt: float = 1e-3):
        super().__init__(dt=dt)
        self.window = (start, length)

    def reset(self) -> None:
        super().reset()
        self._frozen = None

    def measure(self, t: float, state: State) -> State:
        s, d = self.window
        if not s - 1e-12 <= t < s + d - 1e-12:
            return super().measure(t, state)
        if self._frozen is None:
            self._frozen = super().measure(t, state)
        h = self._frozen
        return State.trusted_planar(h.x, h.theta_w, h.q0, h.q.copy(), h.dx, h.dq0, h.dq.copy())


def test_the_planar_pitch_sensor_frozen_in_a_scenario_is_predicted_through():
    """[sensors] frozen windows (q0 and dq0) in exp2 while the pitch moves: stale, bridged."""
    res = _run("exp2", "backstepping", None, duration=4.5)  # (the reference run)
    base = np.max(np.abs(res.log["q0"] - res.log["q0_cmd"]))
    sc = dataclasses.replace(load_scenario("exp2"), duration=4.5)
    w = ((4.0, 0.1),)
    sensor = PitchSensor(q0=SignalSpec(frozen=w), dq0=SignalSpec(frozen=w), dt=sc.dt)
    res = run_scenario(sc, sensor=sensor)
    faults = res.controller.guard.faults
    assert [(f.kind, f.fields) for f in faults] == [("stale", "q0, dq0")]
    assert faults[0].t == pytest.approx(4.004) and faults[0].duration == pytest.approx(0.096)
    err = np.max(np.abs(res.log["q0"] - res.log["q0_cmd"]))
    assert err < base + math.radians(0.05)


@pytest.mark.parametrize("mode", ["pitch", "v=0", "v=0.5"])
def test_a_frozen_planar_sample_is_bridged_and_the_fresh_one_accepted(mode):
    """The whole planar sample (encoders too) frozen for 100 ms: pitch mode in exp2 while the
    pitch moves (without the stale test: 6.3 deg, or a fall at 5.5 s), velocity mode at rest
    and at 0.5 m/s. One "stale" fault, no false "jump" after it, the pitch within 3 deg."""
    if mode == "pitch":
        sc = dataclasses.replace(load_scenario("exp2"), duration=5.0)
        res = run_scenario(sc, sensor=_FrozenSample(4.0, 0.1))
        err = np.max(np.abs(res.log["q0"] - res.log["q0_cmd"]))
    else:
        v = float(mode[2:])
        init = State.planar(q=TABLE4_POSTURE.copy(), dq=np.zeros(3), dx=v)
        res = run_experiment(lambda t: Command(v=v), 1.5, sensor=_FrozenSample(0.5, 0.1),
                             initial=init)  # fmt: skip
        err = np.max(np.abs(res.log["q0"][400:] - res.controller.q0_eq))
    guard = res.controller.guard
    assert guard.fault_count == 1 and guard.faults[0].kind == "stale"
    assert not res.metrics["fallen"] and np.all(np.isfinite(res.log["tau_w"]))
    assert math.degrees(err) < 3.0


# ----------------------------------------------------------- the 3D controller, closed loop
def _run3d(name: str, v: float, corrupt, duration: float = 1.5):
    """Velocity mode at ``v`` [m/s] (starting at that speed) on Plant3D; ``corrupt(k, s)``
    returns the measurement of tick k from the true state ``s`` (a copy to change). Returns
    the controller, max |q0 - q0_eq| [deg] from 0.3 s on, and whether every torque was
    finite."""
    robot, q = robot_and_posture(name)
    s0 = State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm), v=v)
    plant = Plant3D(robot, mu=None)
    plant.reset(s0)
    ctrl = Controller(robot)
    ctrl.reset(s0)
    cmd = Command(v=v)
    worst, finite = 0.0, True
    for k in range(round(duration / plant.dt)):
        s = plant.state
        tau = ctrl.step(corrupt(k, copy.deepcopy(s)), cmd)
        finite = finite and bool(np.all(np.isfinite([tau.tau_r, tau.tau_l, *tau.tau_arm])))
        plant.step(tau)
        if k >= 300:
            worst = max(worst, abs(s.q0 - ctrl.q0_eq))
    return ctrl, math.degrees(worst), finite


def _single_samples(n_arm: int) -> list[tuple[str, str, float]]:
    """One bad sample each, 50 ms apart from 0.3 s: (field, index or "", value)."""
    faults = [("q0", "", math.nan), ("q0", "", math.inf), ("dq0", "", -math.inf)]
    for i in range(n_arm):
        faults += [("q", i, math.nan), ("dq", i, math.inf)]
    return [*faults, ("spike", "", math.radians(10.0))]


def _corrupt_single(faults):
    def corrupt(k: int, s: State) -> State:
        j, r = divmod(k - 300, 50)
        if k < 300 or r or j >= len(faults):
            return s
        field, i, value = faults[j]
        if field == "spike":
            s.q0 += value
        elif i == "":
            setattr(s, field, value)
        else:
            getattr(s, field)[i] = value
        return s

    return corrupt


def _corrupt_window(kind: str):
    held = {}

    def corrupt(k: int, s: State) -> State:
        if not 500 <= k < 600:
            return s
        if kind == "nan":
            s.q0 = s.dq0 = math.nan
            return s
        return held.setdefault("s", s)  # the whole sample, frozen at 0.5 s

    return corrupt


@pytest.mark.parametrize("v", [0.0, 0.5])
@pytest.mark.parametrize(
    "name",
    [
        "z1",
        pytest.param("paper", marks=pytest.mark.slow),
        pytest.param("panda", marks=pytest.mark.slow),
    ],
)
@pytest.mark.parametrize("fault", ["single samples", "100 ms NaN", "100 ms frozen"])
def test_the_3d_controller_holds_the_robot_through_bad_samples(name, v, fault):
    """The issue's acceptance, velocity mode at rest and at 0.5 m/s: one NaN and one inf
    sample of the pitch and of every arm joint and a +10 deg pitch spike (each alone, 50 ms
    apart), or 100 ms of NaN pitch, or the whole sample frozen for 100 ms: no exception, no
    non-finite torque, the pitch within 1 deg (single samples) / 3 deg (100 ms) of its
    equilibrium, every fault logged once (the first fresh sample after it is accepted). The
    Z1 in the default suite, the paper robot and the Panda with the slow tests (~25 s)."""
    robot, _ = robot_and_posture(name)
    if fault == "single samples":
        faults = _single_samples(robot.n_arm)
        ctrl, worst, finite = _run3d(name, v, _corrupt_single(faults))
        bound, kinds = 1.0, ["non-finite"] * (len(faults) - 1) + ["jump"]
        assert [f.t for f in ctrl.guard.faults] == pytest.approx(
            [0.3 + 0.05 * j for j in range(len(faults))]
        )
        assert all(f.duration == pytest.approx(0.001) for f in ctrl.guard.faults)
    else:
        kind = "nan" if fault == "100 ms NaN" else "frozen"
        ctrl, worst, finite = _run3d(name, v, _corrupt_window(kind))
        bound, kinds = 3.0, ["non-finite" if kind == "nan" else "stale"]
    assert [f.kind for f in ctrl.guard.faults] == kinds
    assert finite and ctrl.status == "ok" and not ctrl.fallen
    assert worst < bound


def test_the_3d_controller_stops_then_latches_on_a_dead_pitch_sensor():
    """The Z1 driving at 0.5 m/s, the pitch sensor dead from 0.3 s: predicting, then past
    predict_time the controlled stop, then "sensor-fault"; never a NaN, never fallen. The stop
    is the velocity loop's own stop on the prediction: the pitch follows that of a good run
    commanded v = 0 at the same tick within 0.25 deg (1.2 s of pitch predicted open loop
    drift by 0.1 deg)."""
    robot, q = robot_and_posture("z1")
    s0 = State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm), v=0.5)
    pitch = {}
    for dead in (True, False):
        plant = Plant3D(robot, mu=None)
        plant.reset(s0)
        ctrl = Controller(robot)
        ctrl.reset(s0)
        seen, q0 = [], []
        for k in range(1500):
            meas = copy.deepcopy(plant.state)
            if dead and k >= 300:
                meas.q0 = meas.dq0 = math.nan
            cmd = Command(v=0.5 if dead or k < 550 else 0.0)
            tau = ctrl.step(meas, cmd)
            assert np.all(np.isfinite([tau.tau_r, tau.tau_l, *tau.tau_arm]))
            plant.step(tau)
            seen.append(ctrl.status)
            q0.append(plant.state.q0)
        pitch[dead] = np.array(q0)
        if dead:
            assert seen[299] == "ok" and seen[400] == "predicting" and seen[700] == "stopping"
            assert seen[-1] == "sensor-fault" and not ctrl.fallen
            v_end = plant.state.v
    assert seen[-1] == "ok" and v_end < 0.45  # (the good run, and both brake)
    assert np.max(np.abs(pitch[True] - pitch[False])) < math.radians(0.25)


def test_the_3d_statuses_follow_a_dead_pitch_sensor():
    robot, q = robot_and_posture("z1")
    s0 = State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm))
    plant = Plant3D(robot, mu=None)
    plant.reset(s0)
    ctrl = Controller(robot, guard=GuardConfig(predict_time=0.05,
                                                               fault_time=0.1))  # fmt: skip
    ctrl.reset(s0)
    seen = []
    for k in range(250):
        meas = copy.deepcopy(plant.state)
        if k >= 100:
            meas.q0 = meas.dq0 = math.nan
        tau = ctrl.step(meas, Command(v=0.0))
        plant.step(tau)
        seen.append(ctrl.status)
    assert seen[99] == "ok" and seen[120] == "predicting" and seen[180] == "stopping"
    assert seen[-1] == "sensor-fault" and ctrl.log()["sensor_status"] == 3.0
    assert ctrl.guard.faults[0].t == pytest.approx(0.1)


def test_the_3d_guard_predicts_the_pitch_from_the_reduced_dynamics():
    """20 ms without the pitch sensor on the Z1 falling freely under gravity compensation of
    the arm alone: the prediction (rows R v + q0, with the encoders) within 1e-5 rad."""
    robot, q = robot_and_posture("z1")
    s0 = State(q0=0.05, q=q, dq=np.zeros(robot.n_arm))
    plant = Plant3D(robot, mu=None)
    plant.reset(s0)
    g = MeasurementGuard(robot)
    g.reset(s0)
    worst = 0.0
    for k in range(60):
        grav = robot.generalized_gravity(plant.c)[3:]
        plant.step(Torques.per_wheel(0.2, 0.1, grav))
        true = plant.state
        meas = copy.deepcopy(true)
        if k >= 40:
            meas.q0 = meas.dq0 = math.nan
        worst = max(worst, abs(g.check(meas).q0 - true.q0))
    assert g.faults and g.faults[0].duration == pytest.approx(0.02)
    assert abs(true.q0 - 0.05) > 1e-3 and worst < 1e-5


def test_the_3d_controller_still_refuses_a_measurement_of_the_wrong_shape():
    robot, q = robot_and_posture("z1")
    ctrl = Controller(robot)
    ctrl.reset(State(q=q, dq=np.zeros(robot.n_arm)))
    with pytest.raises(TwmmInputError, match="arm joints"):
        ctrl.step(State(q=q[:3], dq=np.zeros(3)))
    with pytest.raises(TwmmInputError, match="measurement: expected a State, got <class 'dict'>"):
        ctrl.step({"q": q, "dq": np.zeros(robot.n_arm)})


def test_a_slower_sensor_in_a_run_is_not_taken_for_a_frozen_one():
    """exp1 with the pitch sampled at 25 Hz (40 ticks a sample): the runner tells the guard
    the hold, no sample is rejected."""
    sc = dataclasses.replace(load_scenario("exp1"), duration=2.0)
    spec = SignalSpec(rate=25.0)
    res = run_scenario(sc, sensor=PitchSensor(q0=spec, dq0=spec, dt=sc.dt))
    assert res.controller.guard.fault_count == 0 and not res.metrics["fallen"]


def test_the_3d_pitch_mode_stops_and_hands_back_to_the_command():
    """The Z1 in pitch mode (the equilibrium pitch commanded), its pitch sensor gone for
    0.4 s: past predict_time the velocity loop takes over and brakes, and once samples are
    good the pitch reference is filtered back to the command; the robot balances throughout."""
    robot, q = robot_and_posture("z1")
    q0_eq = robot.static_equilibrium_pitch(q)
    s0 = State(q0=q0_eq, q=q, dq=np.zeros(robot.n_arm))
    plant = Plant3D(robot, mu=None)
    plant.reset(s0)
    ctrl = Controller(robot)
    ctrl.reset(s0)
    cmd = Command(q0=q0_eq)
    seen, worst = [], 0.0
    for k in range(2000):
        meas = copy.deepcopy(plant.state)
        if 300 <= k < 700:
            meas.q0 = meas.dq0 = math.nan
        tau = ctrl.step(meas, cmd)
        plant.step(tau)
        seen.append(ctrl.status)
        worst = max(worst, abs(plant.state.q0 - q0_eq))
    assert seen[400] == "predicting" and seen[650] == "stopping" and seen[-1] == "ok"
    assert abs(ctrl.log()["q0_cmd"] - q0_eq) < 1e-3  # handed back to the command
    assert math.degrees(worst) < 3.0 and not ctrl.fallen
