"""Payload events: a load the end effector picks up and releases at given times."""

from __future__ import annotations

from dataclasses import dataclass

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
