"""The robot description: the shipped URDF, reading a URDF and the rules a robot URDF follows.

A robot URDF (``twmm_wbc/robot/data/README.md``, "What a custom URDF must follow") has a root link
``body`` with its origin on the wheel axle, two continuous wheel joints ``left_wheel_joint`` and
``right_wheel_joint`` on that axle whose links carry a cylinder (the wheel radius), one serial
arm of revolute +y joints, and optionally a frame ``ee`` at the arm's tip. This module checks
what the XML alone can tell (names, parents, the wheels' geometry); the arm's structure is
checked on the Pinocchio model (:func:`twmm_wbc.robot.assembly.serial_chain`). Every broken
rule raises :class:`~twmm_wbc.errors.RobotDescriptionError` naming it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import RobotDescriptionError

#: The URDF's root link, its origin on the wheel axle.
BODY_LINK = "body"
#: The two wheel joints (continuous, axis 0 1 0, parent ``body``, origin on the axle).
WHEEL_JOINTS = ("left_wheel_joint", "right_wheel_joint")
#: The optional end-effector frame at the tip of the last link (payload, last link's length).
EE_FRAME = "ee"


@dataclass
class UrdfFacts:
    """What a checked URDF says before Pinocchio reads it.

    Attributes:
        text: the XML text.
        R: wheel radius [m].
        tread: distance W between the two wheels [m].
        link_coms: each link's CoM in its own frame [m] (zero for a link without inertial).
    """

    text: str
    R: float
    tread: float
    link_coms: dict[str, np.ndarray] = field(default_factory=dict)


def default_urdf_path() -> Path:
    """Path of the shipped robot description ``twmm.urdf``."""
    here = Path(__file__).resolve().parent / "data" / "twmm.urdf"  # package data
    if here.is_file():
        return here
    raise RobotDescriptionError(
        "the shipped twmm_wbc/robot/data/twmm.urdf was not found in the installation"
    )


def is_urdf_text(urdf: str | Path) -> bool:
    """Whether ``urdf`` is URDF XML text rather than a path: a ``str`` whose first non-blank
    character is ``<``, or that contains ``<robot``. A :class:`~pathlib.Path` is always a path.
    """
    return isinstance(urdf, str) and (urdf.lstrip().startswith("<") or "<robot" in urdf)


def read_urdf(path: Path) -> UrdfFacts:
    """Read a URDF file and check its structure.

    Args:
        path: the file.

    Raises:
        RobotDescriptionError: the file is missing, unreadable, not XML, or breaks a rule.
    """
    path = Path(path)
    try:
        if not path.is_file():
            if path.exists():
                raise RobotDescriptionError(f"urdf: {_shown(path)} is not a file")
            raise RobotDescriptionError(f"urdf: no such file {_shown(path)}")
        text = path.read_text()
    except OSError as exc:  # e.g. a name too long for the file system
        raise RobotDescriptionError(
            f"urdf: cannot read {_shown(path)}: {exc.strerror} (a path to a URDF file, or the "
            "URDF's XML text, is expected)"
        ) from exc
    return parse_urdf(text, str(path))


def _shown(path: Path, limit: int = 120) -> str:
    """``path`` quoted for a message, shortened in the middle beyond ``limit`` characters."""
    text = str(path)
    if len(text) <= limit:
        return repr(text)
    return f"{text[: limit // 2]!r}...{text[-limit // 2 :]!r} ({len(text)} characters)"


def parse_urdf(text: str, source: str) -> UrdfFacts:
    """Check the structure of the URDF ``text`` (no file needed).

    Args:
        text: the XML.
        source: what to call it in error messages (its path, or where the text came from).

    Raises:
        RobotDescriptionError: not XML, a broken rule, or a malformed element or attribute.
    """
    try:
        return _parse_urdf_unchecked(text, source)
    except RobotDescriptionError:
        raise
    except (AttributeError, ValueError, TypeError, IndexError) as exc:
        raise RobotDescriptionError(
            f"urdf: {source} has a malformed element or attribute ({type(exc).__name__}: {exc})"
        ) from exc


def _xyz(element: ET.Element | None) -> list[float]:
    """The ``xyz`` attribute of an ``<origin>`` [m]; zero when the element or it is absent."""
    text = None if element is None else element.get("xyz")
    return [0.0, 0.0, 0.0] if not text else [float(v) for v in text.split()]


def _parse_urdf_unchecked(text: str, source: str) -> UrdfFacts:
    """:func:`parse_urdf` letting a malformed element raise whatever Python raises."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise RobotDescriptionError(f"urdf: {source} is not valid XML ({exc})") from exc
    if root.tag != "robot":
        raise RobotDescriptionError(f"urdf: root element must be <robot>, got <{root.tag}>")
    links = {link.get("name") for link in root.findall("link")}
    if BODY_LINK not in links:
        raise RobotDescriptionError(
            f"urdf: {source} has no link named {BODY_LINK!r} (the body, origin on the wheel axle)"
        )
    joints = {j.get("name"): j for j in root.findall("joint")}
    children = {j.find("child").get("link") for j in joints.values() if j.find("child") is not None}
    if BODY_LINK in children:
        raise RobotDescriptionError(f"urdf: link {BODY_LINK!r} must be the root link")
    radii, ys = [], []
    for name in WHEEL_JOINTS:
        j = joints.get(name)
        if j is None:
            raise RobotDescriptionError(
                f"urdf: missing wheel joint {name!r}; a two-wheeled robot needs both of "
                f"{list(WHEEL_JOINTS)} (continuous, axis 0 1 0, parent {BODY_LINK!r})"
            )
        if j.find("parent") is None or j.find("parent").get("link") != BODY_LINK:
            raise RobotDescriptionError(
                f"urdf: wheel joint {name!r} must have parent {BODY_LINK!r}"
            )
        child = j.find("child").get("link")
        cyl = root.find(f"./link[@name='{child}']/collision/geometry/cylinder")
        if cyl is None:
            cyl = root.find(f"./link[@name='{child}']/visual/geometry/cylinder")
        if cyl is None or cyl.get("radius") is None:
            raise RobotDescriptionError(
                f"urdf: wheel link {child!r} needs a <cylinder radius=...> collision or visual "
                "geometry (the wheel radius is read from it)"
            )
        radii.append(float(cyl.get("radius")))
        xyz = _xyz(j.find("origin"))
        if abs(xyz[0]) > 1e-12 or abs(xyz[2]) > 1e-12:
            raise RobotDescriptionError(
                f"urdf: wheel joint {name!r} must sit on the axle (the body origin), got xyz={xyz}"
            )
        ys.append(xyz[1])
    if abs(radii[0] - radii[1]) > 1e-12 or radii[0] <= 0:
        raise RobotDescriptionError(f"urdf: wheel radii must be equal and > 0, got {radii}")
    coms = {link.get("name"): np.array(_xyz(link.find("inertial/origin")))
            for link in root.findall("link")}  # fmt: skip
    return UrdfFacts(text, radii[0], abs(ys[0] - ys[1]), coms)
