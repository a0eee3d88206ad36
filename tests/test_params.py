"""The URDF writer and the robot parameters."""

from __future__ import annotations

import pytest

from twmm_wbc import RobotParams, TwmmInputError, make_urdf
from twmm_wbc.robot.description import default_urdf_path


def test_shipped_urdf_is_the_generated_one():
    assert default_urdf_path().read_text() == make_urdf(RobotParams())


@pytest.mark.parametrize(
    "field, value",
    [
        ("wheel_radius", 0.0),
        ("body_mass", -1.0),
        ("l0", float("nan")),
        ("link_masses", (1.0, -0.5, 0.2)),
        ("link_lengths", (0.2, 0.2)),
        ("lower_limits", (0.0, -1.0, -1.0)),
    ],
)
def test_bad_parameter_is_named(field, value):
    base = RobotParams()
    if field == "lower_limits":
        value = (base.upper_limits[0] + 0.1, -1.0, -1.0)
    with pytest.raises(TwmmInputError, match=field.split("_")[0]):
        base.replace(**{field: value})


def test_unknown_parameter_lists_allowed():
    with pytest.raises(TwmmInputError, match="allowed"):
        RobotParams().replace(l00=0.1)


def test_with_arm_keeps_mass_and_reach():
    p = RobotParams.with_arm(7)
    assert p.n_arm == 7
    assert sum(p.link_masses) == pytest.approx(2.15)
    assert sum(p.link_lengths) == pytest.approx(0.54)
