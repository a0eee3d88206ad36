"""The 3D robots by name: the paper's robot (``paper``) and the shipped arm presets.

One registry for ``twmm model --robot NAME`` and a 3D scenario's ``robot = NAME``: the names
are ``paper`` (``twmm_wbc/robot/data/twmm.urdf`` as a :class:`~twmm_wbc.robot.robot.Robot`) and
every preset of :func:`twmm_wbc.robot.presets.preset_names` (an example-robot-data arm on its sized
base, :func:`twmm_wbc.robot.mount.mount_arm`); a user's preset file (``*.toml``) by its path.
"""

from __future__ import annotations

import functools
from pathlib import Path

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.loading import PAPER, load_robot, robot_specs
from twmm_wbc.robot.presets import is_preset_file

__all__ = [
    "MASS_KEYS",
    "PAPER",
    "check_robot_name",
    "load_robot3d",
    "nominal_masses",
    "robot_names",
    "with_masses",
]
from twmm_wbc.robot.robot import Robot


def robot_names() -> list[str]:
    """Every 3D robot's name: ``paper`` first, then the presets (sorted;
    :func:`twmm_wbc.robot.loading.robot_specs`)."""
    return robot_specs()


def check_robot_name(name, where: str, base: Path | None = None) -> str:
    """The key of the 3D robot ``name``: a name of :func:`robot_names`, or the absolute path of
    a preset file (``*.toml``, :func:`twmm_wbc.robot.presets.load_preset`; a relative path is taken
    from ``base``, else the working directory).

    Args:
        name: the value given; where: the option or key path it came from; base: the folder a
            relative preset path starts from (a scenario file's folder).

    Raises:
        TwmmInputError: not a string, not one of :func:`robot_names` nor a preset file (the
            message lists the names), a preset file that does not exist.
    """
    if isinstance(name, str) and is_preset_file(name):
        path = Path(name).expanduser()
        if not path.is_absolute() and base is not None:
            path = base / path
        if not path.is_file():
            raise TwmmInputError(f"{where}: the preset file {name!r} does not exist ({path})")
        return str(path.resolve())
    names = robot_names()
    if not isinstance(name, str) or name not in names:
        shown = repr(name) if isinstance(name, str) else f"{name!r} (not a name)"
        raise TwmmInputError(
            f"{where}: {shown} is not one of {', '.join(names)} (or a preset file, *.toml)"
        )
    return name


@functools.lru_cache(maxsize=8)
def _load(name: str) -> Robot:
    return load_robot(name)


def load_robot3d(name: str, where: str = "robot") -> Robot:
    """A fresh copy of the 3D robot ``name`` (the models are built once per process).

    Args:
        name: one of :func:`robot_names`, or a preset file's path; where: what to call it in
            an error.

    Raises:
        TwmmInputError: an unknown name (the message lists the allowed ones), a preset file
            that does not exist or is not valid (naming the key).
    """
    return _load(check_robot_name(name, where)).copy()


#: the [model_errors] / [plant] keys a 3D robot's model can change: its masses [kg] (the
#: body's, both wheels' together, one per arm link) and its links' centres of mass (a factor
#: per link on the CoM's position in the link's joint frame [-], 1 as described); its
#: geometry is its description's
MASS_KEYS = ("body_mass", "wheel_mass", "link_masses", "link_com_scales")


def nominal_masses(robot: Robot) -> dict:
    """The robot's value of every key of :data:`MASS_KEYS` [kg] (``link_masses``: a tuple,
    one per arm link)."""
    m = robot.model
    return {"body_mass": robot.body_mass, "wheel_mass": robot.wheel_mass,
            "link_masses": tuple(float(m.inertias[j].mass) for j in robot.arm_ids),
            "link_com_scales": (1.0,) * robot.n_arm}  # fmt: skip


def with_masses(robot: Robot, masses: dict) -> Robot:
    """A copy of ``robot`` with the masses of :data:`MASS_KEYS` changed (each link's inertia
    scaled with its mass about the same centre of mass; ``wheel_mass`` shared between the
    wheels as they share it now) and its links' centres of mass moved (``link_com_scales``:
    each CoM's position in its joint frame times the factor, the rotational inertia about the
    CoM kept).

    Args:
        robot: the robot, without a payload. masses: some keys of :data:`MASS_KEYS` [kg].

    Raises:
        TwmmInputError: an unknown key, a mass that is not > 0, a list of the wrong length,
            a robot that carries a payload (each named).
    """
    import pinocchio as pin

    if robot.payload_mass:
        raise TwmmInputError("robot: change the masses before putting a payload on it")
    new = robot.copy()
    m = new.model
    targets: list[tuple[int, float]] = []
    scales: list[tuple[int, float]] = []
    for key, value in masses.items():
        if key == "body_mass":
            targets.append((new.pitch_id, value))
        elif key == "wheel_mass":
            targets += [(j, value * m.inertias[j].mass / new.wheel_mass) for j in new.wheel_ids]
        elif key == "link_masses":
            if len(value) != new.n_arm:
                raise TwmmInputError(f"link_masses: expected {new.n_arm} masses, one per link")
            targets += list(zip(new.arm_ids, value, strict=True))
        elif key == "link_com_scales":
            if len(value) != new.n_arm:
                raise TwmmInputError(f"link_com_scales: expected {new.n_arm} factors, one per link")
            scales += list(zip(new.arm_ids, value, strict=True))
        else:
            raise TwmmInputError(f"{key}: not one of {', '.join(MASS_KEYS)}")
    for j, mass in targets:
        if not mass > 0.0:
            raise TwmmInputError(f"{m.names[j]}: a mass must be > 0 kg, got {mass!r}")
        old = m.inertias[j]
        m.inertias[j] = pin.Inertia(float(mass), old.lever.copy(), old.inertia * (mass / old.mass))
    for j, scale in scales:
        if not scale > 0.0:
            raise TwmmInputError(f"{m.names[j]}: a CoM scale must be > 0, got {scale!r}")
        old = m.inertias[j]
        m.inertias[j] = pin.Inertia(old.mass, old.lever * float(scale), old.inertia.copy())
    new.inertias_changed()
    return new
