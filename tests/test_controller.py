"""The whole-body controller's interface: configuration, commands, fall detection, log."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc import PhysicalState, TwmmInputError
from twmm_wbc.balance import BalanceGains
from twmm_wbc.controller import Command, ControllerConfig, VelocityGains, WholeBodyController


@pytest.fixture
def ctrl(robot, table4):
    c = WholeBodyController(robot)
    c.reset(PhysicalState(q=table4, dq=np.zeros(3)))
    return c


def test_step_returns_finite_torques_within_limits(ctrl, table4):
    tau = ctrl.step(PhysicalState(q0=0.02, q=table4, dq=np.zeros(3)), Command())
    assert np.isfinite(tau.tau_w) and np.all(np.isfinite(tau.tau_arm))
    assert abs(tau.tau_w) <= 10.0
    assert tau.tau_w == pytest.approx(tau.tau_r + tau.tau_l)
    log = ctrl.log()
    for key in ("z1", "sigma", "V2", "ddqw_ref", "gamma", "beta", "eta", "x_cog", "q0_cmd"):
        assert key in log
    assert log["z1"] == pytest.approx(0.02)


def test_leaning_forward_drives_the_wheels_forward(ctrl, table4):
    ctrl.step(PhysicalState(q0=0.05, q=table4, dq=np.zeros(3)))
    assert ctrl.log()["ddqw_ref"] > 0.0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"dt": 0.0}, "dt"),
        ({"arm_kp": -1.0}, "arm_kp"),
        ({"cutoff_joint": float("nan")}, "cutoff_joint"),
        ({"fall_limit": 0.0}, "fall_limit"),
        ({"arm_mode": "dance"}, "arm_mode"),
        ({"wheel_nominal": "guess"}, "wheel_nominal"),
    ],
)
def test_bad_config_is_named(kwargs, match):
    with pytest.raises(TwmmInputError, match=match):
        ControllerConfig(**kwargs)


def test_unknown_option_lists_allowed(robot):
    with pytest.raises(TwmmInputError, match="allowed"):
        WholeBodyController(robot, gain=3.0)


def test_bad_velocity_gain_named():
    with pytest.raises(TwmmInputError, match="kv"):
        VelocityGains(kv=0.0)


def test_bad_command_is_named(ctrl, table4):
    st = PhysicalState(q=table4, dq=np.zeros(3))
    with pytest.raises(TwmmInputError, match=r"command\.q0"):
        ctrl.step(st, Command(q0=float("nan")))
    with pytest.raises(TwmmInputError, match=r"command\.v"):
        ctrl.step(st, Command(v=float("inf")))
    with pytest.raises(TwmmInputError, match=r"command\.q_arm"):
        ctrl.step(st, Command(q_arm=np.zeros(2)))


def test_fall_detection_zero_torque_and_latched(ctrl, table4):
    tau = ctrl.step(PhysicalState(q0=math.radians(31.0), q=table4, dq=np.zeros(3)))
    assert ctrl.fallen
    assert tau.tau_w == 0.0 and np.all(tau.tau_arm == 0.0)
    tau = ctrl.step(PhysicalState(q0=0.0, q=table4, dq=np.zeros(3)))
    assert ctrl.fallen and tau.tau_w == 0.0  # stays fallen until reset


def test_model_coupling_option(robot, table4):
    c = WholeBodyController(robot, balance=BalanceGains(coupling="model"))
    c.reset(PhysicalState(q=table4, dq=np.zeros(3)))
    c.step(PhysicalState(q0=0.01, q=table4, dq=np.zeros(3)))
    assert c.log()["beta"] == pytest.approx(c.beta_true, rel=1e-3)


@pytest.mark.parametrize("arm_mode", ["hold", "cog"])
def test_one_call_paper_tick_equals_the_modular_path(robot, table4, arm_mode):
    """The paper's configuration composes its kernels in one call; the modular path (VDIP
    model, BacksteppingBalancer, WheelDOB, joint DOB) must give the same torques and log."""
    from twmm_wbc.sim import Plant

    fast = WholeBodyController(robot, arm_mode=arm_mode)
    modular = WholeBodyController(robot, arm_mode=arm_mode)
    plant = Plant(robot)
    st = PhysicalState(q0=0.03, q=table4, dq=np.zeros(3))
    plant.reset(st)
    for c in (fast, modular):
        c.reset(st)
    assert fast._paper_path
    modular._paper_path = False
    for k in range(400):
        meas = plant.state
        cmd = Command(q0=0.01 * math.sin(0.01 * k))
        a, b = fast.step(meas, cmd), modular.step(meas, cmd)
        assert a.tau_w == pytest.approx(b.tau_w, abs=1e-12)
        np.testing.assert_allclose(a.tau_arm, b.tau_arm, atol=1e-12)
        plant.step(a.tau_w, a.tau_arm)
    la, lb = fast.log(), modular.log()
    assert la.keys() == lb.keys()
    for key in la:
        assert la[key] == pytest.approx(lb[key], abs=1e-12, nan_ok=True), key
    assert abs(la["sigma"]) > 0 and abs(plant.state.q0 - 0.03) > 1e-3  # it did work
