"""The names before 0.3.0, kept one release: each is :class:`Controller`,
:class:`ControllerConfig`, :class:`Command`, :class:`~twmm_wbc.robot.robot.Robot`,
:func:`~twmm_wbc.robot.loading.load_robot`, :func:`~twmm_wbc.robot.loading.robot_from_params`,
:class:`~twmm_wbc.robot.state.State`, the payload estimator
(:class:`~twmm_wbc.control.estimation.SpatialPayloadRLS`) or the tick's terms
(:class:`~twmm_wbc.robot.terms.Terms`) under its old name and warns
(``DeprecationWarning``) when it is used. CHANGELOG.md has the table of old and new names.

It is also what the old module ``twmm_wbc.spatial_controller`` imports as
(:data:`twmm_wbc.old_paths.MOVED`): that module's three other names, which were not renamed,
are here for it (``SPATIAL_PAYLOAD_RLS``, ``STATION_KEEPING``, ``sagittal_dynamics``)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .control.command import Command
from .control.config import SPATIAL_PAYLOAD_RLS, STATION_KEEPING, ControllerConfig
from .control.controller import Controller
from .control.estimation import SpatialPayloadRLS
from .robot.loading import load_robot, robot_from_params
from .robot.robot import Robot
from .robot.sagittal import sagittal_dynamics
from .robot.state import State
from .robot.terms import Terms

#: the names ``twmm_wbc.spatial_controller`` had that kept them (its old path imports this module)
_SPATIAL_CONTROLLER = (SPATIAL_PAYLOAD_RLS, STATION_KEEPING, sagittal_dynamics)

__all__ = [
    "PayloadRLS",
    "PhysicalState",
    "SpatialCommand",
    "SpatialControllerConfig",
    "SpatialRobot",
    "SpatialState",
    "SpatialTerms",
    "SpatialWholeBodyController",
    "WholeBodyController",
    "load_spatial_robot",
    "spatial_measurement",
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
    """Deprecated: :class:`~twmm_wbc.control.controller.Controller` (the planar controller's old
    name; given a robot's planar model, it is ``Controller(robot, sagittal=True)``)."""

    def __init__(self, robot, config=None, **overrides):
        warn_renamed("WholeBodyController", "Controller")
        super().__init__(robot, config, **overrides)


class SpatialWholeBodyController(Controller):
    """Deprecated: :class:`~twmm_wbc.control.controller.Controller` (the 3D controller's old
    name)."""

    def __init__(self, robot, config=None, **overrides):
        warn_renamed("SpatialWholeBodyController", "Controller")
        super().__init__(robot, config, **overrides)


@dataclass(frozen=True)
class SpatialControllerConfig(ControllerConfig):
    """Deprecated: :class:`~twmm_wbc.control.config.ControllerConfig` (its None fields take the 3D
    robot's defaults, which were this class's)."""

    def __post_init__(self) -> None:
        warn_renamed("SpatialControllerConfig", "ControllerConfig", 4)
        super().__post_init__()


@dataclass
class SpatialCommand(Command):
    """Deprecated: :class:`~twmm_wbc.control.command.Command` (which has the y_cog fields now)."""

    def __post_init__(self) -> None:
        warn_renamed("SpatialCommand", "Command", 4)


class SpatialRobot(Robot):
    """Deprecated: :class:`~twmm_wbc.robot.robot.Robot` (the 3D robot's old name; every
    robot's class now)."""

    def __init__(self, *args, **kwargs):
        warn_renamed("SpatialRobot", "Robot")
        super().__init__(*args, **kwargs)


def load_spatial_robot(urdf: str | Path | None = None) -> Robot:
    """Deprecated: :func:`~twmm_wbc.robot.loading.load_robot` (which also takes a preset's
    name or file, and URDF text)."""
    warn_renamed("load_spatial_robot", "load_robot")
    return load_robot(urdf)


def spatial_robot_from_params(params) -> Robot:
    """Deprecated: :func:`~twmm_wbc.robot.loading.robot_from_params`."""
    warn_renamed("spatial_robot_from_params", "robot.loading.robot_from_params")
    return robot_from_params(params)


@dataclass
class SpatialState(State):
    """Deprecated: :class:`~twmm_wbc.robot.state.State` (the 3D state's old name; every robot's
    state now)."""

    def __post_init__(self) -> None:
        warn_renamed("SpatialState", "State", 4)
        super().__post_init__()


class PhysicalState:
    """Deprecated: the planar state, now :meth:`State.planar <twmm_wbc.robot.state.State.planar>`
    (the state driving straight). ``PhysicalState(x, theta_w, q0, q, dx, dq0, dq)`` warns and
    returns that :class:`~twmm_wbc.robot.state.State`; its old ``as_dict()`` / ``names()`` are
    ``planar_dict()`` / ``planar_names()``, ``trusted`` is ``State.trusted_planar``,
    ``from_dict`` is ``State.from_planar_dict``."""

    def __new__(cls, x: float = 0.0, theta_w: float = 0.0, q0: float = 0.0, q=None,
                dx: float = 0.0, dq0: float = 0.0, dq=None) -> State:  # fmt: skip
        warn_renamed("PhysicalState", "State.planar")
        q = np.zeros(3) if q is None else q  # (the old class's default arm: three joints)
        dq = np.zeros(3) if dq is None else dq
        return State.planar(x, theta_w, q0, q, dx, dq0, dq)

    @staticmethod
    def trusted(x, theta_w, q0, q, dx, dq0, dq) -> State:
        """Deprecated: :meth:`State.trusted_planar <twmm_wbc.robot.state.State.trusted_planar>`."""
        warn_renamed("PhysicalState.trusted", "State.trusted_planar")
        return State.trusted_planar(x, theta_w, q0, q, dx, dq0, dq)

    @staticmethod
    def from_reduced(qr, vr, wheel_radius: float) -> State:
        """Deprecated: :meth:`State.from_reduced <twmm_wbc.robot.state.State.from_reduced>`."""
        warn_renamed("PhysicalState.from_reduced", "State.from_reduced")
        return State.from_reduced(qr, vr, wheel_radius)

    @staticmethod
    def from_dict(values: dict[str, float], n_arm: int, wheel_radius: float) -> State:
        """Deprecated: :meth:`State.from_planar_dict
        <twmm_wbc.robot.state.State.from_planar_dict>`."""
        warn_renamed("PhysicalState.from_dict", "State.from_planar_dict")
        return State.from_planar_dict(values, n_arm, wheel_radius)


def spatial_measurement(meas: State) -> State:
    """Deprecated: a planar measurement is the :class:`~twmm_wbc.robot.state.State` driving
    straight already; the controller reads it as it is. Returns ``meas``."""
    warn_renamed("controller.spatial_measurement", "State")
    return meas


class PayloadRLS(SpatialPayloadRLS):
    """Deprecated: :class:`~twmm_wbc.control.estimation.SpatialPayloadRLS`, the one payload
    estimator (``twmm_wbc.PayloadRLS`` and ``twmm_wbc.estimation.PayloadRLS`` in 0.2, the planar
    robot's). It binds a :class:`~twmm_wbc.robot.robot.Robot`; ``Controller(robot,
    estimator="payload-rls")`` builds it for every robot (the paper robot's on its 3D model)."""

    def __init__(self, *args, **kwargs):
        warn_renamed("PayloadRLS", "control.estimation.SpatialPayloadRLS")
        super().__init__(*args, **kwargs)


class SpatialTerms(Terms):
    """Deprecated: :class:`~twmm_wbc.robot.terms.Terms`, the controller's one terms object of a
    tick (``twmm_wbc.robot.terms.SpatialTerms`` before 0.3.0)."""

    def __init__(self, robot: Robot):
        warn_renamed("SpatialTerms", "robot.terms.Terms")
        super().__init__(robot)
