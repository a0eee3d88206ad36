"""Base presets: the two-wheeled base an arm is mounted on, sized for each arm, and their files.

The base is a :class:`BaseParams`: a box body whose origin is on the wheel axle and two uniform
disk wheels. A :class:`Preset` is an arm on its base; the shipped ones
(``twmm_wbc/robot/data/presets/<name>.toml``, :func:`preset_names`) size the base for each arm by
these rules:

- body mass 1.5 x the arm's mass (rounded to 0.5 kg), a box 0.3 x 0.4 x 0.5 m (x, y, z)
  centred ``body_com_height`` above the axle; the arm mounted on its top face;
- each wheel 1/10 of the arm's mass (at least 1 kg), radius 0.2 m (0.25 m for arms over
  10 kg); tread 0.6 m (0.7 m over 10 kg);
- wheel torque limit, per wheel: :func:`~twmm_wbc.robot.mount.lean_recovery_torque`, the torque that
  holds the robot leaning 30 deg with the arm at its zero posture (the gravity torque of
  everything above the axle, shared by the two wheels), times 1.5 and rounded up to the next
  N m.

:func:`load_preset` reads a shipped preset by name or a user's preset file of the same form,
each key checked and a bad one named with its file; :func:`~twmm_wbc.robot.mount.mount_arm` builds
the robot from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import TwmmInputError
from ..tomlcompat import tomllib
from ..validation import as_vector, positive

__all__ = [
    "PRESET_KEYS",
    "BaseParams",
    "Preset",
    "is_preset_file",
    "load_preset",
    "preset_names",
]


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
    """An arm-on-base combination: a shipped one (``twmm_wbc/robot/data/presets/<name>.toml``) or a
    user's preset file of the same form.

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
    """The shipped presets' folder, ``twmm_wbc/robot/data/presets`` (package data)."""
    return Path(__file__).resolve().parent / "data" / "presets"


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
