"""Put an arm on a two-wheeled base: :func:`mount_arm`, with base presets sized for each arm.

An arm comes from example-robot-data by name (``"z1"``, ``"kinova"``, ``"panda"``, ``"ur5"``,
...), from a URDF path, or as a ``pin.Model`` with a fixed base. :func:`mount_arm` keeps the
serial chain from the arm's base to its tip frame, locks every other joint where it is at the
arm's zero posture (the Panda's fingers, the Z1's gripper), bolts the arm's base link to the
body at the ``mount`` placement and builds the :class:`~twmm_wbc.robot.robot.Robot`.

The base is a :class:`~twmm_wbc.robot.presets.BaseParams`, sized for each shipped arm by its preset
(:mod:`twmm_wbc.robot.presets`); :func:`lean_recovery_torque` is the presets' wheel torque rule.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..control.posture import check_posture
from ..errors import RobotDescriptionError, TwmmInputError
from .assembly import PITCH_JOINT, assemble_spatial, check_arm_joint
from .presets import BaseParams, Preset, is_preset_file, load_preset, preset_names
from .robot import Robot

__all__ = ["lean_recovery_torque", "mount_arm"]

#: Wheel joints and frames of a mounted robot.
RIGHT_WHEEL, LEFT_WHEEL = "right_wheel_joint", "left_wheel_joint"
#: Continuous joints become revolute joints limited to one turn each way [rad].
CONTINUOUS_LIMIT = 2.0 * math.pi
_UNBOUNDED_TO_BOUNDED = {
    "JointModelRUBX": pin.JointModelRX,
    "JointModelRUBY": pin.JointModelRY,
    "JointModelRUBZ": pin.JointModelRZ,
}


def _arm_model(arm) -> tuple[pin.Model, str]:
    """The arm's Pinocchio model (a copy) and what to call it."""
    if isinstance(arm, pin.Model):
        return arm.copy(), arm.name or "the arm model"
    if isinstance(arm, Path) or (isinstance(arm, str) and arm.endswith(".urdf")):
        path = Path(arm)
        if not path.is_file():
            raise RobotDescriptionError(f"arm: no URDF file {str(path)!r}")
        try:
            return pin.buildModelFromUrdf(str(path)), str(path)
        except (RuntimeError, ValueError) as exc:
            raise RobotDescriptionError(f"arm: Pinocchio cannot read {path}: {exc}") from exc
    if isinstance(arm, str):
        import example_robot_data

        try:
            return example_robot_data.load(arm).model.copy(), arm
        except (ValueError, KeyError, RuntimeError, OSError) as exc:
            raise RobotDescriptionError(
                f"arm: example-robot-data cannot load {arm!r}: {exc}"
            ) from exc
    raise TwmmInputError(f"arm: expected a name, a URDF path or a pin.Model, got {type(arm)}")


def _link_name(model: pin.Model, j: int) -> str:
    """The name of the link joint ``j`` moves (its first body frame), else the joint's."""
    for f in model.frames:
        if f.parentJoint == j and f.type == pin.FrameType.BODY:
            return f.name
    return model.names[j]


def _chain_to(model: pin.Model, tip: str | None, source: str) -> tuple[list[int], str]:
    """The joints from the arm's base to the tip frame, and the tip frame's name."""
    if tip is None:
        leaves = [j for j in range(1, model.njoints) if j not in set(model.parents[1:])]
        if len(leaves) != 1:
            raise RobotDescriptionError(
                f"arm {source}: its joints branch (ends {[model.names[j] for j in leaves]}); "
                "give tip= the end-effector frame"
            )
        tip = _link_name(model, leaves[0])
    if not model.existFrame(tip):
        raise RobotDescriptionError(f"arm {source}: no frame {tip!r} for the tip")
    chain = []
    j = model.frames[model.getFrameId(tip)].parentJoint
    while j != 0:
        chain.insert(0, j)
        j = model.parents[j]
    if not chain:
        raise RobotDescriptionError(
            f"arm {source}: no chain of joints from the mount frame (the arm's base) to "
            f"{tip!r}: the tip is fixed to the base"
        )
    return chain, tip


