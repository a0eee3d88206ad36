# Long file: the base presets (schema, checks) and mount_arm, which they size: one recipe.
"""Put an arm on a two-wheeled base: :func:`mount_arm`, with base presets sized for each arm.

An arm comes from example-robot-data by name (``"z1"``, ``"kinova"``, ``"panda"``, ``"ur5"``,
...), from a URDF path, or as a ``pin.Model`` with a fixed base. :func:`mount_arm` keeps the
serial chain from the arm's base to its tip frame, locks every other joint where it is at the
arm's zero posture (the Panda's fingers, the Z1's gripper), bolts the arm's base link to the
body at the ``mount`` placement and builds the :class:`~twmm_wbc.spatial_model.Robot`.

The base is a :class:`BaseParams`: a box body whose origin is on the wheel axle and two uniform
disk wheels. Presets (``robot/presets/<name>.toml``, :func:`load_preset`) size one for each
shipped arm by these rules:

- body mass 1.5 x the arm's mass (rounded to 0.5 kg), a box 0.3 x 0.4 x 0.5 m (x, y, z)
  centred ``body_com_height`` above the axle; the arm mounted on its top face;
- each wheel 1/10 of the arm's mass (at least 1 kg), radius 0.2 m (0.25 m for arms over
  10 kg); tread 0.6 m (0.7 m over 10 kg);
- wheel torque limit, per wheel: :func:`lean_recovery_torque`, the torque that holds the robot
  leaning 30 deg with the arm at its zero posture (the gravity torque of everything above the
  axle, shared by the two wheels), times 1.5 and rounded up to the next N m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import RobotDescriptionError, TwmmInputError
from .posture import check_posture
from .spatial_assembly import PITCH_JOINT, assemble_spatial, check_arm_joint
from .spatial_model import Robot
from .tomlcompat import tomllib
from .validation import as_vector, positive

__all__ = [
    "PRESET_KEYS",
    "BaseParams",
    "Preset",
    "is_preset_file",
    "lean_recovery_torque",
    "load_preset",
    "mount_arm",
    "preset_names",
]

#: Wheel joints and frames of a mounted robot.
RIGHT_WHEEL, LEFT_WHEEL = "right_wheel_joint", "left_wheel_joint"
#: Continuous joints become revolute joints limited to one turn each way [rad].
CONTINUOUS_LIMIT = 2.0 * math.pi
_UNBOUNDED_TO_BOUNDED = {
    "JointModelRUBX": pin.JointModelRX,
    "JointModelRUBY": pin.JointModelRY,
    "JointModelRUBZ": pin.JointModelRZ,
}


@dataclass
class BaseParams:
    """The two-wheeled base an arm is mounted on.

    Attributes:
        body_mass: [kg]. body_size: (x, y, z) of the body's box [m].
        body_com_height: height of the box's centre above the axle [m].
        wheel_mass: each wheel's mass [kg] (a uniform disk of width ``wheel_width``).
        wheel_radius: R [m]. tread: W, distance between the wheels [m].
        wheel_width: [m]. wheel_effort: each wheel motor's torque limit [N m].
        wheel_velocity: each wheel's rate limit [rad/s].
    """

    body_mass: float = 7.2
    body_size: tuple[float, float, float] = (0.3, 0.4, 0.5)
    body_com_height: float = 0.25
    wheel_mass: float = 1.0
    wheel_radius: float = 0.2
    tread: float = 0.6
    wheel_width: float = 0.04
    wheel_effort: float = 10.0
    wheel_velocity: float = 100.0

    def __post_init__(self) -> None:
        for name in ("body_mass", "wheel_mass", "wheel_radius", "tread", "wheel_width",
                     "wheel_effort", "wheel_velocity"):  # fmt: skip
            setattr(self, name, positive(f"base.{name}", getattr(self, name)))
        size = as_vector("base.body_size", self.body_size, 3)
        if np.any(size <= 0.0):
            raise TwmmInputError(f"base.body_size: must be > 0, got {size.tolist()}")
        self.body_size = tuple(float(s) for s in size)
        self.body_com_height = float(as_vector("base.body_com_height", [self.body_com_height])[0])


@dataclass
class Preset:
    """An arm-on-base combination: a shipped one (``robot/presets/<name>.toml``) or a user's
    preset file of the same form.

    Attributes:
        name: the preset's name (a file's stem). source: example-robot-data's name of the arm,
            or the path of its URDF (a relative path in a file is taken from the file's folder).
        tip: the end-effector frame. lock: joints locked at zero besides those off the chain.
        continuous_as_revolute: turn continuous joints into revolute ones (:func:`mount_arm`).
        base: the base. mount: the arm base's placement in the body frame.
        path: the file it was read from.
        ready_deg: the arm's ready posture (``arm.ready_deg``) [deg], one angle per joint of
            the chain (None: none).
    """

    name: str
    source: str
    tip: str
    lock: list[str] = field(default_factory=list)
    continuous_as_revolute: bool = False
    base: BaseParams = field(default_factory=BaseParams)
    mount: pin.SE3 = field(default_factory=pin.SE3.Identity)
    path: Path | None = None
    ready_deg: tuple[float, ...] | None = None

    @property
    def ready_posture(self) -> np.ndarray | None:
        """The ready posture [rad] (None: none)."""
        return None if self.ready_deg is None else np.radians(self.ready_deg)


def _presets_dir() -> Path:
    """The shipped presets' folder (package data, or the checkout's ``robot/presets``)."""
    try:
        ref = resources.files("twmm_wbc.robot") / "presets"
        if ref.is_dir():
            return Path(str(ref))
    except (ModuleNotFoundError, FileNotFoundError, TypeError):
        pass
    return Path(__file__).resolve().parent.parent / "robot" / "presets"


def preset_names() -> list[str]:
    """The shipped presets' names."""
    return sorted(p.stem for p in _presets_dir().glob("*.toml"))


