"""The pitch sensor model: rate, delay and dropout windows (NaN samples)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.state import State
from twmm_wbc.sim.run.sensors import PitchSensor, SignalSpec, SpeedSensor


def _state(q0: float, dq0: float = 0.0) -> State:
    return State.planar(q0=q0, dq0=dq0, q=np.zeros(3), dq=np.zeros(3))


def _trace(sensor: PitchSensor, n: int, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Measured (q0, dq0) of the true signal q0 = t, dq0 = 2 t over n ticks."""
    sensor.reset()
    q0, dq0 = [], []
    for k in range(n):
        t = k * dt
        m = sensor.measure(t, _state(t, 2 * t))
        q0.append(m.q0)
        dq0.append(m.dq0)
    return np.array(q0), np.array(dq0)


def test_a_dropout_window_gives_nan_from_start_to_start_plus_duration():
    sensor = PitchSensor(q0=SignalSpec(dropouts=((0.010, 0.005), (0.030, 0.001))))
    q0, dq0 = _trace(sensor, 50)
    clean_q0, clean_dq0 = _trace(PitchSensor(), 50)
    dropped = np.isnan(q0)
    assert np.flatnonzero(dropped).tolist() == [10, 11, 12, 13, 14, 30]
    assert q0[~dropped].tolist() == clean_q0[~dropped].tolist()  # unchanged elsewhere
    assert dq0.tolist() == clean_dq0.tolist()  # the other channel is untouched


def test_dropouts_on_a_sampled_delayed_channel():
    spec = SignalSpec(rate=100.0, delay=0.002, dropouts=((0.020, 0.010),))
    q0, _ = _trace(PitchSensor(q0=spec), 60)
    assert np.isnan(q0[20:30]).all()
    assert not np.isnan(q0[:20]).any() and not np.isnan(q0[30:]).any()
    assert q0[30] == pytest.approx(0.028)  # sampled at 30 ms, 2 ms late


def test_dropouts_are_stored_as_float_pairs():
    spec = SignalSpec(dropouts=[[1, 2], (3.5, 0.25)])
    assert spec.dropouts == ((1.0, 2.0), (3.5, 0.25))
    assert spec.dropped(1.0) and spec.dropped(2.999) and not spec.dropped(3.0)


@pytest.mark.parametrize(
    "dropouts, match",
    [
        (((-1.0, 0.1),), r"dropouts\[0\]\.start: must be >= 0"),
        (((1.0, 0.0),), r"dropouts\[0\]\.duration: must be > 0"),
        (((1.0, math.inf),), r"dropouts\[0\]\.duration: must be finite"),
        (((1.0,),), r"dropouts\[0\]: expected \(start, duration\)"),
        (((1.0, 0.1, 2.0),), r"dropouts\[0\]: expected \(start, duration\)"),
        ((1.0, 0.1), r"dropouts: expected \(start, duration\) pairs"),
        ((("a", 0.1),), r"dropouts\[0\]\.start: expected a number"),
    ],
)
def test_bad_dropouts_are_input_errors(dropouts, match):
    with pytest.raises(TwmmInputError, match=match):
        SignalSpec(dropouts=dropouts)


def test_a_delay_line_longer_than_memory_allows_is_refused():
    with pytest.raises(TwmmInputError, match=r"q0\.delay: 1e\+308 s is more than 10000000 ticks"):
        PitchSensor(q0=SignalSpec(delay=1e308))
    PitchSensor(dq0=SignalSpec(delay=1.0), dt=1e-5)  # 1e5 ticks: fine


def test_a_frozen_window_repeats_the_sample_of_its_start():
    sensor = PitchSensor(dq0=SignalSpec(frozen=((0.010, 0.005),)))
    q0, dq0 = _trace(sensor, 30)
    clean_q0, clean_dq0 = _trace(PitchSensor(), 30)
    assert dq0[10:15].tolist() == [clean_dq0[9]] * 5  # the last sample before the window
    assert dq0[15:].tolist() == clean_dq0[15:].tolist() and q0.tolist() == clean_q0.tolist()


def test_the_hold_of_a_slower_sensor_in_ticks():
    assert PitchSensor().hold_ticks == 1
    assert PitchSensor(q0=SignalSpec(rate=60.0), dq0=SignalSpec(rate=200.0)).hold_ticks == 17


