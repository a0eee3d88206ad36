"""``run_scenario``: one entry point for every scenario, one result type (issue 20 item 4)."""

from __future__ import annotations

import pytest

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.planar import PlanarRobot
from twmm_wbc.robot.robot import Robot
from twmm_wbc.sim.run import experiments, policy
from twmm_wbc.sim.run.experiments import RunResult, run_scenario
from twmm_wbc.sim.scenario.parse import parse_scenario

#: a 50 ms coast of the Z1, open loop (no controller), and a controlled one
Z1_COAST = {"robot": "z1", "duration": 0.05, "initial": {"q0_deg": "equilibrium", "v": 0.5},
            "plant": {"mu": 0.8}}  # fmt: skip
Z1_HELD = {"robot": "z1", "duration": 0.05, "initial": {"q0_deg": "equilibrium"},
           "commands": {"v": 0.0}}  # fmt: skip


def test_one_entry_point_runs_a_planar_and_a_3d_scenario_into_one_result():
    planar = run_scenario(parse_scenario({"duration": 0.05}))
    coast = run_scenario(parse_scenario(Z1_COAST))
    held = run_scenario(parse_scenario(Z1_HELD))
    for res in (planar, coast, held):
        assert type(res) is RunResult and res.log.status == "balanced"
        assert res.columns == list(res.log.columns)
    assert isinstance(planar.robot, PlanarRobot) and planar.mu is None
    assert isinstance(coast.robot, Robot) and coast.mu == 0.8
    # what run.json says about the controller: its configuration, the arm task's solver
    assert planar.controller_record["arm_task_solver"] is None
    assert planar.controller_record["balancer"] == planar.controller.config.part_names()["balancer"]
    assert coast.controller is None and coast.controller_record is None  # open loop: none
    assert held.controller is not None and held.controller_record["balancer"] == "backstepping"
    assert "cog_targets" in held.controller_record  # the scenario's choices, with the gains


def test_run_scenario_refuses_what_the_robot_has_not():
    with pytest.raises(TwmmInputError, match=r"^run_scenario: balancer: a 3D scenario's contr"):
        run_scenario(parse_scenario(Z1_HELD), balancer="pd")
    with pytest.raises(TwmmInputError, match=r"^run_scenario: policy: a planar scenario"):
        run_scenario(parse_scenario({"duration": 0.05}), policy=lambda t, s: (0.0, 0.0, []))


def test_the_old_names_run_the_one_entry_point_and_warn():
    sc = parse_scenario(Z1_COAST)
    with pytest.warns(DeprecationWarning, match="run_scenario3d is deprecated"):
        old = policy.run_scenario3d(sc)
    new = run_scenario(sc)
    assert old.metrics == new.metrics and old.columns == new.columns
    with pytest.warns(DeprecationWarning, match="Result3D is deprecated"):
        assert policy.Result3D is RunResult
    with pytest.warns(DeprecationWarning, match="ExperimentResult is deprecated"):
        assert experiments.ExperimentResult is RunResult
    planar = run_scenario(parse_scenario({"duration": 0.05}))
    with pytest.warns(DeprecationWarning, match="plant_robot is deprecated"):
        assert planar.plant_robot is planar.robot
