"""External wrenches on the 3D plant: a world-frame force and torque on a link over a window."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin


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