def test_a_3d_state_is_measured_as_a_copy():
    """The same channels on a State: the pitch changed, the rest the true state's."""
    from twmm_wbc.robot.state import State

    true = State(x=1.0, psi=0.3, q0=0.1, q=np.ones(2), v=0.5, dq=np.zeros(2))
    m = PitchSensor(q0=SignalSpec(dropouts=((0.0, 0.01),))).measure(0.0, true)
    assert type(m) is State and math.isnan(m.q0) and true.q0 == 0.1
    assert (m.x, m.psi, m.v, m.dq0) == (1.0, 0.3, 0.5, 0.0) and m.q is not true.q


def test_bad_frozen_windows_are_named():
    with pytest.raises(TwmmInputError, match=r"frozen\[0\]"):
        SignalSpec(frozen=((0.1,),))


def test_the_encoder_speed_is_the_wheel_angles_change_over_a_tick():
    """R (dtheta_r + dtheta_l) / 2 from the angles' differences; the first tick reads the
    start speed; ``truth`` passes the state's speed."""
    from twmm_wbc.robot.state import State

    sensor = SpeedSensor(R=0.1, dt=1e-3, source="encoders")
    first = sensor.measure(State(theta_r=0.0, theta_l=0.0, v=0.2))
    later = sensor.measure(State(theta_r=3e-3, theta_l=1e-3, v=0.2))
    assert first == 0.2 and later == pytest.approx(0.1 * 2e-3 / 1e-3, rel=1e-12)
    assert SpeedSensor(0.1, 1e-3, "truth").measure(State(theta_r=5.0, v=0.3)) == 0.3
    with pytest.raises(TwmmInputError, match="source: 'gps' is not one of truth, encoders"):
        SpeedSensor(0.1, 1e-3, "gps")


def test_on_ice_the_encoders_read_faster_than_the_base_and_the_fusion_does_not():
    """MuJoCo, the paper's robot, 2 N m on each wheel for 50 ms: on mu = 0.05 the wheels
    spin and the encoder speed runs more than 0.1 m/s ahead of the base, while the encoders
    fused with the accelerometer (slip detected) stay within 0.01 m/s; on mu = 1 the encoder
    speed agrees within 0.01 m/s (the backward difference's lag under this acceleration)."""
    pytest.importorskip("mujoco")
    from spatial_helpers import arm_posture, spatial_robot

    from twmm_wbc.robot.state import State
    from twmm_wbc.sim.plant.mujoco_plant import MujocoPlant
    from twmm_wbc.sim.run.policy import run_policy

    robot = spatial_robot("paper")
    q = arm_posture(robot)
    s0 = State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm))
    hold = robot.generalized_gravity(s0.chart())[3:]

    def gaps(mu: float, source: str) -> tuple[float, float, bool]:
        sensor, enc, read = SpeedSensor(robot.R, 1e-3, source), [], []

        def policy(t, state):
            v = sensor.measure(state)
            enc.append(sensor.v_enc - state.v)
            read.append(v - state.v)
            return 2.0, 2.0, hold

        run_policy(MujocoPlant(robot, mu=mu), policy, s0, 0.05, fall_limit=math.pi)
        return np.max(np.abs(enc)), np.max(np.abs(read)), sensor.slipping

    enc, read, slipping = gaps(0.05, "encoders+imu")
    assert enc > 0.1 and read < 0.01 and slipping
    enc, read, slipping = gaps(1.0, "encoders")
    assert enc < 0.01 and read == enc and not slipping


def test_one_sensor_from_the_sensors_table_of_every_robot():
    from twmm_wbc.sim.run.sensors import PitchSensor
    from twmm_wbc.sim.scenario.parse import parse_scenario

    table = {"q0": {"rate": 200.0, "noise": 0.1}, "seed": 3}
    planar = parse_scenario({"duration": 1.0, "commands": {"v": 0.0}, "sensors": table})
    spatial = parse_scenario({"robot": "z1", "duration": 1.0, "commands": {"v": 0.0},
                              "sensors": table})  # fmt: skip
    a, b = PitchSensor.of_scenario(planar), PitchSensor.of_scenario(spatial)
    assert a.hold_ticks == b.hold_ticks == 5 and a.specs == b.specs
    assert a.rng.bit_generator.state == b.rng.bit_generator.state  # the same seed, 3
    assert a.rng.bit_generator.state != PitchSensor(seed=0).rng.bit_generator.state
    assert PitchSensor.of_scenario(parse_scenario({"duration": 1.0})) is None


