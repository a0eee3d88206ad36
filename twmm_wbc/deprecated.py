"""The names before 0.3.0, kept one release: each is :class:`Controller`,
:class:`ControllerConfig`, :class:`Command`, :class:`~twmm_wbc.spatial_model.Robot`,
:func:`~twmm_wbc.robot_loading.load_robot` or :func:`~twmm_wbc.robot_loading.robot_from_params`
under its old name and warns (``DeprecationWarning``) when it is used. CHANGELOG.md has the
table of old and new names."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

from .command import Command
from .config import ControllerConfig
from .controller import Controller
from .robot_loading import load_robot, robot_from_params
from .spatial_model import Robot

__all__ = [
    "SpatialCommand",
    "SpatialControllerConfig",
    "SpatialRobot",
    "SpatialWholeBodyController",
    "WholeBodyController",
    "load_spatial_robot",
    "spatial_robot_from_params",
]


def warn_renamed(old: str, new: str, depth: int = 3) -> None:
    """Warn that ``old`` is a deprecated name of ``new``, at the caller ``depth`` frames up
    (3: the caller of the method that calls this; a dataclass's ``__post_init__``: 4)."""
    warnings.warn(
        f"{old} is deprecated (removed after 0.3): use twmm_wbc.{new}, one for every robot",
        DeprecationWarning,
        stacklevel=depth,
    )


class WholeBodyController(Controller):
    """Deprecated: :class:`~twmm_wbc.controller.Controller` (the planar controller's old
    name; a planar :class:`~twmm_wbc.model.Robot` is driven through its sagittal view)."""

    def __init__(self, robot, config=None, **overrides):
        warn_renamed("WholeBodyController", "Controller")
        super().__init__(robot, config, **overrides)


class SpatialWholeBodyController(Controller):
    """Deprecated: :class:`~twmm_wbc.controller.Controller` (the 3D controller's old name)."""

    def __init__(self, robot, config=None, **overrides):
        warn_renamed("SpatialWholeBodyController", "Controller")
        super().__init__(robot, config, **overrides)


@dataclass(frozen=True)
class SpatialControllerConfig(ControllerConfig):
    """Deprecated: :class:`~twmm_wbc.config.ControllerConfig` (its None fields take the 3D
    robot's defaults, which were this class's)."""

    def __post_init__(self) -> None:
        warn_renamed("SpatialControllerConfig", "ControllerConfig", 4)
        super().__post_init__()


@dataclass
class SpatialCommand(Command):
    """Deprecated: :class:`~twmm_wbc.command.Command` (which has the y_cog fields now)."""

    def __post_init__(self) -> None:
        warn_renamed("SpatialCommand", "Command", 4)


class SpatialRobot(Robot):
    """Deprecated: :class:`~twmm_wbc.spatial_model.Robot` (the 3D robot's old name; every
    robot's class now)."""

    def __init__(self, *args, **kwargs):
        warn_renamed("SpatialRobot", "Robot")
        super().__init__(*args, **kwargs)


def load_spatial_robot(urdf: str | Path | None = None) -> Robot:
    """Deprecated: :func:`~twmm_wbc.robot_loading.load_robot` (which also takes a preset's
    name or file, and URDF text)."""
    warn_renamed("load_spatial_robot", "load_robot")
    return load_robot(urdf)


def spatial_robot_from_params(params) -> Robot:
    """Deprecated: :func:`~twmm_wbc.robot_loading.robot_from_params`."""
    warn_renamed("spatial_robot_from_params", "robot_loading.robot_from_params")
    return robot_from_params(params)
