"""The names before 0.3.0 (twmm_wbc.deprecated): each warns and is the one controller, config,
command, robot class, robot loader or state under its old name."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import (
    Command,
    Controller,
    ControllerConfig,
    Robot,
    RobotParams,
    State,
    load_robot,
)
from twmm_wbc.deprecated import (
    PhysicalState,
    SpatialCommand,
    SpatialControllerConfig,
    SpatialRobot,
    SpatialState,
    SpatialWholeBodyController,
    WholeBodyController,
    load_spatial_robot,
    spatial_robot_from_params,
)
from twmm_wbc.robot.loading import robot_from_params
from twmm_wbc.robot.mount import mount_arm
from twmm_wbc.sim.plant.sagittal_model import sagittal_model


def test_each_old_name_warns_and_is_the_new_one():
    robot = sagittal_model(load_robot())
    with pytest.warns(DeprecationWarning, match="WholeBodyController is deprecated.*Controller"):
        planar = WholeBodyController(robot, estimator=None)
    assert isinstance(planar, Controller) and planar.sagittal
    with pytest.warns(DeprecationWarning, match="SpatialWholeBodyController is deprecated"):
        spatial = SpatialWholeBodyController(mount_arm("z1"), estimator=None)
    assert isinstance(spatial, Controller) and not spatial.sagittal
    with pytest.warns(DeprecationWarning, match="SpatialControllerConfig is deprecated"):
        config = SpatialControllerConfig(balancer="pd")
    assert isinstance(config, ControllerConfig)
    with pytest.warns(DeprecationWarning, match="SpatialCommand is deprecated"):
        cmd = SpatialCommand(v=0.1, y_cog=0.0)
    assert isinstance(cmd, Command) and cmd.y_cog == 0.0


def test_the_old_controller_names_drive_as_the_new_one():
    """The planar name on the paper robot: the same torques as Controller, tick for tick."""
    robot = sagittal_model(load_robot())
    meas = State.planar(q0=0.01, q=np.radians([-30.0, 88.0, 55.0]), dq=np.zeros(3))
    new = Controller(load_robot(), sagittal=True, estimator=None)
    with pytest.warns(DeprecationWarning):
        old = WholeBodyController(robot, estimator=None)
    new.reset(meas)
    old.reset(meas)
    for k in range(50):
        cmd = Command(q0=0.001 * k)
        a, b = new.step(meas, cmd), old.step(meas, cmd)
        assert a.tau_w == b.tau_w and a.tau_w != 0.0
        np.testing.assert_array_equal(a.tau_arm, b.tau_arm)


def test_the_old_3d_config_defaults_are_the_3d_robots():
    """SpatialControllerConfig's defaults were the 3D controller's: the None fields of the one
    config take them on a 3D robot, and the planar controller's on the planar robot."""
    with pytest.warns(DeprecationWarning):
        old = SpatialControllerConfig()
    ctrl = Controller(mount_arm("z1"), old)
    c = ctrl.config
    assert type(c) is ControllerConfig
    assert (c.arm_task, c.arm_torque, c.cutoff_joint) == ("cog", "id", 1.0)
    assert (c.velocity.kx, c.payload_rls.apply_mass) == (4.0, 0.01)
    p = Controller(load_robot(), sagittal=True).config
    assert (p.arm_task, p.arm_torque, p.cutoff_joint) == ("hold", "dob", 80.0)
    assert (p.velocity.kx, p.payload_rls.apply_mass) == (0.3, 0.002)


def test_the_old_robot_names_warn_and_build_the_one_robot():
    """SpatialRobot, load_spatial_robot and spatial_robot_from_params warn, naming the new
    name, and give a Robot with the new loaders' dynamics, to the bit."""
    params = RobotParams(body_mass=7.5)
    c = np.array([0.1, -0.2, 0.3, 0.05, 0.4, -0.4, -0.5, 1.4, 0.9])
    for old, call, new in [
        ("load_spatial_robot", lambda: load_spatial_robot(), load_robot()),
        ("spatial_robot_from_params", lambda: spatial_robot_from_params(params),
         robot_from_params(params)),
    ]:  # fmt: skip
        with pytest.warns(DeprecationWarning, match=rf"{old} is deprecated.*twmm_wbc\."):
            robot = call()
        assert type(robot) is Robot
        np.testing.assert_array_equal(robot.mass_matrix(c), new.mass_matrix(c))
    ref = load_robot()
    with pytest.warns(DeprecationWarning, match=r"SpatialRobot is deprecated.*twmm_wbc\.Robot"):
        old = SpatialRobot(ref.model.copy(), ref.joints, ref.R, ref.W, name="old")
    assert isinstance(old, Robot) and old.n_arm == ref.n_arm
    np.testing.assert_array_equal(old.mass_matrix(c), ref.mass_matrix(c))


