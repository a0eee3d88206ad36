"""mount_arm: the shipped arms load on their presets; models it cannot mount are refused with
an error naming the joint or link."""

from __future__ import annotations

import math
import re

import example_robot_data
import numpy as np
import pinocchio as pin
import pytest
from spatial_helpers import preset_file, spatial_robot

from twmm_wbc.errors import RobotDescriptionError, TwmmInputError
from twmm_wbc.robot.mount import lean_recovery_torque, mount_arm
from twmm_wbc.robot.presets import BaseParams, load_preset

ARMS = {"z1": 6, "kinova": 6, "panda": 7, "ur5": 6}


@pytest.mark.parametrize("name", list(ARMS))
def test_each_arm_mounts_on_its_preset(name):
    r = spatial_robot(name)
    preset = load_preset(name)
    raw = example_robot_data.load(name).model
    assert r.n_arm == ARMS[name]
    assert r.ee_frame is not None
    # every kilogram of the arm is on the robot (locked fingers and grippers included)
    base = preset.base
    assert r.total_mass == pytest.approx(
        sum(i.mass for i in raw.inertias) + base.body_mass + 2 * base.wheel_mass, abs=1e-9
    )
    assert r.wheel_mass == pytest.approx(2 * base.wheel_mass)
    assert (r.R, r.W) == (base.wheel_radius, base.tread)
    assert list(r.wheel_effort) == [base.wheel_effort] * 2
    # the arm's zero posture and joint axes are the package's: its first joint sits at the mount
    j1 = r.model.jointPlacements[r.arm_ids[0]]
    raw_j1 = raw.jointPlacements[1]
    assert j1.translation == pytest.approx((preset.mount * raw_j1).translation, abs=1e-12)
    assert all(np.isfinite(r.lower)) and all(r.lower < r.upper)


@pytest.mark.parametrize("name", list(ARMS))
def test_presets_follow_the_wheel_torque_rule(name):
    """wheel_effort = ceil(1.5 x the torque holding a 30 deg lean), as the docs state."""
    r = spatial_robot(name)
    assert r.wheel_effort[0] == math.ceil(1.5 * lean_recovery_torque(r))


def test_panda_fingers_are_locked():
    r = spatial_robot("panda")
    assert not any("finger" in n for n in r.arm_joint_names)
    assert all(r.model.joints[j].shortname() == "JointModelRZ" for j in r.arm_ids)


def test_kinova_continuous_joints_need_the_option():
    with pytest.raises(RobotDescriptionError, match=r"j2s6s200_joint_1.*continuous"):
        mount_arm("kinova", continuous_as_revolute=False)
    r = spatial_robot("kinova")
    assert r.upper[0] == pytest.approx(2 * math.pi)


def test_tip_fixed_to_the_base_is_no_chain():
    with pytest.raises(RobotDescriptionError, match="no chain of joints from the mount frame"):
        mount_arm("panda", tip="panda_link0")


def test_prismatic_joint_on_the_chain_is_refused():
    with pytest.raises(RobotDescriptionError, match="'panda_finger_joint1' is prismatic"):
        mount_arm("panda", tip="panda_leftfinger")


def _two_link_model(kind: pin.JointModel, mass2: float = 1.0, inertia2=None) -> pin.Model:
    m = pin.Model()
    m.name = "two_link"
    j1 = m.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "shoulder")
    m.addJointFrame(j1)
    m.appendBodyToJoint(j1, pin.Inertia.FromCylinder(1.0, 0.03, 0.3), pin.SE3.Identity())
    m.addBodyFrame("upper", j1, pin.SE3.Identity(), -1)
    j2 = m.addJoint(j1, kind, pin.SE3(np.eye(3), np.array([0, 0, 0.3])), "elbow")
    m.addJointFrame(j2)
    inert = pin.Inertia(mass2, np.zeros(3), np.eye(3) * 0.01 if inertia2 is None else inertia2)
    m.appendBodyToJoint(j2, inert, pin.SE3.Identity())
    m.addBodyFrame("fore", j2, pin.SE3.Identity(), -1)
    return m


def test_a_pin_model_mounts():
    r = mount_arm(_two_link_model(pin.JointModelRY()), base=BaseParams())
    assert r.arm_joint_names == ["shoulder", "elbow"]
    assert r.total_mass == pytest.approx(7.2 + 2.0 + 2.0)


