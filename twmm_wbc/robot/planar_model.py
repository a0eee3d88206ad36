"""Whether and how a :class:`~twmm_wbc.robot.robot.Robot` has a planar model
(:attr:`~twmm_wbc.robot.robot.Robot.planar`): every arm joint revolute about the body's y axis
and a URDF to build the :class:`~twmm_wbc.robot.planar.PlanarRobot` from."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..errors import RobotDescriptionError
from .planar import PlanarRobot

if TYPE_CHECKING:
    from .robot import Robot

__all__: list[str] = []


def _out_of_plane_joints(robot: Robot) -> list[str]:
    """The arm joints of ``robot`` that are not revolute about the body's +y axis at the zero
    posture (the planar model's rule, :mod:`twmm_wbc.robot.planar_assembly`)."""
    m = robot.model
    d = m.createData()
    q = pin.neutral(m)
    pin.forwardKinematics(m, d, q)
    body = d.oMi[robot.pitch_id].rotation
    out = []
    for j in robot.arm_ids:
        if m.joints[j].nv != 1:
            out.append(m.names[j])
            continue
        iv = m.joints[j].idx_v
        # the joint's motion subspace in its own frame: a revolute joint's axis is the angular part
        motion = pin.computeJointJacobian(m, d, q, j)[:, iv]
        axis = body.T @ d.oMi[j].rotation @ motion[3:]
        if not (np.allclose(motion[:3], 0.0) and np.allclose(axis, (0.0, 1.0, 0.0))):
            out.append(m.names[j])
    return out


def _planar_model(robot: Robot) -> PlanarRobot:
    """:attr:`Robot.planar`'s model, built from the robot's URDF text, or the reason it cannot
    be (raised)."""
    off = _out_of_plane_joints(robot)
    if off:
        raise RobotDescriptionError(
            f"robot.planar ({robot.name}): the planar model needs every arm joint revolute "
            f"about the body's y axis (an arm in the sagittal plane); {', '.join(map(repr, off))} "
            "turn(s) out of it: drive this robot in 3D (Controller(robot))"
        )
    if robot.urdf_text is None:
        raise RobotDescriptionError(
            f"robot.planar ({robot.name}): the robot was built from a Pinocchio model "
            "(mount_arm), not from a URDF, and the planar model is built from the URDF: load "
            "it with load_robot(<URDF path>)"
        )
    return PlanarRobot(robot.urdf_path, robot.urdf_text, robot.R, robot.tread, robot.link_coms)


def check_sagittal(robot: Robot) -> None:
    """Raise unless ``robot`` can be driven through its sagittal view (every arm joint revolute
    about the body's y axis).

    Raises:
        RobotDescriptionError: naming the joints that turn out of the sagittal plane.
    """
    off = _out_of_plane_joints(robot)
    if off:
        raise RobotDescriptionError(
            f"sagittal ({robot.name}): driving a robot through its sagittal view needs every "
            f"arm joint revolute about the body's y axis; {', '.join(map(repr, off))} turn(s) "
            "out of the sagittal plane: drive this robot in 3D (sagittal=False)"
        )
