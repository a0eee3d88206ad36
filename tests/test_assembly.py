"""The floating-pitch Pinocchio model and the arm's rules checked on it."""

from __future__ import annotations

import pytest
from helpers import assert_urdf_refused

from twmm_wbc import RobotDescriptionError, make_urdf
from twmm_wbc.sim.plant.sagittal_assembly import AXLE_FRAME, BASE_JOINT, PITCH_JOINT, assemble


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda s: s.replace('<axis xyz="0 1 0"/>\n    <limit lower', '<axis xyz="1 0 0"/>\n'
                             '    <limit lower', 1), "about \\+y"),
        (lambda s: s.replace('<parent link="link1"/>', '<parent link="body"/>'), "one arm joint"),
    ],
)  # fmt: skip
def test_malformed_urdf_is_named(tmp_path, mutate, match):
    assert_urdf_refused(tmp_path, mutate(make_urdf()), match)


def test_floating_pitch_root():
    """base_x (prismatic x) carries the axle frame, pitch (revolute y) the URDF's body."""
    model, joints = assemble(make_urdf(), "make_urdf()")
    assert model.names[joints.base] == BASE_JOINT
    assert model.joints[joints.base].shortname() == "JointModelPX"
    assert model.names[joints.pitch] == PITCH_JOINT
    assert model.joints[joints.pitch].shortname() == "JointModelRY"
    assert model.parents[joints.pitch] == joints.base
    assert model.frames[model.getFrameId(AXLE_FRAME)].parentJoint == joints.base
    assert [model.names[j] for j in joints.wheels] == ["left_wheel_joint", "right_wheel_joint"]
    assert [model.names[j] for j in joints.arm] == ["joint1", "joint2", "joint3"]
    assert all(model.parents[j] == joints.pitch for j in [*joints.wheels, joints.arm[0]])


def test_pinocchio_refusal_is_named():
    with pytest.raises(RobotDescriptionError, match="Pinocchio cannot build somewhere"):
        assemble("<robot name='x'><link name='body'/><joint name='j'/></robot>", "somewhere")