def test_massless_link_is_refused():
    with pytest.raises(RobotDescriptionError, match=r"link .fore. has mass 0\.0"):
        mount_arm(_two_link_model(pin.JointModelRY(), mass2=0.0))


def test_non_positive_definite_inertia_is_refused():
    with pytest.raises(RobotDescriptionError, match=r"link .fore.*not positive definite"):
        mount_arm(_two_link_model(pin.JointModelRY(), inertia2=np.diag([0.01, 0.01, 0.0])))


def test_prismatic_pin_model_is_refused():
    with pytest.raises(RobotDescriptionError, match="'elbow' is prismatic"):
        mount_arm(_two_link_model(pin.JointModelPZ()))


def test_urdf_path_mounts(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(
        """<robot name="arm">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1.5"/><origin xyz="0 0 0.1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="20" velocity="3"/></joint>
</robot>"""
    )
    r = mount_arm(urdf)
    assert r.arm_joint_names == ["j1"]
    assert r.arm_effort[0] == 20.0
    with pytest.raises(RobotDescriptionError, match="no URDF file"):
        mount_arm(tmp_path / "missing.urdf")


def test_a_preset_file_of_ones_own_mounts_like_the_shipped_one(tmp_path):
    path = preset_file(tmp_path, **{"body_mass = 8.0": "body_mass = 9.5"})
    preset = load_preset(path)
    assert preset.name == "my_z1" and preset.source == "z1" and preset.base.body_mass == 9.5
    mine, shipped = mount_arm(path), mount_arm("z1")
    assert mine.name == "my_z1" and mine.arm_source == shipped.arm_source == "z1"
    assert mine.n_arm == shipped.n_arm
    assert mine.body_mass == pytest.approx(shipped.body_mass + 1.5, abs=1e-12)


#: the bounds the ready postures meet: the smallest singular value of the CoG task's Jacobian
#: (its rows on that arm) and of the end effector's position Jacobian over the arm's joints
#: [m/rad] (measured: CoG 0.077 (UR5) .. 0.137 (Z1), end effector 0.23 (Z1) .. 0.30 (UR5)),
#: and the static-equilibrium pitch there [deg] (measured -6.5 (Z1) .. -0.1 (Kinova))
READY_COG, READY_EE, READY_PITCH_DEG = 0.05, 0.15, 10.0


@pytest.mark.parametrize("name", list(ARMS))
def test_each_preset_ships_a_ready_posture_both_tasks_can_start_from(name):
    from twmm_wbc import Controller
    from twmm_wbc.control.posture import task_singular_values

    r = spatial_robot(name)
    q = r.ready
    assert q is not None and q.shape == (r.n_arm,)
    np.testing.assert_allclose(q, load_preset(name).ready_posture, atol=0.0)
    assert np.all(r.lower <= q) and np.all(q <= r.upper)
    fields = Controller(r).command_fields  # the CoG task's rows on this arm
    rows = [i for i, a in enumerate("xyz") if f"{a}_cog" in fields]
    s_cog, s_ee = task_singular_values(r, q, rows)
    assert s_cog > READY_COG and s_ee > READY_EE, (s_cog, s_ee)
    assert abs(math.degrees(r.static_equilibrium_pitch(q))) < READY_PITCH_DEG


@pytest.mark.parametrize(
    ("line", "needle"),
    [
        ("ready_deg = [0.0, 85.0]", "arm.ready_deg: 6 angles, one per joint of the arm"),
        ("ready_deg = [0.0, 85.0, 10.0, 0.0, 0.0, 0.0]",
         "arm.ready_deg[2]: must be in [-165, 0] deg (the joint limits), got 10"),
        ('ready_deg = "up"', "arm.ready_deg"),
    ],
)  # fmt: skip
def test_a_bad_ready_posture_is_refused_naming_the_key(tmp_path, line, needle):
    path = preset_file(tmp_path, **{"ready_deg = [0.0, 85.0, -82.5, 0.0, 0.0, 0.0]": line})
    with pytest.raises(TwmmInputError, match=re.escape(needle)):
        mount_arm(path)


def test_a_preset_without_a_ready_posture_has_none(tmp_path):
    path = preset_file(tmp_path, **{"ready_deg = [0.0, 85.0, -82.5, 0.0, 0.0, 0.0]": ""})
    assert load_preset(path).ready_posture is None and mount_arm(path).ready is None
