"""The heading loop."""

from __future__ import annotations

import math

import pytest

from twmm_wbc.control.yaw import YawGains, YawLoop, wrap_angle
from twmm_wbc.errors import TwmmInputError


def test_reference_model_is_rate_limited_and_capped():
    loop = YawLoop(YawGains(max_yaw_accel=2.0), 1e-3)
    loop.reset(0.0, 0.0)
    loop.yaw_acceleration(0.0, 0.0, 1.0, math.inf)
    assert loop.w_ref == pytest.approx(2e-3)
    for _ in range(2000):
        loop.yaw_acceleration(loop.psi_ref, loop.w_ref, 1.0, 0.4)
    assert loop.w_ref == pytest.approx(0.4)  # the cap, not the command


def test_holds_the_heading_and_corrects_across_the_wrap():
    loop = YawLoop(YawGains(), 1e-3)
    loop.reset(math.pi - 0.01, 0.0)
    # measured just across +-pi, 0.02 rad to the left of the reference: turn right
    assert loop.yaw_acceleration(-math.pi + 0.01, 0.0, 0.0, math.inf) < 0.0
    assert wrap_angle(3 * math.pi) == pytest.approx(-math.pi)


def test_gains_are_checked():
    with pytest.raises(TwmmInputError, match="k_psi"):
        YawGains(k_psi=-1.0)
