"""The names before 0.3.0 (twmm_wbc.deprecated): each warns and is the one controller, config,
command, robot class or robot loader under its old name."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import (
    Command,
    Controller,
    ControllerConfig,
    PhysicalState,
    Robot,
    RobotParams,
    load_robot,
)
from twmm_wbc.deprecated import (
    SpatialCommand,
    SpatialControllerConfig,
    SpatialRobot,
    SpatialWholeBodyController,
    WholeBodyController,
    load_spatial_robot,
    spatial_robot_from_params,
)
from twmm_wbc.mount import mount_arm
from twmm_wbc.robot_loading import robot_from_params


def test_each_old_name_warns_and_is_the_new_one():
    robot = load_robot().planar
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
    robot = load_robot().planar
    meas = PhysicalState(q0=0.01, q=np.radians([-30.0, 88.0, 55.0]), dq=np.zeros(3))
    new = Controller(robot, estimator=None)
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
    p = Controller(load_robot().planar).config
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
