"""The physical state of a planar two-wheeled mobile manipulator, by the names used everywhere
(docs/conventions.md, section 6).

Reduced generalized coordinates used throughout the library (the paper's q, eq. 1):
``qr = [theta_w, q0, q1..qn]`` and ``vr = [dtheta_w, dq0, dq1..dqn]``. Rolling without slip ties
the axle position to the wheel angle, ``x = R * theta_w``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import TwmmInputError
from .validation import as_scalar, as_vector


@dataclass
class PhysicalState:
    """State by physical names.

    Attributes:
        x: axle position [m].
        theta_w: absolute wheel angle [rad].
        q0: body pitch [rad], 0 upright, > 0 leaning forward.
        q: arm joint angles q1..qn [rad], each relative to the previous link.
        dx: axle velocity [m/s].
        dq0: pitch rate [rad/s].
        dq: arm joint rates [rad/s].
    """

    x: float = 0.0
    theta_w: float = 0.0
    q0: float = 0.0
    q: np.ndarray = field(default_factory=lambda: np.zeros(3))
    dx: float = 0.0
    dq0: float = 0.0
    dq: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        for name in ("x", "theta_w", "q0", "dx", "dq0"):
            setattr(self, name, as_scalar(name, getattr(self, name)))
        self.q = as_vector("q", self.q)
        self.dq = as_vector("dq", self.dq, self.q.shape[0])

    @classmethod
    def trusted(cls, x, theta_w, q0, q, dx, dq0, dq) -> PhysicalState:
        """Build a state from values known to be valid (floats, float arrays of one length)
        without the checks; the simulator's hot path. Anything else: use the constructor."""
        self = object.__new__(cls)
        self.__dict__.update(x=x, theta_w=theta_w, q0=q0, q=q, dx=dx, dq0=dq0, dq=dq)
        return self

    @property
    def n_arm(self) -> int:
        """Number of arm joints."""
        return self.q.shape[0]

    def reduced(self, wheel_radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(qr, vr)``, the reduced coordinates ``[theta_w, q0, q...]`` and rates."""
        qr = np.concatenate(([self.theta_w, self.q0], self.q))
        vr = np.concatenate(([self.dx / wheel_radius, self.dq0], self.dq))
        return qr, vr

    @staticmethod
    def from_reduced(qr, vr, wheel_radius: float) -> PhysicalState:
        """Build a state from reduced coordinates (``x = R theta_w``)."""
        qr = np.asarray(qr, dtype=float)
        vr = np.asarray(vr, dtype=float)
        return PhysicalState(
            x=wheel_radius * qr[0],
            theta_w=qr[0],
            q0=qr[1],
            q=qr[2:].copy(),
            dx=wheel_radius * vr[0],
            dq0=vr[1],
            dq=vr[2:].copy(),
        )

    def names(self) -> list[str]:
        """State names in :meth:`as_dict` order."""
        n = self.n_arm
        return (
            ["x", "theta_w", "q0"]
            + [f"q{i}" for i in range(1, n + 1)]
            + ["dx", "dq0"]
            + [f"dq{i}" for i in range(1, n + 1)]
        )

    def as_dict(self) -> dict[str, float]:
        """The state as ``{name: value}`` with the names of docs/conventions.md (section 6)."""
        out = {"x": self.x, "theta_w": self.theta_w, "q0": self.q0}
        out.update({f"q{i}": float(v) for i, v in enumerate(self.q, start=1)})
        out.update({"dx": self.dx, "dq0": self.dq0})
        out.update({f"dq{i}": float(v) for i, v in enumerate(self.dq, start=1)})
        return out

    @staticmethod
    def from_dict(values: dict[str, float], n_arm: int, wheel_radius: float) -> PhysicalState:
        """Build a state from a ``{name: value}`` mapping; missing names default to 0.

        ``theta_w`` defaults to ``x / R`` (and ``x`` to ``R theta_w``) so the state rolls.
        Unknown names raise an error listing the allowed ones.
        """
        allowed = PhysicalState(q=np.zeros(n_arm), dq=np.zeros(n_arm)).names()
        unknown = sorted(set(values) - set(allowed))
        if unknown:
            raise TwmmInputError(f"unknown state name(s) {unknown}; allowed: {allowed}")
        x = values.get("x")
        th = values.get("theta_w")
        if x is None and th is None:
            x = th = 0.0
        elif x is None:
            x = wheel_radius * as_scalar("theta_w", th)
        elif th is None:
            th = as_scalar("x", x) / wheel_radius
        return PhysicalState(
            x=x,
            theta_w=th,
            q0=values.get("q0", 0.0),
            q=[values.get(f"q{i}", 0.0) for i in range(1, n_arm + 1)],
            dx=values.get("dx", 0.0),
            dq0=values.get("dq0", 0.0),
            dq=[values.get(f"dq{i}", 0.0) for i in range(1, n_arm + 1)],
        )
