"""The 3D whole-body controller on the exact Plant3D (issue 13, first step)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from control3d_helpers import exp1_like, exp2_like, figure_eight, robot_and_posture, run

from twmm_wbc import Command, State
from twmm_wbc.control.config import ControllerConfig
from twmm_wbc.control.controller import Controller
from twmm_wbc.errors import TwmmError, TwmmInputError
from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.plant.wrenches import ExternalWrench


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper", "z1"])
def test_figure_eight_tracks_speed_and_heading_rate(name):
    """Issue 13 acceptance: heading-rate and speed error RMS < 0.05 after the first second,
    |q0 - q0_cmd| < 1 deg, both normal forces above 20 % of static, the CoG held (the Z1's
    leaning into each turn, its command moving by 5.6 cm at each switch)."""
    r, w_of = figure_eight(name)
    assert not r.fallen and r.contact_event is None
    after = r.after(1.0)
    w_cmd = np.array([w_of(t) for t in r.t])
    assert np.any(w_cmd > 0) and np.any(w_cmd < 0)  # both circles
    w_err = _rms(r.dpsi[after] - w_cmd[after])
    v_err = _rms(r.v[after] - 0.5)
    pitch_err = math.degrees(float(np.max(np.abs(r.q0 - r.log["q0_cmd"]))))
    n_min = float(min(r.N_r.min(), r.N_l.min())) / r.N_static
    # measured (paper, z1): 0.024, 0.024 rad/s (the reference model's 10 rad/s^2 switch);
    # 5e-5, 6e-3 m/s; 0.13, 0.19 deg; 0.985, 0.58 of static; 0.12, 0.42 mm
    assert w_err < 0.05, w_err
    assert v_err < 0.05, v_err
    assert pitch_err < 1.0, pitch_err
    assert n_min > 0.2, n_min
    assert _rms(r.cog_error()) < 3e-3
    # the turn's radius: the heading turned by 2 pi in total, half each way
    assert abs(r.psi[-1] - r.psi[0]) < 0.05


def _z1_pushed(duration: float):
    """The Z1 at rest at its static pitch and a plant that pushes its body forward by 20 N
    for ``duration`` [s] from 0.5 s: (robot, start state, plant)."""
    robot, q = robot_and_posture("z1")
    q0 = robot.static_equilibrium_pitch(q)
    state0 = State(q0=q0, q=q, dq=np.zeros(robot.n_arm))
    plant = Plant3D(robot)
    plant.add_force(ExternalWrench("body", (20.0, 0.0, 0.0), start=0.5, duration=duration,
                                   point=(0.0, 0.0, 0.25)))  # fmt: skip
    return robot, state0, plant


@pytest.mark.slow
def test_station_keeping_holds_position_and_heading():
    """v = 0, w = 0 through a 20 N, 0.2 s push and a 20 N m yaw kick on the body: the base
    comes back to where it was, heading included (the Z1: its CoG task has three rows)."""
    robot, state0, plant = _z1_pushed(0.2)
    plant.add_force(ExternalWrench("body", (0.0, 0.0, 0.0), start=1.0, duration=0.2,
                                   torque=(0.0, 0.0, 20.0)))  # fmt: skip
    cmd = Command(v=0.0, w=0.0)
    r = run(robot, state0, lambda t: cmd, 10.0, plant=plant)
    assert not r.fallen and r.contact_event is None
    assert np.max(np.abs(r.x)) > 0.02 and np.max(np.abs(r.psi)) > 2e-3  # pushed away
    # back within 2 cm 9.3 s after the push (measured 9 mm; it came 14 cm away)
    assert abs(r.x[-1]) < 0.02 and abs(r.y[-1]) < 0.02, (r.x[-1], r.y[-1])
    assert abs(r.psi[-1]) < 2e-3, r.psi[-1]


#: a 0.4 m/s step from rest: the base's dip below 0 [m/s] bound (measured paper, z1, panda)
DIP = {"paper": 0.06, "z1": 0.1, "panda": 0.16}  # measured 0.036, 0.072, 0.125


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper", "z1", "panda"])
def test_a_speed_step_from_rest_means_speed(name):
    """Issue 21 item 5: v stepped 0 -> 0.4 m/s from rest overshoots < 10 % and is within 5 %
    of v in < 3 s (the jerk-limited reference and the lean it needs, docs/robot-3d.md "Speed
    or position"); the wheels back up first (the non-minimum-phase dip, bounded); w stepped
    to 0.5 rad/s is tracked too."""
    robot, q = robot_and_posture(name)
    q0 = robot.static_equilibrium_pitch(q)
    state0 = State(q0=q0, q=q, dq=np.zeros(robot.n_arm))
    cmd = Command(v=0.4, w=0.0)
    r = run(robot, state0, lambda t: cmd, 4.0)
    assert not r.fallen and r.contact_event is None
    # measured (paper, z1, panda): peaks 0.398, 0.399, 0.405 m/s (no overshoot, no
    # overshoot, 1.3 %); within 5 % from 1.91, 2.05, 1.97 s (before: +42 %, +46 % on z1, panda)
    assert r.v.max() < 1.1 * 0.4, r.v.max()
    assert np.all(np.abs(r.v[r.t >= 3.0] - 0.4) < 0.05 * 0.4), r.v[r.t >= 3.0]
    assert -DIP[name] < r.v.min() < 0.0, r.v.min()  # it backs up first, a few cm/s
    w = run(robot, state0, lambda t: Command(v=0.0, w=0.5), 1.0).dpsi
    # measured (z1): 1.4 % overshoot, within 5 % from 0.05 s
    assert w.max() < 1.1 * 0.5 and np.all(np.abs(w[500:] - 0.5) < 0.05 * 0.5)


@pytest.mark.slow
def test_station_keeping_holds_the_spot_after_a_long_push():
    """Issue 21 item 5: at v = 0 a 20 N push for 0.5 s on the Z1's body drives it 0.36 m
    away, and once it settles the base is back within 2 cm of its spot (measured: 24 mm at
    10 s, 16 mm at 14 s, 12 mm at 16 s: the integral's slow pole)."""
    robot, state0, plant = _z1_pushed(0.5)
    cmd = Command(v=0.0, w=0.0)
    r = run(robot, state0, lambda t: cmd, 16.0, plant=plant)
    assert not r.fallen and r.contact_event is None
    assert np.max(np.abs(r.x)) > 0.05  # pushed away
    settled = r.after(15.0)
    assert np.all(np.abs(r.v[settled]) < 0.02), np.abs(r.v[settled]).max()
    assert np.all(np.abs(r.x[settled]) < 0.02), (np.max(np.abs(r.x)), r.x[-1])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["z1", "panda"])
def test_mounted_arm_tracks_exp2_pitch_sine(name):
    """exp2-like (6 deg, 0.1 Hz about the static equilibrium, posture held): pitch max error
    < 0.5 deg on the exact plant."""
    r = exp2_like(name)
    assert not r.fallen and r.contact_event is None
    err = math.degrees(float(np.max(np.abs(r.q0 - r.log["q0_cmd"]))))
    assert err < 0.5, err  # measured 0.18 (z1), 0.34 (panda) deg


#: the PD's and the LQR's max pitch error through exp2-like [deg]: bound (measured z1, panda)
BASELINE_PITCH_ERR = {"pd": 3.0, "lqr": 0.15}  # measured: pd 2.39, 1.82; lqr 0.084, 0.081


@pytest.mark.slow
@pytest.mark.parametrize("balancer", ["pd", "lqr"])
@pytest.mark.parametrize("name", ["z1", "panda"])
def test_pd_and_lqr_balance_a_mounted_arm_through_exp2(name, balancer):
    """The baselines from the registry on a mounted arm (built from its sagittal view; the LQR
    linearised at the start posture): up, both wheels on the ground, and the pitch error
    within the bound (the paper's robot in planar exp2: PD 1.43, LQR 0.026 deg)."""
    r = exp2_like(name, balancer=balancer)
    assert not r.fallen and r.contact_event is None
    err = math.degrees(float(np.max(np.abs(r.q0 - r.log["q0_cmd"]))))
    assert err < BASELINE_PITCH_ERR[balancer], err
    assert err > 0.01  # it tracked a 6 deg sine, not a constant


@pytest.mark.parametrize("name", ["z1", "panda"])
def test_mounted_arm_holds_cog_through_exp1_motion(name):
    """exp1-like (48 mm CoG x half-sine, pitch held): CoG RMS error < 3 mm over x, y, z."""
    r = exp1_like(name)
    assert not r.fallen and r.contact_event is None
    moved = float(np.ptp(r.log["x_cog_cmd"]))
    assert moved > 0.047  # the 48 mm motion was commanded
    assert _rms(r.cog_error()) < 3e-3  # measured 0.7 (z1), 0.5 (panda) mm


def test_too_fast_turn_is_limited_not_lost():
    """A turn asked faster than the lateral margin allows: w is limited (the log's w_max and
    w_ref below the command), the run ends balanced, no wheel lifts."""
    robot, q = robot_and_posture("z1")
    q0 = robot.static_equilibrium_pitch(q)
    state0 = State(q0=q0, q=q, dq=np.zeros(robot.n_arm), v=1.5)
    w_cmd = 6.0
    cmd = Command(v=1.5, w=w_cmd)
    r = run(robot, state0, lambda t: cmd if t > 0.5 else Command(v=1.5), 4.0)
    assert not r.fallen and r.contact_event is None
    late = r.after(3.0)
    assert np.all(r.log["w_max"][late] < w_cmd)
    assert np.all(r.log["w_ref"][late] < w_cmd)
    assert np.mean(r.dpsi[late]) < 0.9 * w_cmd
    assert float(min(r.N_r.min(), r.N_l.min())) / r.N_static > 0.2
    assert np.min(r.log["margin"]) > 0.4


def test_paper_robot_has_no_lateral_row():
    """The paper's arm turns about the pitch axis only: the CoG task has the x and z rows and
    refuses a y target, naming it."""
    robot, q = robot_and_posture("paper")
    ctrl = Controller(robot)
    ctrl.reset(State(q=q, dq=np.zeros(3)))
    assert ctrl.command_fields == {"x_cog", "z_cog", "dx_cog", "dz_cog", "ddx_cog", "ddz_cog"}
    with pytest.raises(TwmmInputError, match=r"command\.y_cog"):
        ctrl.step(State(q=q, dq=np.zeros(3)), Command(y_cog=0.01))
    z1, _ = robot_and_posture("z1")
    assert "y_cog" in Controller(z1).command_fields


def test_bad_input_names_the_field():
    robot, q = robot_and_posture("paper")
    meas = State(q=q, dq=np.zeros(3))
    ctrl = Controller(robot)
    with pytest.raises(TwmmError, match="reset"):
        ctrl.step(meas)
    ctrl.reset(meas)
    with pytest.raises(TwmmInputError, match=r"command\.q0"):
        ctrl.step(meas, Command(v=0.1, q0=0.0))
    with pytest.raises(TwmmInputError, match=r"command\.w"):
        ctrl.step(meas, Command(v=0.1, w=float("nan")))
    with pytest.raises(TwmmInputError, match=r"command\.x_cog"):
        ctrl.step(meas, Command(x_cog="a"))
    with pytest.raises(TwmmInputError, match=r"command\.q_arm"):
        ctrl.step(meas, Command(q_arm=np.zeros(3)))
    with pytest.raises(TwmmInputError, match="measurement"):
        ctrl.step(object())
    with pytest.raises(TwmmInputError, match="arm_task"):
        ControllerConfig(arm_task="qp")
    with pytest.raises(TwmmInputError, match="cutoff_joint"):
        ControllerConfig(cutoff_joint=-1.0)


def test_falls_to_zero_torque():
    robot, q = robot_and_posture("paper")
    ctrl = Controller(robot)
    # a fall is continuous: from 29.5 deg to 31 deg (a jump from 0 would be a bad sample)
    ctrl.reset(State(q0=math.radians(29.5), q=q, dq=np.zeros(3)))
    tau = ctrl.step(State(q0=math.radians(31.0), q=q, dq=np.zeros(3)))
    assert ctrl.status == "fallen" and tau.tau_r == tau.tau_l == 0.0
    assert not tau.tau_arm.any()


def test_an_arm_task_for_both_robots_runs_on_the_sagittal_view():
    """A plugin arm task registered for planar and spatial robots gets, on a mounted arm, the
    sagittal view's reduced state and terms of the tick (M, h and the x, z CoG rows)."""
    from twmm_wbc.control.joint_hold import JointHold
    from twmm_wbc.control.registry import ARM_TASKS

    seen = {}

    @ARM_TASKS.register("toy-hold-3d", robots=("planar", "spatial"))
    class ToyHold(JointHold):
        """The joint hold, recording what it is given."""

        def accelerations(self, terms, qr, vr, cmd):
            seen.update(qr=qr.copy(), vr=vr.copy(), M=terms.M.copy(), h=terms.h.copy(),
                        J=terms.cog.J.copy())  # fmt: skip
            return super().accelerations(terms, qr, vr, cmd)

    try:
        robot, q = robot_and_posture("z1")
        state = State(psi=0.8, q0=robot.static_equilibrium_pitch(q) + 0.01, q=q,
                             dq=np.full(robot.n_arm, 0.1), v=0.2)  # fmt: skip
        ctrl = Controller(robot, arm_task="toy-hold-3d")
        assert isinstance(ctrl.arm_task, ToyHold)
        ctrl.reset(state)
        ctrl.step(state, Command(q0=0.0))
        view = robot.sagittal
        qr, vr = view.reduced(state)
        np.testing.assert_array_equal(seen["qr"], qr)
        np.testing.assert_array_equal(seen["vr"], vr)
        M, h = view.dynamics(qr, vr)
        np.testing.assert_allclose(seen["M"], M, rtol=0, atol=1e-12)
        np.testing.assert_allclose(seen["h"], h, rtol=0, atol=1e-12)
        np.testing.assert_allclose(seen["J"], view.arm_cog(qr, vr).J, rtol=0, atol=1e-12)
    finally:
        ARM_TASKS.unregister("toy-hold-3d")
