"""The scenario glue of ``[controller] cog_targets = "plan"``: a controlled 3D scenario's
end-effector windows and base commands handed to the library's reach planning
(:mod:`twmm_wbc.planning.reach`, where the path and the base's nominal motion live; the frame
changes are :mod:`twmm_wbc.planning.ee_windows`')."""

from __future__ import annotations

import numpy as np

from twmm_wbc.control.velocity import VelocityGains
from twmm_wbc.planning.ee_windows import to_vehicle, to_vehicle_motion, to_world, to_world_motion
from twmm_wbc.planning.reach import NOMINAL_DT, PlannedPath
from twmm_wbc.planning.reach import nominal_base as _nominal_base
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State

from ..scenario.controlled import Control3D

__all__ = ["PlannedCoG", "nominal_base", "to_vehicle", "to_vehicle_motion", "to_world",
           "to_world_motion"]  # fmt: skip


def nominal_base(control: Control3D, state: State, t_end: float, gains: VelocityGains,
                 gravity: float, dt: float = NOMINAL_DT) -> tuple[np.ndarray, ...]:  # fmt: skip
    """The base's nominal path under the scenario's speed and yaw-rate commands
    (:func:`twmm_wbc.planning.reach.nominal_base`): times [s], (x, y, psi) [m, m, rad], lean
    [rad]."""
    return _nominal_base(state, t_end, gains, gravity, dt, v=control.v, w=control.w)


class PlannedCoG(PlannedPath):
    """The planned CoG targets of a scenario's end-effector windows.

    Args:
        control: the scenario's controlled form (with windows). robot: the controller's
            model. state: the initial state. gains: the controller's velocity-loop gains.
    """

    def __init__(self, control: Control3D, robot: Robot, state: State,
                 gains: VelocityGains):  # fmt: skip
        self.control = control
        super().__init__(control.ee, robot, state, gains, v=control.v, w=control.w)
