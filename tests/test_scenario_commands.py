"""A scenario's [commands], one parser for every plant (sim/scenario/commands.py)."""

from __future__ import annotations

import math

import pytest

from twmm_wbc.sim.scenario.commands import ARM_GRAVITY_HOLD, COMMAND_KEYS
from twmm_wbc.sim.scenario.parse import ScenarioError, parse_scenario

PITCH = {"kind": "sine", "amplitude": 2.0, "frequency": 0.5, "unit": "deg"}


@pytest.mark.parametrize("about", ["origin", "start", "equilibrium"])
def test_a_pitch_target_means_the_same_on_both_plants(about):
    cmd = {"q0": {**PITCH, "about": about}}
    planar = parse_scenario({"commands": cmd}).commands["q0"]
    table4 = {"q_deg": [-30.0, 88.0, 55.0]}  # (the paper robot's 3D default is straight: singular)
    spatial = parse_scenario({"robot": "paper", "initial": table4, "commands": cmd}).control.q0
    assert planar == spatial and planar.about == about
    assert planar(0.5)[0] == pytest.approx(math.radians(2.0))


def test_a_bare_target_is_absolute_and_a_3d_file_says_so():
    planar = parse_scenario({"commands": {"q0": PITCH}}).commands["q0"]
    assert planar.about is None and planar.reference == "origin"
    # the old 3D meaning (an offset) is refused, naming the key and how to write either
    with pytest.raises(ScenarioError, match=r"^scenario\.commands\.q0: in a 3D scenario this "
                                            r"used to be .* about = 'equilibrium'"):  # fmt: skip
        parse_scenario({"robot": "z1", "commands": {"q0": PITCH}})


def test_the_sagittal_plant_takes_its_four_commands_and_refuses_the_rest():
    sc = parse_scenario({"commands": {"v": 0.2, "x_cog": {"kind": "hold"}, "z_cog": 0.3}})
    assert sorted(sc.commands) == ["v", "x_cog", "z_cog"] and sc.control is None
    assert sc.commands["x_cog"].kind == "hold" and sc.commands["z_cog"](1.0)[0] == 0.3
    refused = sorted(set(COMMAND_KEYS) - {"q0", "v", "x_cog", "z_cog"})
    assert refused == ["arm", "ee", "tau_l", "tau_r", "w", "waypoints", "y_cog"]
    with pytest.raises(ScenarioError, match=r"^scenario\.commands\.w: applies on a 3D plant"):
        parse_scenario({"commands": {"w": 0.1}})


def test_a_3d_file_is_a_torque_schedule_or_controlled():
    schedule = parse_scenario({"robot": "z1", "commands": {"tau_r": 0.5}})
    assert schedule.control is None and schedule.commands["arm"] == ARM_GRAVITY_HOLD
    controlled = parse_scenario({"robot": "z1", "commands": {"v": 0.1}})
    assert controlled.commands == {} and controlled.control.v(1.0)[0] == 0.1
    mixed = r"^scenario\.commands\.tau_r: an open-loop torque .*commands\.v\) cannot be mixed"
    with pytest.raises(ScenarioError, match=mixed):
        parse_scenario({"robot": "z1", "commands": {"tau_r": 0.5, "v": 0.1}})
