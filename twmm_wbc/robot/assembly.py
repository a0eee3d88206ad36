"""The Pinocchio model of the robot in 3D: a planar root, the passive pitch, two wheels, an arm.

The root is Pinocchio's planar joint (``pin.JointModelPlanar``) placed at the axle height R:
its configuration is (x, y, cos psi, sin psi) and its velocity (vx, vy, wz) is expressed in the
joint's own frame, the **vehicle frame** (axle midpoint, x along the heading, z up). So the
forward speed is v = vx and the no-skid constraint is simply vy = 0 (docs/conventions.md §9).
On the root, a revolute joint ``pitch`` about +y carries the body; the two wheel joints are the
body's children (their angle is relative to the body, phi = theta - q0, and each wheel's motor
acts on that joint); the arm is one serial chain of revolute joints on the body.

:func:`assemble_spatial` puts a *body model* (rooted at ``pitch``, built from the paper's URDF
by :func:`body_model_from_urdf` or by :mod:`twmm_wbc.robot.mount`) on the planar root;
:func:`free_flyer_twin` builds the same robot on a free-flyer root, whose root rows of inverse
dynamics are the wrench the ground has to supply (the contact forces, :mod:`twmm_wbc.sim`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import RobotDescriptionError
from .description import WHEEL_JOINTS

#: The planar root joint (x, y, heading psi), placed at the axle height.
ROOT_JOINT = "base_planar"
#: The body frame on the root that the body hangs from: the vehicle frame.
VEHICLE_FRAME = "vehicle"
#: The revolute joint about +y (the passive pitch q0) that carries the body.
PITCH_JOINT = "pitch"

#: Pinocchio's revolute joints about +y: plain and continuous (the wheels may be either).
_REVOLUTE_Y = ("JointModelRY", "JointModelRUBY")
#: Pinocchio's bounded revolute joints of any axis (the arm's joints).
_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
#: Pinocchio's continuous (unbounded) revolute joints.
_CONTINUOUS = ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ",
               "JointModelRevoluteUnboundedUnaligned")  # fmt: skip


@dataclass
class SpatialJoints:
    """Joint ids of the assembled 3D model.

    Attributes:
        root: the planar root. pitch: the pitch joint (it carries the body).
        wheels: (right, left) wheel joints. arm: the arm's joints from the body outwards.
    """

    root: int
    pitch: int
    wheels: tuple[int, int]
    arm: list[int]


def body_model_from_urdf(urdf_text: str, source: str) -> pin.Model:
    """The body model of a URDF in the repository's convention (root link ``body`` on the
    axle, wheel joints ``right_wheel_joint`` / ``left_wheel_joint``), rooted at ``pitch``.

    Raises:
        RobotDescriptionError: Pinocchio cannot read it.
    """
    try:
        return pin.buildModelFromXML(urdf_text, pin.JointModelRY(), PITCH_JOINT)
    except (RuntimeError, ValueError) as exc:
        raise RobotDescriptionError(f"urdf: Pinocchio cannot build {source}: {exc}") from exc


def _root_model(R: float, root: pin.JointModel) -> tuple[pin.Model, int]:
    """A model holding only the root joint at height R and the vehicle frame on it."""
    base = pin.Model()
    j = base.addJoint(0, root, pin.SE3(np.eye(3), np.array([0.0, 0.0, R])), ROOT_JOINT)
    base.addJointFrame(j)
    frame = base.addBodyFrame(VEHICLE_FRAME, j, pin.SE3.Identity(), -1)
    return base, frame


def assemble_spatial(
    body: pin.Model,
    R: float,
    wheel_names: tuple[str, str] = (WHEEL_JOINTS[1], WHEEL_JOINTS[0]),
) -> tuple[pin.Model, SpatialJoints]:
    """Put a body model on the planar root at the axle height ``R`` [m].

    Args:
        body: a model whose first joint is ``pitch`` (revolute +y), carrying the body, the two
            wheel joints and one serial arm.
        R: wheel radius [m]: the height of the vehicle frame above the ground.
        wheel_names: the (right, left) wheel joints' names.

    Raises:
        RobotDescriptionError: a rule of :func:`find_spatial_arm` is broken.
    """
    base, frame = _root_model(R, pin.JointModelPlanar())
    model = pin.appendModel(base, body, frame, pin.SE3.Identity())
    return model, joints_of(model, wheel_names)


def joints_of(model: pin.Model, wheel_names: tuple[str, str]) -> SpatialJoints:
    """The joint ids of an assembled model (planar or free-flyer root), checking its rules."""
    for name in (*wheel_names, PITCH_JOINT):
        if not model.existJointName(name):
            raise RobotDescriptionError(f"model: no joint {name!r}")
    pitch = model.getJointId(PITCH_JOINT)
    wheels = (model.getJointId(wheel_names[0]), model.getJointId(wheel_names[1]))
    arm = find_spatial_arm(model, pitch, list(wheels))
    return SpatialJoints(model.getJointId(ROOT_JOINT), pitch, wheels, arm)


def find_spatial_arm(model: pin.Model, body: int, wheels: list[int]) -> list[int]:
    """The arm's joint ids from the body outwards, checking the 3D robot's rules.

    Rules: the body carries exactly one joint besides the wheels, and from it one serial chain;
    the wheels turn about +y (the axle) with nothing beyond them; every arm joint is a bounded
    revolute joint (any axis) — no prismatic or continuous joint.

    Raises:
        RobotDescriptionError: naming the joint that breaks a rule.
    """
    m = model
    if m.joints[body].shortname() != "JointModelRY":
        raise RobotDescriptionError(f"model: joint {m.names[body]!r} must be revolute about +y")
    for j in wheels:
        if m.parents[j] != body:
            raise RobotDescriptionError(
                f"model: wheel joint {m.names[j]!r} must hang from the body"
            )
        if m.joints[j].shortname() not in _REVOLUTE_Y:
            raise RobotDescriptionError(
                f"model: wheel joint {m.names[j]!r} must turn about the axle (+y), Pinocchio "
                f"parsed it as {m.joints[j].shortname()}"
            )
        kids = [k for k in range(1, m.njoints) if m.parents[k] == j]
        if kids:
            raise RobotDescriptionError(
                f"model: wheel joint {m.names[j]!r} carries joints {[m.names[k] for k in kids]}"
            )
    chain = serial_chain(m, body, wheels, "model")
    for j in chain:
        check_arm_joint(m.names[j], m.joints[j].shortname())
    return chain


def check_arm_joint(name: str, kind: str) -> None:
    """Raise unless Pinocchio's joint type ``kind`` is a bounded revolute joint.

    Raises:
        RobotDescriptionError: naming joint ``name`` and what it is.
    """
    if kind in _REVOLUTE:
        return
    if kind in _CONTINUOUS:
        what = "continuous (unbounded revolute)"
    elif "Prismatic" in kind or kind in ("JointModelPX", "JointModelPY", "JointModelPZ"):
        what = "prismatic"
    else:
        what = kind
    raise RobotDescriptionError(
        f"arm: joint {name!r} is {what}; the arm's joints must be bounded revolute joints "
        "(any axis)"
    )


def free_flyer_twin(model: pin.Model, R: float) -> pin.Model:
    """The same robot on a free-flyer root at height ``R`` instead of the planar root.

    Joint ids 2.. and their velocity indices 6.. (the planar root's 3 plus 3) match the planar
    model's, so inertias and external forces can be copied across (:func:`copy_inertias`).
    """
    base, frame = _root_model(R, pin.JointModelFreeFlyer())
    body = pin.Model()
    # rebuild the body model: every joint of the planar model below its root
    ids = {1: 0}
    for j in range(2, model.njoints):
        jm = model.joints[j]
        ids[j] = body.addJoint(
            ids[model.parents[j]], jm, model.jointPlacements[j], model.names[j],
            model.effortLimit[jm.idx_v : jm.idx_v + jm.nv],
            model.velocityLimit[jm.idx_v : jm.idx_v + jm.nv],
            model.lowerPositionLimit[jm.idx_q : jm.idx_q + jm.nq],
            model.upperPositionLimit[jm.idx_q : jm.idx_q + jm.nq],
        )  # fmt: skip
        body.appendBodyToJoint(ids[j], model.inertias[j], pin.SE3.Identity())
    twin = pin.appendModel(base, body, frame, pin.SE3.Identity())
    copy_inertias(model, twin)
    return twin


def copy_inertias(src: pin.Model, dst: pin.Model) -> None:
    """Copy the inertias of joints 2.. (the body and beyond) from ``src`` to ``dst``."""
    for j in range(2, src.njoints):
        dst.inertias[j] = src.inertias[j].copy()


def serial_chain(m: pin.Model, body: int, wheels: list[int], source: str) -> list[int]:
    """The joints of the one serial chain the body carries besides the wheels, from the body
    outwards.

    Args:
        m: the model; body: the joint carrying the body; wheels: the wheel joints;
        source: what the messages name as the origin (``"urdf"``, ``"model"``).

    Raises:
        RobotDescriptionError: the body carries no or several joints besides the wheels, or a
            joint of the chain has several children.
    """
    first = [j for j in range(1, m.njoints) if m.parents[j] == body and j not in wheels]
    if len(first) != 1:
        raise RobotDescriptionError(
            f"{source}: the body must carry exactly one arm joint besides the wheels, found "
            f"{[m.names[j] for j in first]}"
        )
    chain = first
    while True:
        kids = [j for j in range(1, m.njoints) if m.parents[j] == chain[-1]]
        if not kids:
            return chain
        if len(kids) > 1:
            raise RobotDescriptionError(
                f"{source}: the arm must be a serial chain; joint {m.names[chain[-1]]!r} has "
                f"children {[m.names[j] for j in kids]}"
            )
        chain.append(kids[0])


def joint_axis(model: pin.Model, joint: int) -> np.ndarray:
    """A revolute joint's axis in its own frame (unit vector), from its motion subspace.

    Raises:
        RobotDescriptionError: the joint is not a single revolute one.
    """
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    J = pin.getJointJacobian(model, data, joint, pin.LOCAL)
    col = J[:, model.joints[joint].idx_v]
    if model.joints[joint].nv != 1 or np.linalg.norm(col[:3]) > 1e-9:
        raise RobotDescriptionError(f"joint {model.names[joint]!r} is not a single revolute joint")
    return col[3:] / np.linalg.norm(col[3:])
