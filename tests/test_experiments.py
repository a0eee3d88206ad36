"""``run_scenario``: one entry point for every scenario, one result type (issue 20 item 4)."""

from __future__ import annotations

import dataclasses

import pytest

from twmm_wbc.control.config import ControllerConfig
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.robot import Robot
from twmm_wbc.sim.cli.common import apply_controller_flags
from twmm_wbc.sim.run import experiments, policy
from twmm_wbc.sim.run.experiments import RunResult, run_scenario
from twmm_wbc.sim.run.setup import scenario_config
from twmm_wbc.sim.scenario.overrides import with_controller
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
    assert isinstance(planar.robot, Robot) and planar.mu is None  # one Robot on every plant
    assert isinstance(coast.robot, Robot) and coast.mu == 0.8
    # what run.json says about the controller: its configuration, the arm task's solver
    assert planar.controller_record["arm_task_solver"] is None
    assert planar.controller_record["balancer"] == planar.controller.config.part_names()["balancer"]
    assert coast.controller is None and coast.controller_record is None  # open loop: none
    assert held.controller is not None and held.controller_record["balancer"] == "backstepping"
    assert "cog_targets" in held.controller_record  # the scenario's choices, with the gains


def test_run_scenario_refuses_what_the_robot_has_not():
    with pytest.raises(TwmmInputError, match=r"^scenario.controller.balancer: sets the contr"):
        run_scenario(parse_scenario(Z1_COAST), balancer="pd")  # an open-loop schedule: none
    with pytest.raises(TwmmInputError, match=r"^scenario.controller.qp_fast: .*sagittal"):
        run_scenario(parse_scenario(Z1_HELD), qp_fast=False)  # a key the 3D plant has not
    with pytest.raises(TwmmInputError, match=r"^scenario.controller: unknown key 'no_such'"):
        run_scenario(parse_scenario({"duration": 0.05}), no_such=1)
    with pytest.raises(TwmmInputError, match=r"^run_scenario: policy: a planar scenario"):
        run_scenario(parse_scenario({"duration": 0.05}), policy=lambda t, s: (0.0, 0.0, []))
    with pytest.raises(TwmmInputError, match=r"^run_scenario: config: the run has no contr"):
        run_scenario(parse_scenario(Z1_COAST), config=ControllerConfig())


@pytest.mark.parametrize("doc", [{"duration": 0.05}, Z1_HELD], ids=["paper", "z1"])
def test_controller_options_are_the_scenarios_controller_keys_for_every_robot(doc):
    """run_scenario's controller options set the scenario's [controller] keys, as the file
    would and as twmm run's flags do (one way: with_controller), on the paper robot's
    sagittal plant and on the Z1's 3D plant."""
    keys = {"balancer": "pd", "estimator": "none", "arm_torque": "dob"}
    in_file = parse_scenario(doc | {"controller": keys})
    want = run_scenario(in_file)
    by_options = run_scenario(parse_scenario(doc), balancer="pd", estimator=None,
                              arm_torque="dob")  # fmt: skip
    flagged = apply_controller_flags(keys, parse_scenario(doc))
    assert flagged.controller == in_file.controller
    assert flagged.control == in_file.control
    assert by_options.metrics == want.metrics
    assert by_options.controller_record == want.controller_record
    assert by_options.controller.config.part_names()["balancer"] == "pd"
    assert by_options.controller.estimator is None


def test_controller_keys_keep_what_was_changed_by_hand():
    """A scenario changed by dataclasses.replace keeps the change when keys are set."""
    sc = dataclasses.replace(parse_scenario({"duration": 1.0}), duration=0.02, payload=0.3)
    out = with_controller(sc, {"balancer": "pd"})
    assert (out.duration, out.payload) == (0.02, 0.3)
    assert out.controller["balancer"] == "pd" and out.source["controller"] == {"balancer": "pd"}
    assert with_controller(sc, {}) is sc


