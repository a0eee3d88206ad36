"""External wrenches on the 3D plant: a world-frame force and torque on a link over a window."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.validation import as_scalar, as_vector, non_negative


@dataclass
class ExternalWrench:
    """A world-frame force (and torque) on a link over a time window.

    Attributes:
        link: the link's (body frame's) name, e.g. ``"body"``, ``"panda_link7"``.
        force: (fx, fy, fz) [N] in the world frame.
        start: start time [s]; duration: how long it acts [s].
        point: application point in the link frame [m]; None = the link frame's origin.
        torque: (tx, ty, tz) [N m] in the world frame, besides the force's moment.
    """

    link: str
    force: tuple[float, float, float]
    start: float
    duration: float
    point: tuple[float, float, float] | None = None
    torque: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def active(self, t: float) -> bool:
        """Whether it acts at time ``t`` [s] (window [start, start + duration))."""
        return self.start <= t < self.start + self.duration


def check_wrench(model: pin.Model, force: ExternalWrench) -> ExternalWrench:
    """``force``, checked against ``model`` (a 3D plant's :meth:`add_force`).

    Raises:
        TwmmInputError: unknown link (the message lists the model's links), or a bad field
            (named).
    """
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    if force.link not in links:
        raise TwmmInputError(f"force.link: unknown link {force.link!r}; links: {links}")
    as_vector("force.force", force.force, 3)
    as_vector("force.torque", force.torque, 3)
    non_negative("force.duration", force.duration)
    as_scalar("force.start", force.start)
    if force.point is not None:
        as_vector("force.point", force.point, 3)
    return force


def joint_forces(model: pin.Model, data: pin.Data, q: np.ndarray,
                 wrenches: list[ExternalWrench]) -> list[pin.Force]:  # fmt: skip
    """Pinocchio's ``fext``: one force per joint in the joint's frame, from world wrenches.

    Runs the forward kinematics of ``q`` on ``data``.
    """
    pin.forwardKinematics(model, data, q)
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    for w in wrenches:
        frame = model.frames[model.getFrameId(w.link)]
        j = frame.parentJoint
        Rj = data.oMi[j].rotation
        p = frame.placement.act(np.zeros(3) if w.point is None else np.asarray(w.point, float))
        f = Rj.T @ np.asarray(w.force, dtype=float)
        tau = np.cross(p, f) + Rj.T @ np.asarray(w.torque, dtype=float)
        fext[j] = fext[j] + pin.Force(f, tau)
    return fext
