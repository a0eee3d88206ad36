"""The speed estimator that does not trust a slipping wheel (twmm_wbc/traction.py)."""

from __future__ import annotations

import math

import pytest

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.traction import SpeedEstimator, TractionConfig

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
