"""What no measurement of the robot tells apart: the arm's mass against the body's.

A point mass on joint 1's axis is fixed in the body and in link 1, so it moves with the body
whichever of the two it belongs to. :func:`with_arm_mass` moves mass across that
line: the robot it returns has the same inverse dynamics in every state (every joint torque,
the wheels' and the pitch's, so the same contact forces), but another arm mass and arm CoG.
No estimator that reads torques and motion can tell the two robots apart; the arm CoG the
paper's CoG task holds is known only as well as that split is known
(docs/inertial-estimation.md, "What no estimator can know").
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..errors import TwmmInputError
from .assembly import joint_axis
from .robot import Robot

__all__ = ["split_point", "with_arm_mass"]


def split_point(robot: Robot) -> np.ndarray:
    """The point of joint 1's axis nearest link 1's CoM, in joint 1's frame [m]: where
    :func:`with_arm_mass` moves mass between the body and the arm (a point there is fixed in
    both; taking mass from near the link's CoM changes its rotational inertia least)."""
    j1 = robot.arm_ids[0]
    axis = joint_axis(robot.model, j1)
    return axis * float(axis @ robot.model.inertias[j1].lever)


def with_arm_mass(robot: Robot, arm_mass: float) -> Robot:
    """A copy of ``robot`` with the same dynamics whose arm weighs ``arm_mass`` [kg].

    The difference ``arm_mass - robot.arm_mass`` is added to link 1 as a point mass at the
    point of joint 1's axis nearest link 1's CoM (:func:`split_point`) and taken from the body
    at the same point, so that the body and link 1 together keep their mass, centre of mass
    and rotational inertia in every posture. The arm's CoG ``c`` moves to
    ``(M c + d p) / (M + d)`` (``M`` the arm's mass, ``d`` the difference, ``p`` that point).
    A lighter arm gives up at most what link 1 can lose there and keep a positive mass and
    rotational inertia.

    Args:
        robot: a robot with an arm whose joint 1 is mounted on the body, carrying no payload
            (set the payload after: :meth:`~twmm_wbc.robot.robot.Robot.set_payload`).
        arm_mass: the arm's mass [kg], > 0.

    Raises:
        TwmmInputError: a robot without an arm, one carrying a payload, joint 1 not on the
            body, an arm mass that is not finite and > 0, or one that the body or link 1
            cannot give (its mass or its rotational inertia would not stay positive); each
            named.
    """
    if robot.n_arm == 0:
        raise TwmmInputError("robot: it has no arm whose mass could be set")
    if robot.payload_mass:
        raise TwmmInputError("robot: set the arm's mass before putting a payload on it")
    mass = float(arm_mass)
    if not (math.isfinite(mass) and mass > 0.0):
        raise TwmmInputError(f"arm_mass: must be a finite mass > 0 kg, got {arm_mass!r}")
    new = robot.copy()
    m = new.model
    j1, body = new.arm_ids[0], new.pitch_id
    if m.parents[j1] != body:
        raise TwmmInputError(f"robot: joint 1 ({m.names[j1]}) is not mounted on the body")
    delta = mass - new.arm_mass
    point = split_point(new)
    no_spread = np.zeros((3, 3))
    link1 = m.inertias[j1] + pin.Inertia(delta, point, no_spread)
    rest = m.inertias[body] + pin.Inertia(-delta, m.jointPlacements[j1].act(point), no_spread)
    if not (link1.mass > 0.0 and rest.mass > 0.0):
        raise TwmmInputError(
            f"arm_mass: {mass!r} kg leaves link 1 {link1.mass:.4g} kg and the body "
            f"{rest.mass:.4g} kg; both must stay > 0"
        )
    for name, inertia in (("link 1", link1), ("the body", rest)):
        if np.linalg.eigvalsh(inertia.inertia).min() <= 0.0:
            raise TwmmInputError(
                f"arm_mass: {mass!r} kg takes more from {name} than its rotational inertia "
                "about its centre of mass allows"
            )
    m.inertias[j1], m.inertias[body] = link1, rest
    new.inertias_changed()
    return new
