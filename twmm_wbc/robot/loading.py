"""Every robot by one call: :func:`load_robot` of a spec (``"paper"``, a preset's name, a preset
file, a URDF path or URDF text), and :func:`robot_from_params` of the paper's parameters.

Both return a :class:`~twmm_wbc.robot.robot.Robot`; its paper's planar quantities are
``robot.sagittal`` (for a robot whose arm moves in its sagittal plane).
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import TwmmInputError
from .description import _shown, default_urdf_path, is_urdf_text, parse_urdf, read_urdf
from .mount import mount_arm
from .presets import is_preset_file, preset_names
from .robot import Robot, _from_facts

__all__ = ["PAPER", "load_robot", "robot_from_params", "robot_specs"]

#: The spec of the shipped paper robot (``twmm_wbc/robot/data/twmm.urdf``).
PAPER = "paper"


def robot_specs() -> list[str]:
    """The robots :func:`load_robot` knows by name: ``paper`` first, then the presets (sorted)."""
    return [PAPER, *preset_names()]


def load_robot(spec: str | Path | None = PAPER) -> Robot:
    """The robot of ``spec``, built anew on each call.

    Args:
        spec: ``"paper"`` (or None): the shipped paper robot, ``twmm_wbc/robot/data/twmm.urdf``; a
            preset's name (:func:`robot_specs`: ``"z1"``, ``"panda"``, ...): its arm mounted on its
            sized base, at its ready posture (:func:`~twmm_wbc.robot.mount.mount_arm`); a preset
            file's path (``*.toml``, :func:`~twmm_wbc.robot.presets.load_preset`); a URDF file's
            path in the convention of ``twmm_wbc/robot/data/README.md`` (a :class:`~pathlib.Path`,
            or a ``str`` with a suffix or a folder, or naming a file that exists); or the URDF text
            itself (a ``str`` that starts with ``<`` after blanks, or contains ``<robot``).

    Returns:
        The robot (:class:`~twmm_wbc.robot.robot.Robot`); ``.sagittal`` its planar quantities.

    Raises:
        TwmmInputError: ``spec`` is not a string or path, or a bare name that is not one of
            :func:`robot_specs` (the message lists them); a preset file that cannot be read or
            is not valid (naming the key).
        RobotDescriptionError: a URDF file that is missing or unreadable, a URDF or an arm that
            breaks a rule of :mod:`twmm_wbc.robot.description`, :mod:`twmm_wbc.robot.assembly` or
            :func:`~twmm_wbc.robot.mount.mount_arm` (each naming what is wrong).
    """
    if spec is None or (isinstance(spec, str) and spec == PAPER):
        return _from_urdf_file(default_urdf_path())
    if not isinstance(spec, (str, Path)):
        raise TwmmInputError(f"robot: {spec!r} (a {type(spec).__name__}) is not a robot spec "
                             f"({_allowed()})")  # fmt: skip
    if is_urdf_text(spec):
        facts = parse_urdf(spec.lstrip(), "the URDF text")
        return _from_facts(facts, "the URDF text")
    if is_preset_file(spec):
        return mount_arm(Path(spec).expanduser())
    if isinstance(spec, str) and spec in preset_names():
        return mount_arm(spec)
    path = Path(spec).expanduser()
    if isinstance(spec, Path) or path.suffix or os.sep in spec or _exists(path):
        return _from_urdf_file(path)
    raise TwmmInputError(f"robot: {_shown(path)} is not a robot spec ({_allowed()})")


def robot_from_params(params) -> Robot:
    """The robot of :class:`~twmm_wbc.robot.params.RobotParams` (no file needed): its ``urdf_path``
    is None, its ``urdf_text`` is ``make_urdf(params)``, its name the parameters' name."""
    from .params import make_urdf

    facts = parse_urdf(make_urdf(params), f"make_urdf(RobotParams {params.name!r})")
    return _from_facts(facts, params.name)


def _from_urdf_file(path: Path) -> Robot:
    """The robot of the URDF file at ``path`` (read and checked)."""
    return _from_facts(read_urdf(path), str(path), path)


def _exists(path: Path) -> bool:
    """Whether something is at ``path`` (False for a name the file system refuses)."""
    try:
        return path.exists()
    except OSError:
        return False


def _allowed() -> str:
    """What a robot spec may be, for an error message."""
    return (
        f"allowed: one of {', '.join(map(repr, robot_specs()))}, a preset file (*.toml), "
        "a URDF file's path, or URDF text"
    )
