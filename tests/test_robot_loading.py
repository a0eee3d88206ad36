"""load_robot and robot_from_params (twmm_wbc.robot.loading): every spec kind gives the one
Robot, bad specs are named with what is allowed, and sagittal_model(robot) is the planar model of
old, term for term."""

from __future__ import annotations

import gc
import shutil
import weakref

import numpy as np
import pytest
from helpers import random_state

from twmm_wbc import (
    Robot,
    RobotDescriptionError,
    RobotParams,
    TwmmInputError,
    load_robot,
    make_urdf,
)
from twmm_wbc.robot.loading import robot_from_params, robot_specs
from twmm_wbc.robot.mount import mount_arm
from twmm_wbc.robot.presets import _presets_dir, preset_names
from twmm_wbc.sim import Plant
from twmm_wbc.sim.plant.sagittal_model import PlanarRobot, sagittal_model

PRESETS = preset_names()


def test_the_specs_are_paper_then_every_preset():
    assert robot_specs() == ["paper", *PRESETS] and {"z1", "panda"} <= set(PRESETS)


def test_paper_is_the_shipped_urdf_by_any_spelling(tmp_path):
    """'paper', None and the shipped file's path (str or Path) give the same robot; its URDF
    text is kept for the planar model."""
    paper = load_robot()
    assert type(paper) is Robot and paper.n_arm == 3 and paper.urdf_path is not None
    c = np.array([0.3, 0.1, 0.2, 0.05, 0.7, -0.4, -0.5, 1.4, 0.9])
    for spec in ("paper", None, paper.urdf_path, str(paper.urdf_path)):
        robot = load_robot(spec)
        assert type(robot) is Robot and robot.urdf_text == paper.urdf_text
        np.testing.assert_array_equal(robot.mass_matrix(c), paper.mass_matrix(c))


def test_urdf_text_and_a_copied_file_load_the_same_robot(tmp_path):
    text = make_urdf(RobotParams(body_mass=7.5))
    path = tmp_path / "mine.urdf"
    path.write_text(text)
    from_text, from_file = load_robot("\n  " + text), load_robot(path)
    assert from_text.urdf_path is None and from_text.urdf_text == text
    assert from_file.urdf_path == path
    assert from_text.body_mass == from_file.body_mass == 7.5
    params = robot_from_params(RobotParams(body_mass=7.5))
    assert type(params) is Robot and params.urdf_path is None and params.urdf_text == text


@pytest.mark.parametrize("name", PRESETS)
def test_each_preset_by_name_is_its_mounted_robot(name):
    """A preset's name mounts its arm on its base, at its ready posture, as mount_arm does."""
    robot, ref = load_robot(name), mount_arm(name)
    assert type(robot) is Robot and robot.name == name and robot.urdf_text is None
    assert robot.arm_joint_names == ref.arm_joint_names
    assert robot.ready is not None
    np.testing.assert_array_equal(robot.ready, ref.ready)
    assert robot.total_mass == ref.total_mass


def test_a_users_preset_file_by_its_path(tmp_path):
    """A preset TOML outside the package (str or Path) is read as the shipped one is."""
    path = tmp_path / "my_z1.toml"
    shutil.copy(_presets_dir() / "z1.toml", path)
    text = path.read_text().replace("body_mass = 8.0", "body_mass = 9.0")
    path.write_text(text)
    z1 = load_robot("z1")
    for spec in (path, str(path)):
        mine = load_robot(spec)
        assert type(mine) is Robot and mine.name == "my_z1"
        assert mine.body_mass == pytest.approx(z1.body_mass + 1.0, abs=1e-12)
        np.testing.assert_array_equal(mine.ready, z1.ready)