def test_the_old_state_names_warn_and_build_the_one_state():
    """PhysicalState(...) warns and returns the State driving straight (its old default arm
    of three joints kept), as do its from_reduced and from_dict; SpatialState is a State that
    warns; controller.spatial_measurement warns and hands the State back as it is."""
    values = dict(x=0.4, theta_w=2.0, q0=0.1, q=[0.1, 0.2, 0.3], dx=0.2, dq0=-0.3,
                  dq=[1.0, 2.0, 3.0])  # fmt: skip
    with pytest.warns(DeprecationWarning, match=r"PhysicalState is deprecated.*State\.planar"):
        old = PhysicalState(**values)
    new = State.planar(**values)
    assert type(old) is State and old.planar_dict() == new.planar_dict()
    assert np.array_equal(old.chart(), new.chart()) and np.array_equal(old.rates(), new.rates())
    with pytest.warns(DeprecationWarning):
        assert PhysicalState().n_arm == 3
    qr, vr = new.reduced(0.2)
    with pytest.warns(DeprecationWarning, match="PhysicalState.from_reduced is deprecated"):
        assert PhysicalState.from_reduced(qr, vr, 0.2).planar_dict() == (
            State.from_reduced(qr, vr, 0.2).planar_dict())  # fmt: skip
    with pytest.warns(DeprecationWarning, match="PhysicalState.trusted is deprecated"):
        fast = PhysicalState.trusted(0.4, 2.0, 0.1, np.zeros(3), 0.2, -0.3, np.zeros(3))
    assert (fast.theta_l, fast.v) == (2.0, 0.2)
    with pytest.warns(DeprecationWarning, match="PhysicalState.from_dict is deprecated"):
        assert PhysicalState.from_dict({"x": 0.4}, 3, 0.2).theta_w == 0.4 / 0.2
    with pytest.warns(DeprecationWarning, match="SpatialState is deprecated.*State"):
        spatial = SpatialState(psi=0.3, q=[0.1], dq=[0.0], v=0.5)
    assert isinstance(spatial, State) and spatial.dx == 0.5 * np.cos(0.3)
    import twmm_wbc.control.controller as controller

    with pytest.warns(DeprecationWarning, match="spatial_measurement is deprecated"):
        assert controller.spatial_measurement(new) is new


def test_the_old_payload_estimator_name_warns_and_is_the_one_estimator():
    """``PayloadRLS`` (0.2: ``twmm_wbc.PayloadRLS``, ``twmm_wbc.estimation.PayloadRLS``, the
    planar robot's) warns and builds the one payload estimator, which binds a Robot."""
    import importlib
    import warnings

    import twmm_wbc
    from twmm_wbc.control.estimation import SpatialPayloadRLS
    from twmm_wbc.deprecated import PayloadRLS

    with pytest.warns(DeprecationWarning, match="twmm_wbc.PayloadRLS is deprecated"):
        assert twmm_wbc.PayloadRLS is PayloadRLS
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        old = importlib.import_module("twmm_wbc.estimation")
    assert old.PayloadRLS is PayloadRLS and issubclass(PayloadRLS, SpatialPayloadRLS)
    with pytest.warns(DeprecationWarning, match="PayloadRLS is deprecated.*SpatialPayloadRLS"):
        est = PayloadRLS()
    est.bind(load_robot().copy())
    est.reset(None, State(q=np.radians([-30.0, 88.0, 55.0]), dq=np.zeros(3)))
    assert est.log()["payload_mass"] == 0.0


def test_the_old_terms_name_warns_and_is_the_one_terms():
    """``twmm_wbc.robot.terms.SpatialTerms`` (before 0.3.0) warns when it is looked up and
    when it is built, and builds the controller's one terms object, sagittal view included."""
    import twmm_wbc.robot.terms as terms_module
    from twmm_wbc.robot.terms import SagittalTerms, Terms

    with pytest.warns(DeprecationWarning, match="SpatialTerms is deprecated.*robot.terms.Terms"):
        old = terms_module.SpatialTerms
    assert issubclass(old, Terms)
    with pytest.warns(DeprecationWarning, match="SpatialTerms is deprecated.*robot.terms.Terms"):
        terms = old(load_robot())
    assert isinstance(terms, Terms) and isinstance(terms.sagittal, SagittalTerms)
    with pytest.raises(AttributeError):
        _ = terms_module.NoSuchTerms