def _rolling(sensor: SpeedSensor, v: float, ticks: int, dt: float = 1e-3) -> list[float]:
    """The speeds read of a base rolling at ``v`` [m/s] (R = 0.1 m) for ``ticks`` ticks."""
    from twmm_wbc.robot.state import State

    sensor.reset()
    out = []
    for k in range(ticks):
        angle = v * k * dt / 0.1
        out.append(sensor.measure(State(theta_r=angle, theta_l=angle, v=v)))
    return out


def test_an_accelerometer_bias_offsets_the_fused_speed_by_bias_times_blend():
    """A base rolling at 0.2 m/s, the encoders right, the accelerometer reading 0.02 m/s^2
    too much: the complementary filter settles at 0.2 + bias (blend - dt) (its discrete
    steady state: 3.98 mm/s with blend 0.2 s), below the slip threshold (not flagged);
    without the bias it reads 0.2."""
    from twmm_wbc.control.traction import TractionConfig

    biased = SpeedSensor(0.1, 1e-3, "encoders+imu", TractionConfig(blend=0.2), accel_bias=0.02)
    read = _rolling(biased, 0.2, 3000)
    assert read[-1] == pytest.approx(0.2 + 0.02 * (0.2 - 1e-3), abs=1e-8)
    assert not biased.slipping
    assert _rolling(SpeedSensor(0.1, 1e-3, "encoders+imu"), 0.2, 3000)[-1] == pytest.approx(
        0.2, abs=1e-12
    )


def test_the_accelerometer_noise_is_seeded_and_filtered():
    """White noise of 0.05 m/s^2 a tick: the same seed reads the same, another seed not;
    the fused speed's spread stays below 1 mm/s (the filter integrates the noise over its
    time constant: 0.05 * sqrt(dt blend / 2) = 0.5 mm/s); no slip is flagged."""
    a = SpeedSensor(0.1, 1e-3, "encoders+imu", accel_noise=0.05, seed=7)
    first = _rolling(a, 0.2, 2000)
    assert _rolling(a, 0.2, 2000) == first  # reset restarts the noise from its seed
    assert _rolling(SpeedSensor(0.1, 1e-3, "encoders+imu", accel_noise=0.05, seed=7), 0.2,
                    2000) == first  # fmt: skip
    other = _rolling(SpeedSensor(0.1, 1e-3, "encoders+imu", accel_noise=0.05, seed=8), 0.2, 2000)
    assert other != first
    spread = float(np.std(np.array(first[1000:]) - 0.2))
    assert 1e-4 < spread < 1e-3 and not a.slipping and a.estimator.slip_ticks == 0


def test_the_accelerometer_settings_need_the_fused_source_and_are_named():
    with pytest.raises(TwmmInputError, match="accel_noise, accel_bias: only the source"):
        SpeedSensor(0.1, 1e-3, "encoders", accel_bias=0.1)
    with pytest.raises(TwmmInputError, match="accel_noise: must be >= 0"):
        SpeedSensor(0.1, 1e-3, "encoders+imu", accel_noise=-0.1)


@pytest.mark.parametrize(
    ("engine", "source"), [("exact", None), ("mujoco", "encoders+imu")]
)  # fmt: skip
def test_the_speed_source_defaults_to_the_encoders_where_wheels_slip(engine, source):
    """Without [sensors.v]: the true speed on the exact plant (no sensor), the encoders
    fused with the accelerometer on MuJoCo; a [sensors.v] given is kept on either, and its
    accelerometer settings and the [sensors] seed reach the sensor."""
    from twmm_wbc.sim.scenario.parse import parse_scenario

    if engine == "mujoco":
        pytest.importorskip("mujoco")
    doc = {"robot": "z1", "duration": 1.0, "commands": {"v": 0.0},
           "plant": {"engine": engine}}  # fmt: skip
    sensor = SpeedSensor.of_scenario(parse_scenario(doc), 0.1)
    assert (sensor and sensor.source) == source
    doc["sensors"] = {"seed": 5, "v": {"source": "encoders+imu", "accel_noise": 0.05,
                                       "accel_bias": -0.02}}  # fmt: skip
    given = SpeedSensor.of_scenario(parse_scenario(doc), 0.1)
    assert (given.source, given.accel_noise, given.accel_bias) == ("encoders+imu", 0.05, -0.02)
    assert given._seed == 5
    doc["sensors"] = {"v": {"source": "truth"}}
    assert SpeedSensor.of_scenario(parse_scenario(doc), 0.1).source == "truth"
