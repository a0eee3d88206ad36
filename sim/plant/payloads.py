"""Payload events: a load the end effector picks up and releases at given times."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.validation import as_scalar, as_vector, non_negative


@dataclass(frozen=True)
class PayloadEvent:
    """A point mass the end effector carries from ``start`` to ``stop`` (a grasp and a
    release).

    Attributes:
        mass: [kg], >= 0.
        offset: where it sits relative to the end-effector frame ``ee``, in that frame [m].
        start: when it is picked up [s]; stop: when it is released [s] (None: never).

    The plant's model changes at the first step that starts at or after the time (the state
    is continuous: the load is picked up moving with the end effector, released likewise).
    """

    mass: float
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start: float = 0.0
    stop: float | None = None

    def active(self, t: float) -> bool:
        """Whether the end effector carries it at time ``t`` [s]."""
        return t >= self.start and (self.stop is None or t < self.stop)


def check_event(i: int, e: PayloadEvent) -> PayloadEvent:
    """``e`` if its fields are valid; else an error naming ``payloads[i]``'s field."""
    if not isinstance(e, PayloadEvent):
        raise TwmmInputError(f"payloads[{i}]: expected a PayloadEvent, got {type(e).__name__}")
    non_negative(f"payloads[{i}].mass", e.mass)
    as_vector(f"payloads[{i}].offset", e.offset, 3)
    as_scalar(f"payloads[{i}].start", e.start)
    if e.stop is not None and as_scalar(f"payloads[{i}].stop", e.stop) <= e.start:
        raise TwmmInputError(f"payloads[{i}].stop: must be after start ({e.start}), got {e.stop}")
    return e


def carried_load(robot, payload: float, events: Sequence[PayloadEvent],
                 carried: Sequence[bool]) -> tuple[float, np.ndarray]:  # fmt: skip
    """The loads the end effector carries, as one point mass: the constant ``payload`` [kg]
    at the ``ee`` frame plus every event whose ``carried`` flag is set.

    Args:
        robot: a planar or a 3D robot (``payload_point``, ``model``, ``ee_frame``).
        payload: the load carried throughout [kg]; events, carried: the events and which of
            them are carried now.

    Returns:
        (mass [kg], offset [m] from the ``ee`` frame in that frame), for ``set_payload``.
    """
    total = pin.Inertia(payload, robot.payload_point(), np.zeros((3, 3)))
    for e, on in zip(events, carried, strict=True):
        if on:
            total = total + pin.Inertia(e.mass, robot.payload_point(e.offset), np.zeros((3, 3)))
    mass = float(total.mass)
    if mass <= 0.0:
        return 0.0, np.zeros(3)
    return mass, robot.model.frames[robot.ee_frame].placement.actInv(total.lever)
