"""A waypoint follower for the base: a path of points on the ground turned into the speed
and yaw-rate commands (v, w) of the velocity mode, each tick, from the measured base pose.

The law is a line of sight to the current waypoint:

- **heading**: w = k_heading * (bearing to the waypoint - heading), wrapped to [-pi, pi) and
  limited to ``max_yaw_rate``;
- **speed profile**: the least of ``speed`` and the speed from which the base can still brake
  at ``decel`` to the waypoint's corner speed, sqrt(v_c^2 + 2 decel d) at the distance d; it
  is kept in full up to a heading error of 60 deg and cut to 0 at 90 deg (2 cos(error),
  clipped). The corner speed of an inner waypoint is ``speed`` times cos(turn angle) there (at
  least ``min_corner`` of it): the base slows for the turn it takes. At the last waypoint the
  speed is also at most ``k_stop`` times the distance along the heading (negative past it);
- a waypoint is passed when the base is within ``pass_radius`` of it; within ``hold_radius``
  of the last one the yaw rate follows the arc through the point tangent to the heading (pure
  pursuit: w = v 2 sin(error) / d, so it turns only as it moves and a base beside the point
  still steers onto it), instead of chasing the bearing, and within ``stop_radius`` the
  commands go to 0 and stay there (:attr:`WaypointFollower.done`);
- the speed command is jerk limited: its acceleration moves towards k_speed (profile - v),
  within +-``accel``, by at most ``jerk``; the yaw rate by at most ``yaw_accel``. A balancing
  base leans with the speed command's acceleration (about atan(a / g), more while the
  velocity loop catches up), so a smooth command keeps the pitch near equilibrium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control.yaw import wrap_angle
from ..errors import TwmmInputError
from ..validation import non_negative, positive_fields

__all__ = ["WaypointFollower", "WaypointGains", "closest_approach"]

#: the most waypoints of one path
MAX_WAYPOINTS = 1000


@dataclass(frozen=True)
class WaypointGains:
    """Parameters of the :class:`WaypointFollower` (module docstring).

    Attributes:
        speed [m/s]: the cruise speed.
        accel [m/s^2]: the speed command's largest acceleration. jerk [m/s^3]: how fast
            that acceleration may change. k_speed [1/s]: the acceleration asked per m/s of
            the speed's gap to the profile.
        decel [m/s^2]: the braking the speed profile plans with (below ``accel``: margin
            for the base's lag).
        max_yaw_rate [rad/s], yaw_accel [rad/s^2]: the yaw-rate command's limit and rate
            limit. k_heading [1/s]: the heading gain.
        k_stop [1/s]: the speed per metre to the last waypoint.
        pass_radius [m]: an inner waypoint is passed within it.
        stop_radius [m]: within it of the last waypoint the commands go to 0 and stay there
            (the velocity loop holds the base where it is).
        hold_radius [m]: within it of the last waypoint the yaw rate follows the arc
            through the point (w = v 2 sin(error) / d) instead of the bearing.
        min_corner: the least corner speed, a share of ``speed``.
    """

    speed: float = 0.3
    accel: float = 0.15
    jerk: float = 0.2
    k_speed: float = 2.0
    decel: float = 0.075
    max_yaw_rate: float = 0.8
    yaw_accel: float = 1.5
    k_heading: float = 2.0
    k_stop: float = 0.4
    pass_radius: float = 0.05
    stop_radius: float = 0.01
    hold_radius: float = 0.15
    min_corner: float = 0.25

    def __post_init__(self) -> None:
        positive_fields(self, "speed", "accel", "jerk", "k_speed", "decel", "max_yaw_rate",
                        "yaw_accel", "k_heading", "k_stop", "pass_radius", "stop_radius",
                        "hold_radius")  # fmt: skip
        non_negative("min_corner", self.min_corner)
        if self.min_corner > 1.0:
            raise TwmmInputError(f"min_corner: must be in [0, 1], got {self.min_corner}")


def _points(points) -> np.ndarray:
    """The waypoints as an N x 2 array, or an error naming ``points``."""
    try:
        p = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TwmmInputError(f"points: expected [[x, y], ...] in metres, got {points!r}") from exc
    if p.ndim != 2 or p.shape[1] != 2 or not 1 <= p.shape[0] <= MAX_WAYPOINTS:
        raise TwmmInputError(
            f"points: expected 1 to {MAX_WAYPOINTS} points [[x, y], ...], got shape {p.shape}"
        )
    if not np.all(np.isfinite(p)):
        raise TwmmInputError(f"points: must be finite, got {p.tolist()}")
    return p


def _facing(err: float) -> float:
    """The share of the speed kept at a heading error ``err`` [rad]: 1 up to 60 deg, then
    down to 0 at 90 deg (2 cos(err), clipped to [0, 1])."""
    return max(0.0, min(1.0, 2.0 * math.cos(err)))


class WaypointFollower:
    """Drive the base through ``points`` and stop on the last one (module docstring).

    Args:
        points: the waypoints [[x, y], ...] in the world frame [m], in driving order.
        dt: the tick [s] (the rate limits' step).
        gains: parameters (default :class:`WaypointGains`).

    Raises:
        TwmmInputError: naming ``points``, ``dt`` or a gain.
    """

    def __init__(self, points, dt: float, gains: WaypointGains | None = None):
        self.points = _points(points)
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
            raise TwmmInputError(f"dt: must be a number > 0 [s], got {dt!r}")
        self.dt = float(dt)
        self.gains = gains or WaypointGains()
        self.corner = self._corner_speeds()
        self.reset()

    def _corner_speed(self, before: np.ndarray, i: int) -> float:
        """The speed [m/s] to pass waypoint ``i`` at, coming from the point ``before`` [m]:
        ``speed`` cos(turn) (at least ``min_corner`` of it); 0 at the last."""
        g, p = self.gains, self.points
        if i == len(p) - 1:
            return 0.0
        a, b = p[i] - before, p[i + 1] - p[i]
        turn = abs(wrap_angle(math.atan2(b[1], b[0]) - math.atan2(a[1], a[0])))
        return g.speed * max(g.min_corner, math.cos(turn))

    def _corner_speeds(self) -> np.ndarray:
        """Each waypoint's corner speed [m/s]; the first one's is set at the first update,
        from where the base then is."""
        p = self.points
        return np.array([0.0] + [self._corner_speed(p[i - 1], i) for i in range(1, len(p))])

    def reset(self, v: float = 0.0, w: float = 0.0) -> None:
        """Start again at the first waypoint, the commands at ``v`` [m/s] and ``w`` [rad/s]
        (the base's current speed and yaw rate)."""
        self.index = 0
        self.v = float(v)
        self.a = 0.0
        self.w = float(w)
        self.distance = math.inf
        self._started = False  # the first waypoint's corner speed is not known yet
        self.done = False  # reached the last waypoint: the commands go to 0 and stay there

    def update(self, x: float, y: float, psi: float) -> tuple[float, float]:
        """The commands of this tick from the base pose.

        Args:
            x, y: the base's position in the world frame [m]; psi: its heading [rad].

        Returns:
            (v [m/s], w [rad/s]): the speed and yaw-rate commands, rate limited.
        """
        g, p = self.gains, self.points
        last = len(p) - 1
        if not self._started:
            self.corner[0] = self._corner_speed(np.array([x, y]), 0)
            self._started = True
        dx, dy = p[self.index, 0] - x, p[self.index, 1] - y
        d = math.hypot(dx, dy)
        while self.index < last and d < g.pass_radius:  # passed: on to the next
            self.index += 1
            dx, dy = p[self.index, 0] - x, p[self.index, 1] - y
            d = math.hypot(dx, dy)
        self.distance = d
        if self.index == last and d < g.stop_radius:
            self.done = True
        if self.done:
            return self._limited(0.0, 0.0)
        err = wrap_angle(math.atan2(dy, dx) - psi) if d > 0.0 else 0.0
        v_corner = self.corner[self.index]
        v_des = min(g.speed, math.sqrt(v_corner * v_corner + 2.0 * g.decel * d))
        if self.index == last:
            along = d * math.cos(err)  # < 0: past it, back up
            v_des = math.copysign(min(v_des, g.k_stop * abs(along)), along)
            if d < g.hold_radius:  # the arc through the point (pure pursuit), w = v kappa
                w_des = self.v * 2.0 * math.sin(err) / max(d, g.stop_radius)
            else:
                w_des = g.k_heading * err
                v_des *= _facing(err)
        else:
            v_des *= _facing(err)
            w_des = g.k_heading * err
        return self._limited(v_des, max(-g.max_yaw_rate, min(g.max_yaw_rate, w_des)))

    def _limited(self, v_des: float, w_des: float) -> tuple[float, float]:
        """The commands moved towards (v_des [m/s], w_des [rad/s]): the speed's acceleration
        towards k_speed (v_des - v) within +-accel, changing at most ``jerk``; the yaw rate
        within ``yaw_accel``."""
        g, dt = self.gains, self.dt
        a_des = max(-g.accel, min(g.accel, g.k_speed * (v_des - self.v)))
        dj = g.jerk * dt
        self.a += max(-dj, min(dj, a_des - self.a))
        self.v += self.a * dt
        dw = g.yaw_accel * dt
        self.w += max(-dw, min(dw, w_des - self.w))
        return self.v, self.w


def closest_approach(points, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Each waypoint's least distance [m] to the path (x, y) [m] (arrays of the samples)."""
    p = _points(points)
    out = np.full(len(p), math.inf)
    for i, (px, py) in enumerate(p):
        if len(x):
            out[i] = float(np.min(np.hypot(np.asarray(x) - px, np.asarray(y) - py)))
    return out
