"""The base presets (twmm_wbc/robot/presets.py): the shipped ones, BaseParams' checks, and a user's
preset file refused naming the file and the key."""

from __future__ import annotations

import pytest
from spatial_helpers import ROBOTS, preset_file

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.presets import BaseParams, load_preset, preset_names


def test_presets_ship_for_each_arm():
    assert set(ROBOTS) - {"paper"} <= set(preset_names())
    with pytest.raises(TwmmInputError, match="'nope' is not one of"):
        load_preset("nope")


def test_bad_base_names_the_field():
    with pytest.raises(TwmmInputError, match=r"base\.body_mass: must be > 0"):
        BaseParams(body_mass=-1.0)
    with pytest.raises(TwmmInputError, match=r"base\.body_size"):
        BaseParams(body_size=(0.1, 0.0, 0.2))


@pytest.mark.parametrize(
    ("replace", "needle"),
    [
        ({"[arm]": "[arms]"}, "unknown table [arms] (allowed: [arm], [mount], [base])"),
        ({"tip = ": "tipp = "}, "unknown key arm.tipp (allowed in [arm]: source, tip, lock"),
        ({'source = "z1"\n': ""}, "arm.source is missing"),
        ({"body_mass = 8.0": "body_mass = -1.0"}, "base.body_mass"),
        ({"body_mass = 8.0": "body_mas = 8.0"}, "unknown key base.body_mas"),
        ({"xyz = [0.0, 0.0, 0.5]": "xyz = [0.0, 0.5]"}, "mount.xyz"),
        ({'source = "z1"': "source = 3"}, "arm.source must be a non-empty string, got 3"),
        ({"continuous_as_revolute = false": 'continuous_as_revolute = "no"'},
         "arm.continuous_as_revolute must be true or false"),
        ({"[mount]": "[mount"}, "not valid TOML"),
    ],
)  # fmt: skip
def test_a_bad_preset_file_is_refused_naming_the_file_and_key(tmp_path, replace, needle):
    path = preset_file(tmp_path, **replace)
    with pytest.raises(TwmmInputError) as err:
        load_preset(path)
    assert needle in str(err.value) and path in str(err.value), str(err.value)


def test_a_missing_preset_file_is_refused(tmp_path):
    with pytest.raises(TwmmInputError, match="cannot read"):
        load_preset(str(tmp_path / "nope.toml"))
