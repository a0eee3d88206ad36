"""The controller's output type, Torques (twmm_wbc/control/command.py): its two open-loop
builders."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc.control.command import Torques
from twmm_wbc.errors import TwmmInputError


@pytest.mark.parametrize("tau_w", [0.0, 1.0, -3.7, 1e308, 5e-324, 3 * 5e-324])
def test_sagittal_splits_the_wheel_torque_evenly(tau_w):
    """tau_r = tau_l = tau_w / 2 and tau_w is their sum exactly (also for a subnormal
    tau_w, whose half rounds: tau_w is then the sum of the halves)."""
    t = Torques.sagittal(tau_w, np.zeros(3))
    assert t.tau_r == t.tau_l
    assert t.tau_w == t.tau_r + t.tau_l
    assert t.tau_w == pytest.approx(tau_w, rel=0, abs=1e-323)


def test_per_wheel_sums_the_wheel_torques():
    arm = np.array([1.0, 2.0])
    t = Torques.per_wheel(0.25, -1.5, arm)
    assert (t.tau_w, t.tau_r, t.tau_l) == (-1.25, 0.25, -1.5) and t.tau_arm is arm


@pytest.mark.parametrize("bad, match", [("a", "expected a number"), (float("nan"), "finite")])
def test_sagittal_names_a_bad_wheel_torque(bad, match):
    with pytest.raises(TwmmInputError, match=f"tau_w: .*{match}"):
        Torques.sagittal(bad, np.zeros(3))
