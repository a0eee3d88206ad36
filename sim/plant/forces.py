"""External forces on the plant: a world-frame push on a link over a time window."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class ExternalForce:
    """A world-frame force on a link over a time window.

    Attributes:
        link: URDF link name (e.g. ``"body"``, ``"link3"``).
        force: (fx, fz) [N] in the world frame.
        start: start time [s]; duration: how long it acts [s].
        point: application point in the link frame [m]; None = the link's CoM.
    """

    link: str
    force: tuple[float, float]
    start: float
    duration: float
    point: tuple[float, float, float] | None = None

    def active(self, t: float) -> bool:
        """Whether the force acts at time ``t`` [s] (window [start, start + duration))."""
        return self.start <= t < self.start + self.duration
