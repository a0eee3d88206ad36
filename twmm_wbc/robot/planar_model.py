"""Whether and how a :class:`~twmm_wbc.robot.robot.Robot` has a planar model
(:attr:`~twmm_wbc.robot.robot.Robot.planar`): every arm joint revolute about the body's y axis
and a URDF to build the :class:`~twmm_wbc.robot.planar.PlanarRobot` from."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..errors import RobotDescriptionError
from .planar import PlanarRobot
from .sagittal import _out_of_plane_joints

if TYPE_CHECKING:
    from .robot import Robot

__all__: list[str] = []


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
