"""The speed estimator that does not trust a slipping wheel (twmm_wbc/control/traction.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc.control.traction import SpeedEstimator, TractionConfig
from twmm_wbc.errors import TwmmInputError

DT = 1e-3


def test_encoders_and_accelerometer_that_agree_give_the_speed():
    est = SpeedEstimator(DT)
    est.reset(0.0)
    for k in range(1, 1001):  # 0.5 m/s^2 for 1 s
        v = est.update(0.5 * k * DT, 0.5)
    assert v == pytest.approx(0.5, abs=1e-12) and not est.slipping and est.slip_ticks == 0


def test_a_slipping_wheel_is_not_trusted_until_it_grips_again():
    """The encoders read 0.3 m/s ahead of a base at rest for 0.2 s: the estimate stays at
    rest (the accelerometer's), the slip is flagged; once the encoders agree again for
    grip_time, they are trusted."""
    cfg = TractionConfig(blend=0.2, slip_speed=0.05, grip_time=0.05)
    est = SpeedEstimator(DT, cfg)
    for _ in range(200):
        est.update(0.3, 0.0)
    assert est.slipping and est.v == 0.0 and est.slip_ticks == 200
    for _ in range(49):
        est.update(0.0, 0.0)
    assert est.slipping  # not yet grip_time of agreement
    est.update(0.02, 0.0)
    assert not est.slipping and est.v == pytest.approx(0.02 * DT / cfg.blend, rel=1e-12)


def test_without_slip_detection_the_filter_follows_the_encoders_at_its_time_constant():
    """A constant encoder offset of 0.3 m/s: the plain complementary filter closes it with
    the time constant blend (1 - 1/e of it after blend)."""
    est = SpeedEstimator(DT, TractionConfig(blend=0.2, slip_speed=None))
    for _ in range(200):
        est.update(0.3, 0.0)
    assert not est.slipping
    assert est.v == pytest.approx(0.3 * (1.0 - math.exp(-1.0)), rel=2e-3)


@pytest.mark.parametrize(
    "config, needle",
    [
        (TractionConfig(blend=0.0), "blend: must be > 0"),
        (TractionConfig(slip_speed=-0.1), "slip_speed: must be > 0"),
        (TractionConfig(grip_time=math.inf), "grip_time: must be a number >= 0"),
    ],
)
def test_bad_settings_name_their_field(config, needle):
    with pytest.raises(TwmmInputError, match=needle):
        SpeedEstimator(DT, config)


# ---------------------------------------------------------------- the traction cap
def _limit(name: str = "paper", mu: float = 0.05):
    from spatial_helpers import spatial_robot

    from twmm_wbc.control.traction import TractionLimit

    robot = spatial_robot(name)
    lever = robot.model.inertias[robot.pitch_id].lever
    return robot, TractionLimit(robot, mu, (float(lever[0]), float(lever[2])))


def test_the_cap_clips_each_wheel_at_mu_n_r_and_counts_what_it_limits():
    """At rest (no turn, the arm CoG on the axis) each wheel carries half the weight; a
    torque beyond mu N R is clipped to it with its sign, one within is kept, and the ticks
    with a wheel limited are counted."""
    robot, cap = _limit(mu=0.05)
    half = 0.5 * robot.total_mass * robot.gravity
    assert cap.normal_forces(0.0, 0.0, 0.3, 0.0) == (half, half)
    most = 0.05 * half * robot.R
    assert cap.limit(10.0, -0.1, 0.0, 0.0, 0.3, 0.0, 0.0) == (most, -0.1)
    assert cap.limited == 1 and cap.n_r == half
    assert cap.limit(-10.0, -10.0, 0.0, 0.0, 0.3, 0.0, 0.0) == (-most, -most)
    assert cap.limited == 2
    assert cap.limit(0.1, 0.1, 0.0, 0.0, 0.3, 0.0, 0.0) == (0.1, 0.1) and cap.limited == 0
    assert cap.limited_ticks == 2
    cap.reset()
    assert cap.limited_ticks == 0


def test_a_turn_loads_the_outer_wheel_and_the_weight_stays_shared():
    """A left turn (v w > 0) moves load to the right (outer) wheel, a CoG to the left moves
    it back; the two always carry the weight."""
    robot, cap = _limit()
    weight = robot.total_mass * robot.gravity
    n_r, n_l = cap.normal_forces(0.0, 0.0, 0.3, 0.5)
    assert n_r > n_l and n_r + n_l == pytest.approx(weight, rel=1e-12)
    lean_r, lean_l = cap.normal_forces(0.0, 0.05, 0.3, 0.5)
    assert lean_r < n_r and lean_l > n_l and lean_r + lean_l == pytest.approx(weight, rel=1e-12)


@pytest.mark.parametrize("name", ["paper", "z1"])
def test_in_a_steady_turn_the_normal_forces_are_the_exact_plants(name):
    """The quasi-static model against the exact plant's ground forces, driving 0.3 m/s and
    turning 0.6 rad/s for 3 s: the paper's robot (on its commands by then; its arm cannot
    lean sideways: the outer wheel carries at least 90 % of the quasi-static load transfer
    2 m v w H / W) and the Z1 (the lateral margin leans its arm's CoG into the
    turn: about even): each wheel's estimate within 1 % of the plant's (the model leaves out
    the wheels' gyroscopic roll and the arm's own acceleration)."""
    from control3d_helpers import robot_and_posture

    from twmm_wbc.control.controller import Command, Controller
    from twmm_wbc.robot.state import State
    from twmm_wbc.sim.plant.exact import Plant3D

    robot, q = robot_and_posture(name)
    s0 = State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm))
    ctrl = Controller(robot, traction_mu=1.0)  # (a cap that never binds)
    plant = Plant3D(robot)
    plant.reset(s0)
    ctrl.reset(s0)
    for k in range(3000):
        ramp = min(1.0, k / 1000)
        tau = ctrl.step(plant.state, Command(v=0.3 * ramp, w=0.6 * ramp))
        plant.step(tau)
    assert ctrl.traction.limited_ticks == 0
    state = plant.state
    tau = ctrl.step(state, Command(v=0.3, w=0.6))
    true = plant.contact_forces(tau)
    if name == "paper":
        # a steady turn: the load transfer is that of the commanded v w (measured 0.2982 m/s,
        # 0.6000 rad/s; a loop that overshoots the speed moves more load)
        assert state.v == pytest.approx(0.3, rel=0.01)
        assert state.dpsi == pytest.approx(0.6, rel=0.01)
        # H: the whole CoM's height above the ground (measured: 1.72 N against 1.64 N)
        height = float(robot.total_com_vehicle(state.chart())[2]) + robot.R
        transfer = 2.0 * robot.total_mass * 0.3 * 0.6 * height / robot.W
        assert true.N_r - true.N_l > 0.9 * transfer
    assert ctrl.traction.n_r == pytest.approx(true.N_r, rel=0.01)
    assert ctrl.traction.n_l == pytest.approx(true.N_l, rel=0.01)


def test_a_bad_traction_mu_is_named():
    from spatial_helpers import spatial_robot

    from twmm_wbc.control.controller import Controller

    with pytest.raises(TwmmInputError, match="traction_mu: must be > 0"):
        Controller(spatial_robot("paper"), traction_mu=-0.1)
    with pytest.raises(TwmmInputError, match="traction_mu: must be > 0"):
        _limit(mu=0.0)
