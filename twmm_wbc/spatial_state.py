"""The physical state of the robot in 3D by the names of docs/conventions.md §9.

Independent values: the configuration ``x, y, psi, q0, theta_r, theta_l, q1..qn`` and the rates
``v, dpsi, dq0, dq1..dqn``; the rest follows from rolling without slip or skid:
dx = v cos psi, dy = v sin psi, dtheta_r = (v + W dpsi / 2) / R, dtheta_l = (v - W dpsi / 2) / R,
theta_w = (theta_r + theta_l) / 2 (eq. 5-6). With psi = 0 and equal wheels every planar name
keeps its meaning (``PhysicalState``: x, theta_w, q0, q, dx, dq0, dq).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import TwmmInputError
from .validation import as_scalar, as_vector

_SCALARS = ("x", "y", "psi", "q0", "theta_r", "theta_l", "v", "dpsi", "dq0")


@dataclass
class SpatialState:
    """A state of the robot in 3D.

    Attributes:
        x, y: the axle midpoint in the world [m]. psi: heading [rad], > 0 turned left.
        q0: pitch [rad]. theta_r, theta_l: absolute wheel angles [rad].
        q: arm angles [rad]. v: forward speed [m/s]. dpsi: yaw rate [rad/s].
        dq0: pitch rate [rad/s]. dq: arm rates [rad/s].
    """

    x: float = 0.0
    y: float = 0.0
    psi: float = 0.0
    q0: float = 0.0
    theta_r: float = 0.0
    theta_l: float = 0.0
    q: np.ndarray = field(default_factory=lambda: np.zeros(0))
    v: float = 0.0
    dpsi: float = 0.0
    dq0: float = 0.0
    dq: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        for name in _SCALARS:
            setattr(self, name, as_scalar(name, getattr(self, name)))
        self.q = as_vector("q", self.q)
        self.dq = as_vector("dq", self.dq, self.q.shape[0])

    @property
    def n_arm(self) -> int:
        """Number of arm joints."""
        return self.q.shape[0]

    @property
    def theta_w(self) -> float:
        """Mean wheel angle [rad]."""
        return 0.5 * (self.theta_r + self.theta_l)

    @property
    def dx(self) -> float:
        """World-frame velocity x [m/s]."""
        return self.v * math.cos(self.psi)

    @property
    def dy(self) -> float:
        """World-frame velocity y [m/s]."""
        return self.v * math.sin(self.psi)

    def wheel_rates(self, R: float, W: float) -> tuple[float, float]:
        """(dtheta_r, dtheta_l) [rad/s] (eq. 6) for wheel radius R and tread W [m]."""
        return (self.v + 0.5 * W * self.dpsi) / R, (self.v - 0.5 * W * self.dpsi) / R

    def chart(self) -> np.ndarray:
        """``c = [x, y, psi, q0, theta_r, theta_l, q...]``."""
        return np.concatenate(([self.x, self.y, self.psi, self.q0, self.theta_r, self.theta_l],
                               self.q))  # fmt: skip

    def rates(self) -> np.ndarray:
        """``nu = [v, dpsi, dq0, dq...]``."""
        return np.concatenate(([self.v, self.dpsi, self.dq0], self.dq))

    @staticmethod
    def from_arrays(c, nu) -> SpatialState:
        """The state of a chart ``c`` and rates ``nu``."""
        c, nu = np.asarray(c, dtype=float), np.asarray(nu, dtype=float)
        if c.ndim == 1 and nu.ndim == 1 and c.shape[0] >= 6 and nu.shape[0] == c.shape[0] - 3:
            # the plant's path (every tick): the Python floats of finite values are what
            # __post_init__ would check and convert them to, so it is skipped
            cl, nl = c.tolist(), nu.tolist()
            total = sum(cl) + sum(nl)
            if total - total == 0.0:  # all finite (an overflow to inf takes the checked path)
                return SpatialState.trusted(c, nu)
        return SpatialState(*c[:6], c[6:].copy(), *nu[:3], nu[3:].copy())

    @staticmethod
    def trusted(c: np.ndarray, nu: np.ndarray, q: np.ndarray | None = None,
                dq: np.ndarray | None = None) -> SpatialState:  # fmt: skip
        """The state of a chart ``c`` and rates ``nu`` known to be finite float64 vectors of
        matching sizes (a plant's own state), without :meth:`__post_init__`'s checks: its
        fields are the Python floats and the copies those checks would make.

        ``q``, ``dq``: the views ``c[6:]`` and ``nu[3:]``, if the caller keeps them (it saves
        slicing them; the state gets copies either way).
        """
        out = object.__new__(SpatialState)
        cl, nl = c.tolist(), nu.tolist()
        q = c[6:].copy() if q is None else q.copy()
        dq = nu[3:].copy() if dq is None else dq.copy()
        out.__dict__ = {"x": cl[0], "y": cl[1], "psi": cl[2], "q0": cl[3], "theta_r": cl[4],
                        "theta_l": cl[5], "q": q, "v": nl[0], "dpsi": nl[1], "dq0": nl[2],
                        "dq": dq}  # fmt: skip
        return out

    def as_dict(self, R: float, W: float) -> dict[str, float]:
        """Every name of docs/conventions.md §9 with its value (R, W [m] give the wheel
        rates)."""
        dr, dl = self.wheel_rates(R, W)
        out = {k: getattr(self, k) for k in ("x", "y", "psi", "q0", "theta_r", "theta_l")}
        out["theta_w"] = self.theta_w
        out.update({f"q{i}": float(v) for i, v in enumerate(self.q, start=1)})
        out.update(v=self.v, dx=self.dx, dy=self.dy, dpsi=self.dpsi, dq0=self.dq0,
                   dtheta_r=dr, dtheta_l=dl, dtheta_w=0.5 * (dr + dl))  # fmt: skip
        out.update({f"dq{i}": float(v) for i, v in enumerate(self.dq, start=1)})
        return out

    @staticmethod
    def from_dict(values: dict[str, float], n_arm: int) -> SpatialState:
        """A state from ``{name: value}`` with the independent names (missing ones are 0);
        the world-frame velocity ``dx``, ``dy`` may stand for ``v`` if it does not skid.

        Raises:
            TwmmInputError: an unknown name (the message lists the allowed ones), both ``v``
                and ``dx``/``dy``, or a ``dx``, ``dy`` with a sideways component.
        """
        allowed = [*_SCALARS[:6], *(f"q{i}" for i in range(1, n_arm + 1)), *_SCALARS[6:],
                   *(f"dq{i}" for i in range(1, n_arm + 1)), "dx", "dy"]  # fmt: skip
        unknown = sorted(set(values) - set(allowed))
        if unknown:
            raise TwmmInputError(f"unknown state name(s) {unknown}; allowed: {allowed}")
        if "dx" in values or "dy" in values:
            if "v" in values:
                raise TwmmInputError("state: give the forward speed v or dx, dy, not both")
            psi = as_scalar("psi", values.get("psi", 0.0))
            dx, dy = as_scalar("dx", values.get("dx", 0.0)), as_scalar("dy", values.get("dy", 0.0))
            side = -dx * math.sin(psi) + dy * math.cos(psi)
            if abs(side) > 1e-9 * max(1.0, math.hypot(dx, dy)):
                raise TwmmInputError(
                    f"state: dx = {dx}, dy = {dy} skid sideways at psi = {psi} "
                    f"(-dx sin psi + dy cos psi = {side:.3g} m/s, must be 0)"
                )
            values = {k: v for k, v in values.items() if k not in ("dx", "dy")}
            values["v"] = dx * math.cos(psi) + dy * math.sin(psi)
        get = values.get
        return SpatialState(
            *(get(k, 0.0) for k in _SCALARS[:6]),
            [get(f"q{i}", 0.0) for i in range(1, n_arm + 1)],
            *(get(k, 0.0) for k in _SCALARS[6:]),
            [get(f"dq{i}", 0.0) for i in range(1, n_arm + 1)],
        )
