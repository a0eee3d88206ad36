"""The Pinocchio model of the floating-pitch robot, assembled from a checked URDF.

The URDF describes the physical robot with the body as its root link (origin on the wheel axle).
Pinocchio needs a root joint, so :func:`assemble` adds a floating-pitch root: a prismatic joint
``base_x`` along world x (the axle position) carrying the frame ``axle``, and on it a revolute
joint ``pitch`` about +y (the passive pitch q0) that carries the URDF's body. The wheels are
children of the body, so a wheel joint measures the angle of the wheel *relative to the body*,
phi = theta_w - q0, and the motor torque acts on that joint; Pinocchio then accounts for the
reaction on the body by itself.

:func:`find_arm` then checks, on the model Pinocchio built, the rules only the kinematic tree can
tell: the body carries one serial arm besides the wheels, and every joint of the sagittal model
turns about +y.
"""

from __future__ import annotations

from dataclasses import dataclass

import pinocchio as pin

from ..errors import RobotDescriptionError
from .assembly import serial_chain
from .description import WHEEL_JOINTS

#: The root's prismatic joint along world x (the axle position x).
BASE_JOINT = "base_x"
#: The root's revolute joint about +y (the passive pitch q0), parent of the URDF's body.
PITCH_JOINT = "pitch"
#: The frame on ``base_x`` that the URDF's body hangs from (the vehicle frame's origin).
AXLE_FRAME = "axle"

#: Pinocchio's names of a revolute joint about +y (plain, and continuous: unbounded).
_REVOLUTE_Y = ("JointModelRY", "JointModelRUBY")


@dataclass
class Joints:
    """The joint ids of the assembled model that the reduced coordinates are made of.

    Attributes:
        base: the ``base_x`` joint. pitch: the ``pitch`` joint (it carries the body).
        wheels: the two wheel joints, in the order of ``WHEEL_JOINTS``.
        arm: the arm's joints from the body outwards.
    """

    base: int
    pitch: int
    wheels: list[int]
    arm: list[int]


def assemble(urdf_text: str, source: str) -> tuple[pin.Model, Joints]:
    """Build the Pinocchio model of a checked URDF on the floating-pitch root.

    Args:
        urdf_text: the URDF, already checked by :mod:`twmm_wbc.robot.description`.
        source: what to call it in error messages.

    Returns:
        The model and its joint ids.

    Raises:
        RobotDescriptionError: Pinocchio cannot read the URDF, or the arm breaks a rule of
            :func:`find_arm`.
    """
    # Two joints rather than one composite: Pinocchio 4.1's computeCoriolisMatrix is wrong for
    # a composite root (tests/test_model.py::test_reduced_dynamics_properties checks Mdot - 2C).
    base = pin.Model()
    jx = base.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), BASE_JOINT)
    base.addJointFrame(jx)
    axle = base.addBodyFrame(AXLE_FRAME, jx, pin.SE3.Identity(), -1)
    try:
        body = pin.buildModelFromXML(urdf_text, pin.JointModelRY(), PITCH_JOINT)
    except (RuntimeError, ValueError) as exc:
        raise RobotDescriptionError(f"urdf: Pinocchio cannot build {source}: {exc}") from exc
    model = pin.appendModel(base, body, axle, pin.SE3.Identity())
    pitch = model.getJointId(PITCH_JOINT)
    wheels = [model.getJointId(n) for n in WHEEL_JOINTS]
    arm = find_arm(model, pitch, wheels)
    return model, Joints(model.getJointId(BASE_JOINT), pitch, wheels, arm)


def find_arm(model: pin.Model, body: int, wheels: list[int]) -> list[int]:
    """The arm's joint ids from the body outwards, checking the arm's rules.

    Args:
        model: the assembled model.
        body: the joint carrying the body (``pitch``).
        wheels: the wheel joints.

    Raises:
        RobotDescriptionError: the body carries no or several joints besides the wheels, a joint
            of the arm has several children, or a wheel or arm joint is not revolute about +y.
    """
    m = model
    chain = serial_chain(m, body, wheels, "urdf")
    for j in chain + wheels:
        kind = m.joints[j].shortname()
        if kind not in _REVOLUTE_Y:
            raise RobotDescriptionError(
                f"urdf: joint {m.names[j]!r} must be revolute about +y (axis 0 1 0) for the "
                f"sagittal model, Pinocchio parsed it as {kind}"
            )
    return chain
