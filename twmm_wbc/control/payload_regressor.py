"""The payload estimator's regressor: the arm's gravity torques per unit of a point payload's
mass and first moment at the ``ee`` frame, Phi(q) = (g J_z, g (J_omega x u)_z) (the model of
:mod:`twmm_wbc.control.estimation`), and the last link's axis it is taken along."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..compiled.jit import kernel
from ..errors import RobotDescriptionError

__all__ = ["ee_frame", "frame_axis", "payload_axis", "payload_regressor", "spatial_link_axis"]


def payload_regressor(model: pin.Model, data: pin.Data, q: np.ndarray, ee: int,
                      axis: np.ndarray, idx_arm: np.ndarray, gravity: float,
                      out: np.ndarray) -> np.ndarray:  # fmt: skip
    """Phi(q): the arm's gravity torques [N m] per unit of (m, m d) of a point payload at the
    frame ``ee`` moved by d along ``axis`` (a unit vector in the ee frame).

    Args:
        model, data: a Pinocchio model and data (the data's kinematics are overwritten).
        q: Pinocchio configuration; ee: frame id; idx_arm: the arm's velocity indices.
        gravity: g [m/s^2]; out: the n_arm x 2 result.
    """
    J = pin.computeFrameJacobian(model, data, q, ee, pin.LOCAL_WORLD_ALIGNED)
    _regressor(J, data.oMf[ee].rotation, axis, idx_arm, gravity, out)
    return out


def payload_axis(robot) -> np.ndarray:
    """The last link's direction in the ``ee`` frame (unit vector): the axis along which a
    payload's offset is estimated.

    Raises:
        RobotDescriptionError: the robot has no ``ee`` frame, or it sits on its joint.
    """
    return frame_axis(ee_frame(robot.model, robot))


def ee_frame(model: pin.Model, robot) -> pin.Frame:
    """The ``ee`` frame of ``robot`` in ``model`` (the robot's, or a copy's).

    Raises:
        RobotDescriptionError: the robot has no ``ee`` frame.
    """
    if robot.ee_frame is None:
        raise RobotDescriptionError("estimator: the robot has no 'ee' frame to carry a load")
    return model.frames[robot.ee_frame]


def frame_axis(frame: pin.Frame) -> np.ndarray:
    """The direction from a frame's joint to the frame, in the frame (unit vector).

    Raises:
        RobotDescriptionError: the frame sits on its joint.
    """
    t = np.asarray(frame.placement.translation, dtype=float)
    if np.linalg.norm(t) < 1e-9:
        raise RobotDescriptionError("estimator: the 'ee' frame sits on its joint; no link axis")
    return frame.placement.rotation.T @ (t / np.linalg.norm(t))


def spatial_link_axis(model: pin.Model, frame: pin.Frame) -> np.ndarray:
    """The last link's direction in the ee ``frame``: from its joint to the frame, or, for a
    frame on its joint (the Z1's ``ee`` is joint 6's frame), from the joint before.

    Raises:
        RobotDescriptionError: both are zero (no link to point along).
    """
    if np.linalg.norm(frame.placement.translation) >= 1e-9:
        return frame_axis(frame)
    joint = model.jointPlacements[frame.parentJoint]
    t = joint.rotation.T @ np.asarray(joint.translation, dtype=float)  # in the joint's frame
    if np.linalg.norm(t) < 1e-9:
        raise RobotDescriptionError(
            "estimator: the 'ee' frame and its joint sit on the joint before; no link axis"
        )
    return frame.placement.rotation.T @ (t / np.linalg.norm(t))


@kernel
def _regressor(J, R, axis, idx, gravity, out):  # pragma: no cover - compiled
    """Phi from the ee frame's world-aligned Jacobian J (6 x nv) and rotation R: per arm
    joint, g J_z and g (J_omega x u)_z with u = R axis (see :func:`payload_regressor`)."""
    ux = R[0, 0] * axis[0] + R[0, 1] * axis[1] + R[0, 2] * axis[2]
    uy = R[1, 0] * axis[0] + R[1, 1] * axis[1] + R[1, 2] * axis[2]
    for i in range(idx.shape[0]):
        k = idx[i]
        out[i, 0] = gravity * J[2, k]
        out[i, 1] = gravity * (J[3, k] * uy - J[4, k] * ux)
