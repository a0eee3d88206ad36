"""twmm-wbc: whole-body control of two-wheeled mobile manipulators.

The public face is the 25 names of ``__all__``:

- the controller: :class:`Controller` (one for every robot), :class:`ControllerConfig`, a
  tick's :class:`Command` in and :class:`Torques` out;
- the robot: :class:`Robot`, :func:`load_robot`, :func:`mount_arm`, :class:`RobotParams`,
  :func:`make_urdf`;
- the parts' interfaces and their registration: :class:`Balancer`, :class:`ArmTask`,
  :class:`Estimator`, :class:`PitchModelSource`, :func:`register_balancer`,
  :func:`register_arm_task`, :func:`register_estimator`, :func:`register_pitch_model`;
- reaching: :func:`plan_reach`, :class:`ReachPlan`;
- the errors: :class:`TwmmError`, :class:`TwmmInputError`, :class:`RobotDescriptionError`,
  :class:`PlantError`;
- the measured state: :class:`State` (one for every robot; the planar robot's is the state
  driving straight).

Everything else comes from its part's module, as Pink's tasks come from ``pink.tasks``
(``from twmm_wbc.control.yaw import YawGains``, ``from twmm_wbc.control.registry import
BALANCERS``); the README's API section lists where. The controller (:class:`Controller`, one for
every robot) composes parts behind small interfaces (:class:`Balancer`, :class:`ArmTask`,
:class:`PitchModelSource`, :class:`Estimator`) chosen by name from the registries
(:mod:`twmm_wbc.control.registry`); the simulation lives in :mod:`twmm_wbc.sim`. See
``docs/architecture.md``.
"""

from __future__ import annotations

import warnings

from . import old_paths  # noqa: F401  the module paths before 0.3 (one release), warning
from .control import builtin_parts  # noqa: F401  first: registers the shipped parts, in order
from .control.command import Command, Torques
from .control.config import ControllerConfig
from .control.controller import Controller
from .control.interfaces import ArmTask, Balancer, Estimator, PitchModelSource
from .control.registry import (
    register_arm_task,
    register_balancer,
    register_estimator,
    register_pitch_model,
)
from .errors import PlantError, RobotDescriptionError, TwmmError, TwmmInputError
from .planning.reach_plan import ReachPlan, plan_reach
from .robot.loading import load_robot
from .robot.mount import mount_arm
from .robot.params import RobotParams, make_urdf
from .robot.robot import Robot
from .robot.state import State

__version__ = "0.2.0"

__all__ = [
    "ArmTask",
    "Balancer",
    "Command",
    "Controller",
    "ControllerConfig",
    "Estimator",
    "PitchModelSource",
    "PlantError",
    "ReachPlan",
    "Robot",
    "RobotDescriptionError",
    "RobotParams",
    "State",
    "Torques",
    "TwmmError",
    "TwmmInputError",
    "load_robot",
    "make_urdf",
    "mount_arm",
    "plan_reach",
    "register_arm_task",
    "register_balancer",
    "register_estimator",
    "register_pitch_model",
]

#: The names before 0.3.0 still reachable here, each warning when it is looked up
#: (:mod:`twmm_wbc.deprecated`; constructing or calling one warns as well).
_DEPRECATED = {
    "WholeBodyController": "Controller",
    "SpatialWholeBodyController": "Controller",
    "SpatialControllerConfig": "ControllerConfig",
    "SpatialCommand": "Command",
    "SpatialRobot": "Robot",
    "load_spatial_robot": "load_robot",
    "spatial_robot_from_params": "robot.loading.robot_from_params",
    "PhysicalState": "State",
    "SpatialState": "State",
    "PayloadRLS": "control.estimation.SpatialPayloadRLS",
}


def __getattr__(name: str) -> object:
    """A deprecated name of :data:`_DEPRECATED`, with a ``DeprecationWarning`` on each lookup.

    Args:
        name: the attribute looked up on the package (and not found among its names).

    Returns:
        The deprecated class or function from :mod:`twmm_wbc.deprecated`.

    Raises:
        AttributeError: ``name`` is neither a name of the package nor a deprecated one.
    """
    new = _DEPRECATED.get(name)
    if new is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warnings.warn(
        f"twmm_wbc.{name} is deprecated (removed after 0.3): use twmm_wbc.{new}, one for "
        "every robot",
        DeprecationWarning,
        stacklevel=2,
    )
    from . import deprecated

    return getattr(deprecated, name)
