"""The physical tables of a scenario for every plant (sim/scenario/plant_tables.py)."""

from __future__ import annotations

import math

import pytest

from twmm_wbc.sim.scenario.parse import ScenarioError, parse_scenario
from twmm_wbc.sim.scenario.tables import SPATIAL

#: a document on each side: the sagittal plant (no robot) and a 3D one
SIDES = {"sagittal": {}, SPATIAL: {"robot": "z1"}}


@pytest.mark.parametrize(("side", "axes"), [("sagittal", 2), (SPATIAL, 3)])
def test_a_disturbance_has_the_plants_force_axes(side, axes):
    push = {"link": "body" if side == "sagittal" else "ee", "start": 0.1}
    ok = parse_scenario({**SIDES[side], "commands": {"v": 0.0},
                         "disturbances": [{**push, "force": [1.0] * axes}]})  # fmt: skip
    assert ok.disturbances[0].force == (1.0,) * axes
    with pytest.raises(ScenarioError, match=r"disturbances\[0\]\.force: expected \[fx, "):
        parse_scenario({**SIDES[side], "disturbances": [{**push, "force": [1.0] * (5 - axes)}]})


def test_the_sagittal_plant_table_keeps_its_keys_and_states_the_engine():
    sc = parse_scenario({"plant": {"payload": 0.2, "arm_damping": 0.05}})
    assert sc.payload == 0.2 and sc.plant == {"arm_damping": 0.05, "engine": "sagittal"}
    spatial = parse_scenario({"robot": "z1", "plant": {"payload": 0.2}})
    assert spatial.payload == spatial.plant["payload"] == 0.2 and spatial.engine == "exact"
    assert spatial.fall_limit == pytest.approx(math.radians(30.0))
