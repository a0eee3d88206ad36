"""The sagittal drive is a setting: ``Controller(robot, sagittal=True)`` on the one Robot is the
controller the deprecated ``Controller(sagittal_model(robot))`` builds, torque for torque, bit
for bit, over exp1 and with a model-error robot (exp3's l0 = 0.09 m, ``robot_from_params``); the
sagittal plant and its run setup take Robots."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from twmm_wbc import RobotParams, State, load_robot
from twmm_wbc.control.config import ControllerConfig
from twmm_wbc.control.controller import Controller
from twmm_wbc.errors import RobotDescriptionError, TwmmInputError
from twmm_wbc.robot.loading import robot_from_params
from twmm_wbc.robot.robot import Robot
from twmm_wbc.sim import Plant
from twmm_wbc.sim.plant.sagittal_model import PlanarRobot, sagittal_model
from twmm_wbc.sim.run.sagittal_setup import (
    build_robots,
    command_references,
    controller_options,
    scenario_command,
)
from twmm_wbc.sim.scenario.parse import load_scenario


def _deprecated(planar: PlanarRobot, **options) -> Controller:
    """``Controller(planar, **options)``, its DeprecationWarning silenced."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return Controller(planar, **options)


@pytest.mark.parametrize("model_error", [False, True], ids=["exp1", "exp1 with l0 = 0.09"])
def test_sagittal_true_is_the_planar_robots_controller_bit_for_bit(model_error):
    """Both controllers read the same plant states (the plant driven by the new one) and give
    the same torques, to the last bit, every tick of exp1 (12 s, the CoG task, the estimator
    "auto")."""
    sc = load_scenario("exp1")
    options = controller_options(sc)
    params = RobotParams(l0=0.09)
    robot = robot_from_params(params) if model_error else load_robot()
    planar = PlanarRobot.from_params(params) if model_error else sagittal_model(load_robot())
    assert options["sagittal"]  # (the sagittal plant's controller options say so)
    new, old = Controller(robot, **options), _deprecated(planar, **options)
    assert new.sagittal and old.sagittal and new.config == old.config
    plant = Plant(sagittal_model(load_robot()), dt=sc.dt)
    start = State.planar(q=np.array(sc.initial["q"]), dq=np.zeros(3))
    plant.reset(start)
    new.reset(start)
    old.reset(start)
    command = scenario_command(sc, command_references(planar, start))
    for k in range(round(sc.duration / sc.dt)):
        cmd, state = command(k * sc.dt), plant.state
        a, b = new.step(state, cmd), old.step(state, cmd)
        assert (a.tau_r, a.tau_l) == (b.tau_r, b.tau_l), k
        assert np.array_equal(a.tau_arm, b.tau_arm), k
        plant.step(a)
    assert not new.fallen


def test_the_planar_robot_is_the_deprecated_shorthand():
    """``Controller(PlanarRobot)`` warns, naming the new form, and is driven sagittally."""
    with pytest.warns(DeprecationWarning, match=r"Controller\(robot, sagittal=True\)"):
        ctrl = Controller(sagittal_model(load_robot()))
    assert ctrl.sagittal and ctrl.config.sagittal and ctrl.planar_robot is not None
    with pytest.warns(DeprecationWarning), pytest.raises(TwmmInputError, match="sagittal: a Pl"):
        Controller(sagittal_model(load_robot()), sagittal=False)  # (refused, not overridden)


def test_sagittal_is_a_checked_setting():
    assert not Controller(load_robot()).sagittal  # the default: driven in 3D
    with pytest.raises(TwmmInputError, match="sagittal: expected true or false"):
        ControllerConfig(sagittal="yes")
    with pytest.raises(RobotDescriptionError, match=r"sagittal \(z1\).*'joint1'"):
        Controller(load_robot("z1"), sagittal=True)


def test_the_sagittal_plant_takes_the_robot():
    """``Plant(robot)`` simulates the robot's planar model, with the payload it carries."""
    robot = load_robot()
    assert Plant(robot).robot is sagittal_model(robot)
    robot.set_payload(0.3, (0.0, 0.0, 0.01))
    plant = Plant(robot)
    assert plant.robot.payload_mass == 0.3 and sagittal_model(robot).payload_mass == 0.0
    assert plant.robot.arm_mass == pytest.approx(robot.arm_mass, abs=1e-12)


def test_a_model_error_robot_is_a_robot_whose_planar_model_is_the_old_one():
    """exp3's robots are Robots; the controller's (l0 = 0.09 m, ``robot_from_params``) has the
    planar model ``PlanarRobot.from_params`` built: the same reduced M, h and arm CoG, bit for
    bit."""
    plant_robot, ctrl_robot = build_robots(load_scenario("exp3"))
    assert isinstance(plant_robot, Robot) and isinstance(ctrl_robot, Robot)
    new, old = sagittal_model(ctrl_robot), PlanarRobot.from_params(RobotParams(l0=0.09))
    rng = np.random.default_rng(3)
    for _ in range(5):
        qr, vr = rng.normal(size=5), rng.normal(size=5)
        a, b = new.terms(qr, vr), old.terms(qr, vr)
        assert np.array_equal(a.M, b.M) and np.array_equal(a.h, b.h)
        assert np.array_equal(a.cog.pos, b.cog.pos) and np.array_equal(a.cog.J, b.cog.J)


def test_a_planar_scenario_refuses_a_controller_told_not_to_be_sagittal():
    """The sagittal plant's controller is sagittal: left unset (the default, None) or True
    it runs, an explicit ``sagittal=False`` (an option or a config's field) is refused, not
    overridden in silence."""
    from twmm_wbc.sim.run.experiments import run_scenario

    sc = load_scenario("exp1")
    for given in ({"sagittal": False}, {"config": ControllerConfig(sagittal=False)}):
        with pytest.raises(TwmmInputError, match=r"config\.sagittal: a planar scenario"):
            run_scenario(sc, **given)
    assert ControllerConfig().sagittal is None
    assert ControllerConfig().for_robot().sagittal is False
