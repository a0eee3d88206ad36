"""The scenario's tables, one parser each for every robot and plant (sim/scenario/tables.py)."""

from __future__ import annotations

import pytest

from twmm_wbc.sim.scenario.parse import ScenarioError, parse_scenario
from twmm_wbc.sim.scenario.tables import ONLY_ON, SPATIAL

#: a document on each side: the sagittal plant (no robot) and a 3D one
SIDES = {"sagittal": {}, SPATIAL: {"robot": "z1"}}


def _with_key(table: str, key: str, side: str) -> dict:
    """A scenario on ``side``'s plant that gives ``table.key`` (a value of the right kind
    would not matter: the key is refused before its value is read)."""
    doc = {"duration": 0.5, **SIDES[side]}
    value = {"ee": [{"point": "start"}], "bumps": [], "waypoints": {}}.get(key, 0.0)
    doc[table] = {key: value}
    return doc


@pytest.mark.parametrize(
    ("table", "key"),
    [pytest.param(t, k, id=f"{t}.{k}") for t, keys in ONLY_ON.items() for k in keys],
)
def test_a_key_of_one_plant_is_refused_on_the_other_naming_it_and_why(table, key):
    side, why = ONLY_ON[table][key]
    other = SPATIAL if side == "sagittal" else "sagittal"
    engine = "sagittal" if other == "sagittal" else "exact"
    with pytest.raises(ScenarioError) as err:
        parse_scenario(_with_key(table, key, other))
    where = "the sagittal plant" if side == "sagittal" else "a 3D plant (exact, mujoco)"
    assert str(err.value) == (
        f"scenario.{table}.{key}: applies on {where} only, and this scenario runs on "
        f"{engine!r}: {why}"
    )


def test_the_start_speed_is_one_key_on_the_sagittal_plant():
    by_v = parse_scenario({"initial": {"v": 0.3}})
    by_dx = parse_scenario({"initial": {"dx": 0.3}})
    assert by_v.initial == by_dx.initial and by_v.initial["dx"] == 0.3
    with pytest.raises(ScenarioError, match=r"^scenario\.initial\.v: .* give dx or v, not both"):
        parse_scenario({"initial": {"v": 0.3, "dx": 0.3}})


def test_the_equilibrium_pitch_is_the_same_on_both_plants_of_the_paper_robot():
    q = [-20.0, 70.0, 40.0]
    planar = parse_scenario({"initial": {"q0_deg": "equilibrium", "q_deg": q}})
    spatial = parse_scenario({"robot": "paper", "initial": {"q0_deg": "equilibrium", "q_deg": q}})
    assert planar.kind == "planar" and spatial.kind == "3d"
    assert planar.initial["q0"] == pytest.approx(spatial.initial["q0"], abs=1e-12)
    assert planar.initial["q0"] != 0.0 and planar.initial["q"] == spatial.initial["q"]


@pytest.mark.parametrize("side", list(SIDES))
def test_a_part_name_gets_one_message_on_every_plant(side):
    doc = {**SIDES[side], "controller": {"balancer": "mpc"}}
    with pytest.raises(ScenarioError) as err:
        parse_scenario(doc)
    assert (
        str(err.value) == "scenario.controller.balancer: 'mpc' is not one of backstepping, pd, lqr"
    )


def test_the_controller_defaults_are_stated_per_plant():
    planar = parse_scenario({"duration": 1.0}).controller
    spatial = parse_scenario({"robot": "z1", "commands": {"v": 0.0}}).controller
    shared = ("balancer", "coupling", "arm_task", "fall_limit_deg")
    assert {k: planar[k] for k in shared} == {k: spatial[k] for k in shared}
    assert planar["arm_torque"] == "dob" and spatial["arm_torque"] == "id"  # README says so
    # a torque schedule keeps only the fall limit
    assert parse_scenario({"robot": "z1", "commands": {"tau_r": 0.1}}).controller == {
        "fall_limit_deg": 30.0
    }


def test_estimator_none_reaches_the_planar_controller_as_none():
    from twmm_wbc.sim.run.experiments import controller_options

    sc = parse_scenario({"controller": {"estimator": "none"}})
    assert sc.controller["estimator"] == "none" and controller_options(sc)["estimator"] is None
