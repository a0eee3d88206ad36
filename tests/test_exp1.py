"""End-to-end: experiments 1 and 3, joint limits in the QP, null-space manipulability."""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracles import manipulability

from twmm_wbc import State, load_robot
from twmm_wbc.control.cog_kernels import CoGGains
from twmm_wbc.control.controller import Command
from twmm_wbc.sim.plant.sagittal_model import sagittal_model
from twmm_wbc.sim.run.experiments import exp1, exp3, run_experiment

pytestmark = pytest.mark.slow

#: A limit exp1's pseudo-inverse run crosses: q1 travels from -30 to about -7 deg.
TIGHT_UPPER = (math.radians(-15.0), math.radians(150.0), math.radians(150.0))


def _after(log, t0=1.0):
    return log["t"] >= t0


@pytest.mark.parametrize("arm_torque", ["dob", "id"])
def test_exp1_dob_1khz(arm_torque):
    res = exp1(arm_torque=arm_torque)
    log, m = res.log, res.metrics
    assert not m["fallen"]
    assert np.degrees(np.max(np.abs(log["q0"][_after(log)]))) < 0.3
    assert m["cog_x_err_rms_mm"] < 2.0
    assert m["cog_x_err_max_mm"] < 4.0
    assert m["cog_z_err_max_mm"] < 3.0
    # the CoG really moved: the command is the positive half-sine of 48 mm (eq. 55)
    assert np.max(log["x_cog"]) > 0.045
    assert np.min(log["x_cog"][_after(log)]) > -0.005


def test_exp3_wrong_l0():
    res = exp3()
    log, m = res.log, res.metrics
    assert not m["fallen"]
    assert np.degrees(np.max(np.abs(log["q0"][_after(log)]))) < 0.5
    assert m["cog_x_err_rms_mm"] < 3.0


def test_qp_respects_a_limit_the_pseudo_inverse_violates():
    wpi = exp1(arm_task="cog", joint_upper=TIGHT_UPPER)
    qp = exp1(arm_task="cog-qp", qp_backend="daqp", joint_upper=TIGHT_UPPER)
    assert np.max(wpi.log["q1"]) - TIGHT_UPPER[0] > 1e-3  # the pseudo-inverse has no limits
    assert np.max(qp.log["q1"]) - TIGHT_UPPER[0] < 1e-3
    assert not qp.metrics["fallen"]
    # no windup: once the command is back within reach (from ~7 s) the CoG tracks again
    t = qp.log["t"]
    late = t >= 7.5
    err = np.abs(qp.log["x_cog"] - qp.log["x_cog_cmd"])[late]
    assert np.max(err) < 2e-3


def test_null_space_raises_manipulability_near_singular_arm():
    """Links 1 and 2 nearly aligned: V grows over 2 s, the CoG holds within a few mm."""
    robot = sagittal_model(load_robot())
    init = State.planar(q=np.array([0.1, 0.1, 0.6]), dq=np.zeros(3))

    def v_of(log, k):
        qr = np.array([0.0, log["q0"][k], log["q1"][k], log["q2"][k], log["q3"][k]])
        return manipulability(robot.arm_cog(qr, np.zeros(5)).J)

    # with the payload estimator (the default): the null-space motion is not taken for a
    # payload (the measurement subtracts the model's dynamics; it learned ~0.04 kg when it
    # subtracted the gravity torques only)
    res = run_experiment(lambda t: Command(), 2.0, initial=init, arm_task="cog")
    log = res.log
    assert np.max(np.abs(log["payload_mass"])) < 0.002
    v0, v_end = v_of(log, 0), v_of(log, len(log["t"]) - 1)
    assert v_end > 1.1 * v0
    assert np.max(np.abs(log["x_cog"] - log["x_cog"][0])) < 5e-3
    assert np.max(np.abs(log["z_cog"] - log["z_cog"][0])) < 5e-3
    # without the manipulability term V does not grow that way
    off = run_experiment(
        lambda t: Command(),
        2.0,
        initial=init,
        arm_task="cog",
        cog=CoGGains(knp=1e-9),
    )
    assert v_of(off.log, len(off.log["t"]) - 1) < 1.02 * v0
