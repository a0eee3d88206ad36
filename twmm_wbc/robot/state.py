"""The robot's state, :class:`State`: one class for every robot, by the names of
docs/conventions.md §9 (and §6 for its planar view).

Independent values: the configuration ``x, y, psi, q0, theta_r, theta_l, q1..qn`` and the rates
``v, dpsi, dq0, dq1..dqn``; the rest follows from rolling without slip or skid:
dx = v cos psi, dy = v sin psi, dtheta_r = (v + W dpsi / 2) / R, dtheta_l = (v - W dpsi / 2) / R,
theta_w = (theta_r + theta_l) / 2 (eq. 5-6).

The planar robot's state is the state driving straight: y = psi = dpsi = 0 and equal wheels,
where every planar name keeps its meaning, exactly (dx = v cos 0 = v, theta_w = (th + th) / 2 =
th): :meth:`State.planar` builds one from the planar names (x, theta_w, q0, q, dx, dq0, dq),
:meth:`State.reduced` gives the paper's reduced coordinates (qr, vr) and
:meth:`State.planar_dict` the planar log's names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import TwmmInputError
from ..validation import as_scalar, as_vector

_SCALARS = ("x", "y", "psi", "q0", "theta_r", "theta_l", "v", "dpsi", "dq0")


@dataclass
class State:
    """A state of the robot (in 3D; a planar robot's drives straight, see the module).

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

    def copy(self) -> State:
        """A copy with its own arm arrays (the fields are not checked again)."""
        out = object.__new__(type(self))
        out.__dict__ = {**self.__dict__, "q": self.q.copy(), "dq": self.dq.copy()}
        return out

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
    def from_arrays(c, nu) -> State:
        """The state of a chart ``c`` and rates ``nu``."""
        c, nu = np.asarray(c, dtype=float), np.asarray(nu, dtype=float)
        if c.ndim == 1 and nu.ndim == 1 and c.shape[0] >= 6 and nu.shape[0] == c.shape[0] - 3:
            # the plant's path (every tick): the Python floats of finite values are what
            # __post_init__ would check and convert them to, so it is skipped
            cl, nl = c.tolist(), nu.tolist()
            total = sum(cl) + sum(nl)
            if total - total == 0.0:  # all finite (an overflow to inf takes the checked path)
                return State.trusted(c, nu)
        return State(*c[:6], c[6:].copy(), *nu[:3], nu[3:].copy())

    @staticmethod
    def trusted(c: np.ndarray, nu: np.ndarray, q: np.ndarray | None = None,
                dq: np.ndarray | None = None) -> State:  # fmt: skip
        """The state of a chart ``c`` and rates ``nu`` known to be finite float64 vectors of
        matching sizes (a plant's own state), without :meth:`__post_init__`'s checks: its
        fields are the Python floats and the copies those checks would make.

        ``q``, ``dq``: the views ``c[6:]`` and ``nu[3:]``, if the caller keeps them (it saves
        slicing them; the state gets copies either way).
        """
        out = object.__new__(State)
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
    def from_dict(values: dict[str, float], n_arm: int) -> State:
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
        return State(
            *(get(k, 0.0) for k in _SCALARS[:6]),
            [get(f"q{i}", 0.0) for i in range(1, n_arm + 1)],
            *(get(k, 0.0) for k in _SCALARS[6:]),
            [get(f"dq{i}", 0.0) for i in range(1, n_arm + 1)],
        )

    # ------------------------------------------------------------ the planar view
    @classmethod
    def planar(cls, x: float = 0.0, theta_w: float = 0.0, q0: float = 0.0, q=(),
               dx: float = 0.0, dq0: float = 0.0, dq=None) -> State:  # fmt: skip
        """The state driving straight of the planar names (docs/conventions.md §6): both
        wheels at ``theta_w``, ``v = dx``, y = psi = dpsi = 0.

        Args:
            x: axle position [m]. theta_w: wheel angle [rad]. q0: pitch [rad].
            q: arm angles [rad]. dx: axle velocity [m/s]. dq0: pitch rate [rad/s].
            dq: arm rates [rad/s] (None: the arm at rest).

        Returns:
            The checked :class:`State`.

        Raises:
            TwmmInputError: a value that is not a finite number (or arm vectors of different
                sizes), by its planar name.
        """
        th, v = as_scalar("theta_w", theta_w), as_scalar("dx", dx)
        if dq is None:
            dq = np.zeros(np.shape(q)[:1])
        return cls(x=x, q0=q0, theta_r=th, theta_l=th, q=q, v=v, dq0=dq0, dq=dq)

    @staticmethod
    def trusted_planar(x: float, theta_w: float, q0: float, q: np.ndarray, dx: float,
                       dq0: float, dq: np.ndarray) -> State:  # fmt: skip
        """:meth:`planar` of values known to be valid (Python floats, float64 arrays of one
        length, which the state takes without a copy), without the checks: the sagittal
        plant's hot path. Anything else: :meth:`planar`."""
        out = object.__new__(State)
        out.__dict__ = {"x": x, "y": 0.0, "psi": 0.0, "q0": q0, "theta_r": theta_w,
                        "theta_l": theta_w, "q": q, "v": dx, "dpsi": 0.0, "dq0": dq0,
                        "dq": dq}  # fmt: skip
        return out

    def reduced(self, wheel_radius: float) -> tuple[np.ndarray, np.ndarray]:
        """The paper's reduced coordinates ``qr = [theta_w, q0, q...]`` and rates
        ``vr = [dtheta_w, dq0, dq...]`` (dtheta_w = v / R) for wheel radius R [m]."""
        qr = np.concatenate(([self.theta_w, self.q0], self.q))
        vr = np.concatenate(([self.v / wheel_radius, self.dq0], self.dq))
        return qr, vr

    @staticmethod
    def from_reduced(qr, vr, wheel_radius: float) -> State:
        """The planar state of reduced coordinates ``qr``, ``vr`` (x = R theta_w, dx = R
        dtheta_w) for wheel radius R [m]."""
        qr = np.asarray(qr, dtype=float)
        vr = np.asarray(vr, dtype=float)
        return State.planar(x=wheel_radius * qr[0], theta_w=qr[0], q0=qr[1], q=qr[2:].copy(),
                            dx=wheel_radius * vr[0], dq0=vr[1], dq=vr[2:].copy())  # fmt: skip

    def planar_names(self) -> list[str]:
        """The planar names in :meth:`planar_dict` order (:func:`planar_names`)."""
        return planar_names(self.n_arm)

    def planar_dict(self) -> dict[str, float]:
        """The planar view by the names of docs/conventions.md §6: x, theta_w, q0, q1..,
        dx, dq0, dq1.. (the planar log's state columns)."""
        out = {"x": self.x, "theta_w": self.theta_w, "q0": self.q0}
        out.update({f"q{i}": float(v) for i, v in enumerate(self.q, start=1)})
        out.update({"dx": self.dx, "dq0": self.dq0})
        out.update({f"dq{i}": float(v) for i, v in enumerate(self.dq, start=1)})
        return out

    @staticmethod
    def from_planar_dict(values: dict[str, float], n_arm: int, wheel_radius: float) -> State:
        """The planar state of ``{planar name: value}``; missing names are 0, except that
        ``theta_w`` defaults to ``x / R`` (and ``x`` to ``R theta_w``), so the state rolls.

        Raises:
            TwmmInputError: an unknown name (the message lists the allowed ones).
        """
        allowed = planar_names(n_arm)
        unknown = sorted(set(values) - set(allowed))
        if unknown:
            raise TwmmInputError(f"unknown state name(s) {unknown}; allowed: {allowed}")
        x, th = values.get("x"), values.get("theta_w")
        if x is None and th is None:
            x = th = 0.0
        elif x is None:
            x = wheel_radius * as_scalar("theta_w", th)
        elif th is None:
            th = as_scalar("x", x) / wheel_radius
        get = values.get
        return State.planar(x=x, theta_w=th, q0=get("q0", 0.0),
                            q=[get(f"q{i}", 0.0) for i in range(1, n_arm + 1)],
                            dx=get("dx", 0.0), dq0=get("dq0", 0.0),
                            dq=[get(f"dq{i}", 0.0) for i in range(1, n_arm + 1)])  # fmt: skip

    def off_sagittal(self) -> str | None:
        """The first field that takes this state out of the planar view (``"y"``, ``"psi"``
        or ``"dpsi"`` not 0, ``"theta_l"`` not ``theta_r``), with its value; None for a state
        driving straight in the x-z plane."""
        for name in ("y", "psi", "dpsi"):
            if getattr(self, name) != 0.0:
                return f"{name} = {getattr(self, name)!r} (must be 0)"
        if self.theta_l != self.theta_r:
            return f"theta_l = {self.theta_l!r} (must equal theta_r = {self.theta_r!r})"
        return None


def planar_names(n_arm: int) -> list[str]:
    """The planar state's names (docs/conventions.md §6) for ``n_arm`` arm joints: x,
    theta_w, q0, q1.., dx, dq0, dq1.."""
    q = [f"q{i}" for i in range(1, n_arm + 1)]
    return ["x", "theta_w", "q0", *q, "dx", "dq0", *(f"d{n}" for n in q)]