def _check_inertia(source: str, link: str, inertia: pin.Inertia) -> None:
    if not (inertia.mass > 0.0 and math.isfinite(inertia.mass)):
        raise RobotDescriptionError(
            f"arm {source}: link {link!r} has mass {inertia.mass} kg; every moving link needs "
            "a mass > 0"
        )
    eig = np.linalg.eigvalsh(inertia.inertia)
    if not (np.all(np.isfinite(eig)) and eig[0] > 0.0):
        raise RobotDescriptionError(
            f"arm {source}: link {link!r} has an inertia that is not positive definite "
            f"(eigenvalues {eig.tolist()} kg m^2)"
        )


def _base_model(base: BaseParams) -> pin.Model:
    """The body model: pitch joint, the box body, the two wheels (continuous about +y)."""
    m = pin.Model()
    pitch = m.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), PITCH_JOINT)
    m.addJointFrame(pitch)
    sx, sy, sz = base.body_size
    box = pin.Inertia.FromBox(base.body_mass, sx, sy, sz)
    m.appendBodyToJoint(pitch, box, pin.SE3(np.eye(3), np.array([0, 0, base.body_com_height])))
    m.addBodyFrame("body", pitch, pin.SE3.Identity(), -1)
    mw, R, w = base.wheel_mass, base.wheel_radius, base.wheel_width
    i_axle = 0.5 * mw * R * R
    i_tr = mw * (3 * R * R + w * w) / 12.0
    wheel = pin.Inertia(mw, np.zeros(3), np.diag([i_tr, i_axle, i_tr]))
    for name, y in ((RIGHT_WHEEL, -0.5 * base.tread), (LEFT_WHEEL, 0.5 * base.tread)):
        j = m.addJoint(pitch, pin.JointModelRUBY(), pin.SE3(np.eye(3), np.array([0, y, 0])),
                       name, np.array([base.wheel_effort]), np.array([base.wheel_velocity]),
                       np.array([-1.01, -1.01]), np.array([1.01, 1.01]))  # fmt: skip
        m.addJointFrame(j)
        m.appendBodyToJoint(j, wheel, pin.SE3.Identity())
        m.addBodyFrame(name.replace("_joint", ""), j, pin.SE3.Identity(), -1)
    return m