@pytest.mark.parametrize(
    "spec, error, match",
    [
        ("z2", TwmmInputError, r"robot: 'z2' is not a robot spec \(allowed: one of 'paper', "
         r"'kinova', 'panda', 'ur5', 'z1', a preset file \(\*\.toml\), a URDF file's path, or "
         r"URDF text\)"),
        (3, TwmmInputError, r"robot: 3 \(a int\) is not a robot spec \(allowed: one of 'paper'"),
        ("missing.toml", TwmmInputError, r"preset: cannot read 'missing\.toml'"),
        ("missing.urdf", RobotDescriptionError, r"urdf: no such file 'missing\.urdf'"),
        ("<robot", RobotDescriptionError, r"the URDF text.*XML"),
    ],
)  # fmt: skip
def test_a_bad_spec_is_named_with_what_is_allowed(spec, error, match):
    with pytest.raises(error, match=match):
        load_robot(spec)


def test_planar_is_the_old_planar_robot_term_for_term():
    """sagittal_model(robot) has the planar model's M, h and arm CoG (position, Jacobian, drift) of
    the same URDF to 1e-12, at random states, for the shipped robot and one from params."""
    rng = np.random.default_rng(20)
    params = RobotParams(body_mass=7.5, link_lengths=(0.4, 0.35, 0.3))
    cases = [(load_robot(), PlanarRobot.from_urdf()),
             (robot_from_params(params), PlanarRobot.from_params(params))]  # fmt: skip
    for robot, old in cases:
        planar = sagittal_model(robot)
        assert type(planar) is PlanarRobot and planar.urdf_text == old.urdf_text
        assert planar.urdf_path == old.urdf_path
        for _ in range(5):
            qr, vr = random_state(rng, old)
            a, b = planar.terms(qr, vr), old.terms(qr, vr)
            np.testing.assert_allclose(a.M, b.M, rtol=0.0, atol=1e-12)
            np.testing.assert_allclose(a.h, b.h, rtol=0.0, atol=1e-12)
            for key in ("pos", "vel", "J", "dJdq"):
                got, want = getattr(a.cog, key), getattr(b.cog, key)
                np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12)


def test_the_sagittal_model_is_built_once_and_a_copy_gets_its_own():
    """sim's cache keeps the behaviour of the Robot's old ``_planar``: one model per Robot, a
    copy gets its own, the robot's ``set_payload`` leaves the model as described and reaches
    the plant's model (on the plant's own copy), and the cache keeps no robot alive."""
    robot = load_robot().copy()
    model = sagittal_model(robot)
    assert model is sagittal_model(robot)
    twin = robot.copy()
    assert sagittal_model(twin) is not model and sagittal_model(twin).total_mass == model.total_mass
    robot.set_payload(0.3, (0.0, 0.0, 0.01))
    assert sagittal_model(robot) is model and model.payload_mass == 0.0
    loaded = Plant(robot).robot
    assert loaded is not model and loaded.payload_mass == 0.3
    assert loaded.total_mass == pytest.approx(model.total_mass + 0.3, abs=1e-12)
    robot.set_payload(0.0)
    assert Plant(robot).robot is model
    with pytest.warns(DeprecationWarning, match=r"Robot\.planar is deprecated.*sagittal_model"):
        assert robot.planar is model  # the deprecated property: the same cache
    gone = weakref.ref(twin)
    del twin
    gc.collect()
    assert gone() is None


def test_planar_refuses_an_arm_that_leaves_the_sagittal_plane():
    """The Z1's base yaw and wrist joints, a URDF's joint about x: each named."""
    with pytest.raises(RobotDescriptionError, match=r"sagittal_model \(z1\).*'joint1', 'joint5', "
                       r"'joint6' turn\(s\) out of the sagittal plane"):  # fmt: skip
        _ = sagittal_model(load_robot("z1"))
    text = make_urdf()
    at = text.index('name="joint1"')
    text = text[:at] + text[at:].replace('<axis xyz="0 1 0"/>', '<axis xyz="1 0 0"/>', 1)
    robot = load_robot(text)  # the 3D model takes any revolute arm
    assert robot.n_arm == 3
    with pytest.raises(RobotDescriptionError, match=r"about the body's y axis.*'joint1' turn"):
        _ = sagittal_model(robot)


def test_planar_needs_the_urdf_it_is_built_from():
    robot = load_robot().copy()
    robot.urdf_text = None  # as a robot mounted from a Pinocchio model
    with pytest.raises(RobotDescriptionError, match=r"built from a Pinocchio model"):
        _ = sagittal_model(robot)
