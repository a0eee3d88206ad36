"""What :class:`~twmm_wbc.robot.robot.Robot`'s kinematic queries return: the arm CoG with its
Jacobian and drift (:class:`SpatialCoG`) and the end-effector frame's (:class:`EEKinematics`),
both in the vehicle frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["EEKinematics", "SpatialCoG"]


@dataclass
class SpatialCoG:
    """The arm's centre of gravity in the vehicle frame and its kinematics.

    Attributes:
        pos: (x_cog, y_cog, z_cog) [m]. vel: its rate in the vehicle frame [m/s].
        J: 3 x (1 + n_arm) Jacobian over (q0, q1..qn) [m/rad]; vel = J dq.
        dJdq: drift dJ/dt dq [m/s^2], so d2 pos / dt2 = J ddq + dJdq.
        mass: the arm's mass [kg] (payload included).
    """

    pos: np.ndarray
    vel: np.ndarray
    J: np.ndarray
    dJdq: np.ndarray
    mass: float


@dataclass
class EEKinematics:
    """The end-effector frame relative to the vehicle frame.

    Attributes:
        pose: the frame's placement in the vehicle frame (rotation and translation [m]).
        J: 6 x (1 + n_arm) Jacobian over (q0, q1..qn): rows 0-2 give the rate of the frame's
            origin in the vehicle frame [m/s], rows 3-5 its angular velocity relative to the
            vehicle frame [rad/s], both in the vehicle frame's axes (Pinocchio's
            LOCAL_WORLD_ALIGNED with the vehicle frame as the world).
        dJdq: drift dJ/dt dq [m/s^2, rad/s^2] (the origin's classical acceleration and the
            angular acceleration at ddq = 0).
    """

    pose: pin.SE3
    J: np.ndarray
    dJdq: np.ndarray