#: The keys of a preset file, by table (``[base]`` takes the fields of :class:`BaseParams`).
PRESET_KEYS = {
    "arm": ("source", "tip", "lock", "continuous_as_revolute", "ready_deg"),
    "mount": ("xyz", "rpy"),
    "base": tuple(f.name for f in fields(BaseParams)),
}
_REQUIRED = {"arm": ("source", "tip")}


def is_preset_file(arm) -> bool:
    """Whether ``arm`` names a preset file (a path ending in ``.toml``) rather than a name."""
    return isinstance(arm, (str, Path)) and str(arm).lower().endswith(".toml")


def load_preset(name: str | Path) -> Preset:
    """The shipped preset ``name`` (:func:`preset_names`), or the preset file at that path (a
    ``.toml`` of the shipped presets' form: ``[arm]`` source and tip, optional lock,
    continuous_as_revolute and ready_deg (the ready posture [deg]); optional ``[mount]`` xyz
    [m] and rpy [rad]; optional ``[base]`` with the fields of :class:`BaseParams`).

    Raises:
        TwmmInputError: no such preset (the message lists them), a file that cannot be read or
            is not TOML, an unknown or missing key, a value of the wrong kind (each naming
            the file and the key).
    """
    if is_preset_file(name):
        path = Path(name)
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise TwmmInputError(f"preset: cannot read {str(path)!r} ({exc})") from None
        where = str(path)
    else:
        names = preset_names()
        if name not in names:
            raise TwmmInputError(
                f"preset: {name!r} is not one of {', '.join(map(repr, names))} "
                "(or give the path of a preset file, *.toml)"
            )
        path = _presets_dir() / f"{name}.toml"
        text, where = path.read_text(), str(name)
    try:
        data = tomllib.loads(text)
    except ValueError as exc:
        raise TwmmInputError(f"preset {where}: not valid TOML ({exc})") from None
    _check_preset_keys(where, data)
    arm, mount = data["arm"], data.get("mount", {})
    source = _text(where, "arm.source", arm["source"])
    if source.lower().endswith(".urdf") and not Path(source).is_absolute():
        source = str(path.parent / source)  # a URDF next to the preset file
    lock = arm.get("lock", [])
    if not isinstance(lock, list) or not all(isinstance(j, str) for j in lock):
        raise TwmmInputError(f"preset {where}: arm.lock must be a list of joint names")
    as_revolute = arm.get("continuous_as_revolute", False)
    if not isinstance(as_revolute, bool):
        raise TwmmInputError(f"preset {where}: arm.continuous_as_revolute must be true or false")
    ready = None
    if "ready_deg" in arm:
        ready = tuple(float(v) for v in as_vector(f"{where}: arm.ready_deg", arm["ready_deg"]))
    xyz = as_vector(f"{where}: mount.xyz", mount.get("xyz", [0.0, 0.0, 0.0]), 3)

    rpy = as_vector(f"{where}: mount.rpy", mount.get("rpy", [0.0, 0.0, 0.0]), 3)
    try:
        base = BaseParams(
            **{k: (tuple(v) if isinstance(v, list) else v) for k, v in data["base"].items()}
        ) if "base" in data else BaseParams()  # fmt: skip
    except TwmmInputError as exc:
        raise TwmmInputError(f"preset {where}: {exc}") from None
    return Preset(
        name=path.stem,
        source=source,
        tip=_text(where, "arm.tip", arm["tip"]),
        lock=list(lock),
        continuous_as_revolute=as_revolute,
        base=base,
        mount=pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz),
        path=path,
        ready_deg=ready,
    )


def _check_preset_keys(where: str, data: dict) -> None:
    """Refuse an unknown table or key, a table that is not one, a missing required key."""
    for table, value in data.items():
        if table not in PRESET_KEYS:
            raise TwmmInputError(
                f"preset {where}: unknown table [{table}] (allowed: "
                f"{', '.join(f'[{t}]' for t in PRESET_KEYS)})"
            )
        if not isinstance(value, dict):
            raise TwmmInputError(f"preset {where}: {table} must be a table ([{table}])")
        unknown = [k for k in value if k not in PRESET_KEYS[table]]
        if unknown:
            raise TwmmInputError(
                f"preset {where}: unknown key {table}.{unknown[0]} (allowed in [{table}]: "
                f"{', '.join(PRESET_KEYS[table])})"
            )
    for table, keys in _REQUIRED.items():
        for key in keys:
            if key not in data.get(table, {}):
                raise TwmmInputError(f"preset {where}: {table}.{key} is missing")


def _text(where: str, key: str, value) -> str:
    if not isinstance(value, str) or not value.strip():
        raise TwmmInputError(f"preset {where}: {key} must be a non-empty string, got {value!r}")
    return value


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