def mount_arm(
    arm,
    base: BaseParams | None = None,
    mount: pin.SE3 | None = None,
    tip: str | None = None,
    lock: list[str] | tuple[str, ...] = (),
    continuous_as_revolute: bool | None = None,
) -> Robot:
    """Mount an arm on a two-wheeled base.

    Args:
        arm: an example-robot-data name, a URDF path, or a fixed-base ``pin.Model``. A shipped
            preset's name (:func:`preset_names`) or a preset file's path (``*.toml``,
            :func:`load_preset`) fills every argument left None from it.
        base: the base (default: the preset's, else :class:`BaseParams()`).
        mount: the arm base's placement in the body frame (origin on the axle; default: the
            preset's, else 0.5 m above the axle).
        tip: the end-effector frame (default: the preset's, else the end of the only chain);
            the robot gets a frame ``ee`` there.
        lock: joints to lock at zero besides those off the chain to the tip.
        continuous_as_revolute: accept continuous joints as revolute joints limited to
            +-2 pi (default: the preset's, else False: a continuous joint is refused).

    Raises:
        RobotDescriptionError: no chain from the mount frame to the tip; a prismatic or
            continuous joint on it; a moving link with no mass or an inertia that is not
            positive definite (each naming the joint or link).
    """
    named = isinstance(arm, str) and arm in preset_names()
    preset = load_preset(arm) if named or is_preset_file(arm) else None
    if preset is not None:
        base = preset.base if base is None else base
        mount = preset.mount if mount is None else mount
        tip = preset.tip if tip is None else tip
        lock = tuple(lock) or tuple(preset.lock)
        if continuous_as_revolute is None:
            continuous_as_revolute = preset.continuous_as_revolute
        model, source = _arm_model(preset.source)
    else:
        model, source = _arm_model(arm)
    base = BaseParams() if base is None else base
    mount = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5])) if mount is None else mount
    chain, tip = _chain_to(model, tip, source)
    names = [model.names[j] for j in chain]
    for name in lock:
        if not model.existJointName(name):
            raise RobotDescriptionError(f"arm {source}: no joint {name!r} to lock")
    locked = [j for j in range(1, model.njoints)
              if model.names[j] not in names or model.names[j] in lock]  # fmt: skip
    if locked:
        model = pin.buildReducedModel(model, locked, pin.neutral(model))
        chain = [model.getJointId(n) for n in names if n not in lock]
    body = _base_model(base)
    pitch = body.getJointId(PITCH_JOINT)
    # the arm's base link (Pinocchio's universe of the arm) is bolted to the body
    body.inertias[pitch] = body.inertias[pitch] + mount.act(model.inertias[0])
    ids = {0: pitch}
    for j in chain:
        jm = model.joints[j]
        kind = jm.shortname()
        iq = slice(jm.idx_q, jm.idx_q + jm.nq)
        lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
        if kind in _UNBOUNDED_TO_BOUNDED and continuous_as_revolute:
            jm = _UNBOUNDED_TO_BOUNDED[kind]()
            lo, hi = np.array([-CONTINUOUS_LIMIT]), np.array([CONTINUOUS_LIMIT])
        else:
            check_arm_joint(model.names[j], kind)
        _check_inertia(source, _link_name(model, j), model.inertias[j])
        parent = model.parents[j]
        if parent != 0 and parent not in ids:
            raise RobotDescriptionError(f"arm {source}: joint {model.names[j]!r} is off the chain")
        placement = model.jointPlacements[j]
        if parent == 0:
            placement = mount * placement
        iv = model.joints[j].idx_v
        ids[j] = body.addJoint(ids[parent], jm, placement, model.names[j],
                               model.effortLimit[iv:iv + 1], model.velocityLimit[iv:iv + 1],
                               lo, hi)  # fmt: skip
        body.addJointFrame(ids[j])
        body.appendBodyToJoint(ids[j], model.inertias[j], pin.SE3.Identity())
    for f in model.frames:
        if f.type == pin.FrameType.JOINT or f.parentJoint not in ids or body.existFrame(f.name):
            continue
        place = mount * f.placement if f.parentJoint == 0 else f.placement
        body.addBodyFrame(f.name, ids[f.parentJoint], place, -1)
    tip_frame = model.frames[model.getFrameId(tip)]
    if tip != "ee":
        place = mount * tip_frame.placement if tip_frame.parentJoint == 0 else tip_frame.placement
        body.addBodyFrame("ee", ids[tip_frame.parentJoint], place, -1)
    spatial, joints = assemble_spatial(body, base.wheel_radius, (RIGHT_WHEEL, LEFT_WHEEL))
    name = preset.name if preset is not None else source
    arm_source = preset.source if preset is not None else (arm if isinstance(arm, str) else None)
    robot = Robot(spatial, joints, base.wheel_radius, base.tread, name=name,
                         arm_source=arm_source)  # fmt: skip
    if preset is not None and preset.ready_deg is not None:
        robot.ready = _ready(preset, robot)
    return robot


def _ready(preset: Preset, robot: Robot) -> np.ndarray:
    """The preset's ready posture [rad], checked: one angle per arm joint, within the limits.

    Raises:
        RobotDescriptionError: naming the preset and ``arm.ready_deg``.
    """
    where = f"preset {preset.name}: arm.ready_deg"
    if len(preset.ready_deg) != robot.n_arm:
        raise RobotDescriptionError(f"{where}: {robot.n_arm} angles, one per joint of the arm "
                                    f"({', '.join(robot.arm_joint_names)}), got "
                                    f"{len(preset.ready_deg)}")  # fmt: skip
    try:
        check_posture(robot, preset.ready_posture, key=where, cog_task=False)
    except TwmmInputError as exc:
        raise RobotDescriptionError(str(exc)) from None
    return preset.ready_posture


def lean_recovery_torque(robot: Robot, lean_deg: float = 30.0) -> float:
    """Per-wheel motor torque [N m] that holds the robot leaning ``lean_deg`` forward with the
    arm at its zero posture: the gravity torque about the axle of everything the pitch carries
    (body and arm; the wheels' CoMs are on the axle), (m_body + m_arm) g l_c sin(lean), with
    l_c the distance of their CoM from the axle at q0 = 0, shared by the two wheels.

    The presets' ``wheel_effort`` is this times 1.5, rounded up to the next N m.
    """
    c = np.zeros(robot.nc)
    com = robot.total_com_vehicle(c)  # the wheels' CoMs are at the axle: rescale
    m_up = robot.total_mass - robot.wheel_mass
    lc = float(np.hypot(com[0], com[2])) * robot.total_mass / m_up
    return 0.5 * m_up * robot.gravity * lc * math.sin(math.radians(lean_deg))
