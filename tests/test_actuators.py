"""The motors: saturation at the URDF limits and the torque vector it fills."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import State
from twmm_wbc.control.command import Torques
from twmm_wbc.sim import Plant
from twmm_wbc.sim.plant.actuators import saturate


def table4_state(table4, q0=0.0):
    return State.planar(q0=q0, q=table4, dq=np.zeros(3))


def test_torque_saturation_is_reported(table4):
    p = Plant()
    p.reset(table4_state(table4))
    info = p.step(Torques.sagittal(25.0, [0.0, 7.0, -1.0]))
    assert info.saturated and info.saturated_wheels == (True, True)
    assert info.tau_w == pytest.approx(10.0)
    np.testing.assert_array_equal(info.saturated_arm, [False, True, False])
    assert info.tau_arm[1] == pytest.approx(6.0)
    assert p.n_saturated == 1
    assert not p.step(Torques.sagittal(1.0, [0.0, 0.0, 0.0])).saturated


def test_saturate_fills_the_torque_vector():
    """tau0[w_idx[k]] += w_gain[k] tau_w (clipped), tau0[arm_idx] = tau_arm (clipped)."""
    out, sat = np.empty(2), np.empty(2, dtype=np.bool_)
    tau0 = np.full(5, 9.0)
    w_idx, w_gain = np.array([0, 1]), np.array([5.0, -1.0])
    arm_idx = np.array([3, 4])
    tw, sat_w, any_a, finite = saturate(12.0, np.array([1.0, -4.0]), 10.0, np.array([2.0, 3.0]),
                                        True, out, sat, w_idx, w_gain, arm_idx, tau0)  # fmt: skip
    assert (tw, sat_w, any_a, finite) == (10.0, True, True, True)
    np.testing.assert_array_equal(out, [1.0, -3.0])
    np.testing.assert_array_equal(sat, [False, True])
    np.testing.assert_array_equal(tau0, [50.0, -10.0, 0.0, 1.0, -3.0])
    # no limits: nothing clipped, the torques pass as they are; a NaN is reported
    tw, sat_w, any_a, finite = saturate(12.0, np.array([np.nan, -4.0]), 10.0,
                                        np.array([2.0, 3.0]), False, out, sat, w_idx, w_gain,
                                        arm_idx, tau0)  # fmt: skip
    assert (tw, sat_w, any_a, finite) == (12.0, False, False, False)
    assert tau0[0] == 60.0 and tau0[4] == -4.0
    assert not sat.any()