def test_a_configuration_runs_in_place_of_the_scenarios_on_every_plant():
    for doc in ({"duration": 0.05}, Z1_HELD):
        sc = parse_scenario(doc)
        config = dataclasses.replace(scenario_config(sc), balancer="pd")
        res = run_scenario(sc, config=config)
        assert res.controller.config.part_names()["balancer"] == "pd"
        assert res.metrics == run_scenario(sc, balancer="pd").metrics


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


def test_one_setup_for_every_plant_and_a_policy_on_a_3d_plant():
    """setup_run: one entry of PLANTS per kind of scenario, the same steps; a 3D scenario
    runs a policy given to it (its own open-loop schedule without one), the sagittal plant
    none."""
    from twmm_wbc.sim.run.driver import ControllerDriver
    from twmm_wbc.sim.run.policy import OpenLoopPolicy
    from twmm_wbc.sim.run.setup import PLANTS, setup_run

    assert set(PLANTS) == {"planar", "3d"}
    planar = setup_run(parse_scenario({"duration": 0.05}))
    coast = setup_run(parse_scenario(Z1_COAST))
    assert isinstance(planar.driver, ControllerDriver) and planar.entry is PLANTS["planar"]
    assert isinstance(coast.driver.policy, OpenLoopPolicy) and coast.entry is PLANTS["3d"]
    assert coast.run().metrics == run_scenario(parse_scenario(Z1_COAST)).metrics
    seen = []

    def policy(t, state):
        seen.append(t)
        return 0.0, 0.0, coast.plant.robot.generalized_gravity(state.chart())[3:]

    res = run_scenario(parse_scenario(Z1_HELD), policy=policy)
    assert len(seen) == 51 and res.controller is None


@pytest.mark.parametrize("doc", [{"duration": 0.05}, Z1_HELD], ids=["paper", "z1"])
def test_a_configuration_field_no_key_sets_is_an_option_on_every_robot(doc):
    """A ControllerConfig field that no [controller] key sets (here arm_kp) changes the
    configuration the controller runs, on the sagittal plant and on a 3D one."""
    res = run_scenario(parse_scenario(doc), arm_kp=100.0, balancer="pd")
    assert res.controller.config.arm_kp == 100.0
    assert res.controller.config.part_names()["balancer"] == "pd"
    with pytest.raises(TwmmInputError, match=r"^run_scenario: arm_kp: the run has no contr"):
        run_scenario(parse_scenario(Z1_COAST), arm_kp=100.0)


@pytest.mark.parametrize("doc", [{"duration": 0.05}, Z1_HELD], ids=["paper", "z1"])
def test_the_controller_believes_a_given_robot_on_every_plant(doc):
    """``controller_robot``: the controller runs on the model it is given (the same dynamics
    with a heavier arm here: another arm CoG, so other torques), the plant is the scenario's."""
    from twmm_wbc.robot.identifiability import with_arm_mass

    sc = parse_scenario(doc)
    plain = run_scenario(sc)
    given = with_arm_mass(plain.robot, 1.2 * plain.robot.arm_mass)
    res = run_scenario(sc, controller_robot=given)
    assert res.log.status == "balanced"
    assert res.controller.robot.arm_mass == pytest.approx(given.arm_mass, rel=1e-12)
    assert res.robot.arm_mass == pytest.approx(plain.robot.arm_mass)  # the plant as built
    tau = [k for k in res.columns if k.startswith("tau")]
    moved = max(abs(res.log[k] - plain.log[k]).max() for k in tau)
    assert moved > 1e-3  # [N m]


def test_a_given_controller_robot_must_be_the_scenarios_robot():
    from twmm_wbc.robot.loading import load_robot

    sc = parse_scenario(Z1_HELD)
    with pytest.raises(TwmmInputError, match=r"controller_robot: a model of the scenario's robot"):
        run_scenario(sc, controller_robot=load_robot("panda"))
    with pytest.raises(TwmmInputError, match=r"controller_robot: a twmm_wbc Robot, got str"):
        run_scenario(sc, controller_robot="z1")
    with pytest.raises(TwmmInputError, match=r"controller_robot: the run has no controller"):
        run_scenario(parse_scenario(Z1_COAST), controller_robot=load_robot("z1"))
