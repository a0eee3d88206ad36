"""Lateral balance while turning: both wheels keep a normal-force margin (issue 13, item 3).

Quasi-statically, in the vehicle frame turning at w with forward speed v, the robot's weight
and the centrifugal load m a (a = v w, towards the turn's centre) at the total CoM's height H
above the ground and lateral offset y_c split the normal forces as

    N_l - N_r = 2 m (g y_c - a H) / W,    N_r + N_l = m g,

so the inner wheel's share of its static value m g / 2 is ``ratio = 1 + 2 (g y_c s - |a| H) /
(g W)`` with s the turn's side (+1 left). Leaning the arm's CoG into the turn (y_c s > 0) keeps
both equal: the lean ``y_c = a H / g`` of the total CoM, i.e. the arm's CoG moved by
``m a H / (g m_arm)``, within ``y_range`` of its held value. When the largest lean cannot keep
``min_ratio``, the planner's w is limited to ``a_max / |v|`` with

    a_max = (g y_max + (1 - min_ratio) g W / 2) / H.

The wheels' gyroscopic roll torque and the arm's own lateral acceleration are left out (small
at these rates; the plant's exact ground forces show what is left).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..compiled.jit import kernel
from ..compiled.packed import KeptArrays, kept_arrays, state_field
from ..validation import non_negative, positive_fields

#: Indices of the margin's state array (:attr:`LateralMargin.state`): the margin ratio, the
#: lean filter's lean [m] and rate [m/s], the lean command's acceleration [m/s^2], the y
#: command [m], the w limit [rad/s] and the held y [m].
RATIO, Y_LEAN, DY_CMD, DDY_CMD, Y_CMD, W_MAX, Y_HOLD = range(7)
#: Indices of the margin's parameter array (:attr:`LateralMargin.params`).
P_R, P_GRAV, P_W, P_CX, P_CZ, P_Y_RANGE, P_OMEGA, P_DT, P_MIN_RATIO, P_LIMIT_W, P_CAN_LEAN = range(
    11
)


@dataclass(frozen=True)
class LateralGains:
    """Settings of the lateral margin.

    Attributes:
        min_ratio: the inner wheel's normal force kept, as a share of its static value.
        y_range [m]: how far the arm's CoG may lean sideways from its held y (3-row tasks).
        omega [rad/s]: bandwidth of the lean command's critically damped filter.
        limit_w: limit the planner's w when no lean keeps the margin.
    """

    min_ratio: float = 0.5
    y_range: float = 0.08
    omega: float = 8.0
    limit_w: bool = True

    def __post_init__(self) -> None:
        positive_fields(self, "min_ratio", "omega")
        non_negative("y_range", self.y_range)


@kernel
def com_height(R, body_mass, cx, cz, arm_mass, total_mass, q0, y_arm, z_arm):
    """The total CoM's height above the ground [m] and lateral offset [m] from the body's
    CoM (cx, cz) in its frame at pitch q0 [rad] and the arm CoG's (y, z) [m]."""
    z_body = -cx * math.sin(q0) + cz * math.cos(q0)
    H = R + (body_mass * z_body + arm_mass * z_arm) / total_mass
    return H, arm_mass * y_arm / total_mass


@kernel
def lateral_tick(R, grav, W, body_mass, cx, cz, arm_mass, m, q0, y_arm, z_arm, v, w_ref,
                 can_lean, y_range, omega, dt, min_ratio, limit_w, y_lean, dy, w_max):  # fmt: skip
    """One tick of the margin (module docstring) from the lean filter's state (y_lean [m],
    its rate dy [m/s]) and the last w limit [rad/s]. Returns (ratio, y_lean, dy, ddy,
    w_max)."""
    H, y = com_height(R, body_mass, cx, cz, arm_mass, m, q0, y_arm, z_arm)
    a = v * w_ref  # centripetal acceleration towards +y for a left turn [m/s^2]
    ratio = 1.0 - 2.0 * abs(grav * y - a * H) / (grav * W)
    ddy = 0.0
    if not can_lean:
        y_range = 0.0
    else:
        lean = max(-y_range, min(y_range, m * a * H / (grav * arm_mass)))
        # a critically damped filter: the lean with its rate and acceleration, which the CoG
        # task takes as feed-forward
        ddy = omega * omega * (lean - y_lean) - 2.0 * omega * dy
        dy += ddy * dt
        y_lean += dy * dt
    if limit_w:
        y_max = arm_mass * y_range / m  # the total CoM's largest lean [m]
        a_max = (grav * y_max + (1.0 - min_ratio) * grav * W / 2.0) / H
        w_max = a_max / max(abs(v), 1e-6)
    return ratio, y_lean, dy, ddy, w_max


@kernel(inline=True)
def lateral_update(p, st, body_mass, arm_mass, total_mass, q0, y_arm, z_arm, v, w_ref):
    """:func:`lateral_tick` on the margin's parameters ``p`` and state ``st`` (in place), at
    the masses [kg], pitch q0 [rad], arm CoG (y, z) [m], speed v [m/s] and yaw rate
    reference w_ref [rad/s]. Returns the w limit [rad/s]."""
    can_lean = p[P_CAN_LEAN] != 0.0
    ratio, y_lean, dy, ddy, w_max = lateral_tick(
        p[P_R], p[P_GRAV], p[P_W], body_mass, p[P_CX], p[P_CZ], arm_mass, total_mass, q0, y_arm,
        z_arm, v, w_ref, can_lean, p[P_Y_RANGE], p[P_OMEGA], p[P_DT], p[P_MIN_RATIO],
        p[P_LIMIT_W] != 0.0, st[Y_LEAN], st[DY_CMD], st[W_MAX])  # fmt: skip
    st[RATIO] = ratio
    st[Y_LEAN] = y_lean
    st[W_MAX] = w_max
    if can_lean:
        st[DY_CMD] = dy
        st[DDY_CMD] = ddy
        st[Y_CMD] = st[Y_HOLD] + y_lean
    return w_max


class LateralMargin(KeptArrays):
    """The lean command and the yaw-rate limit of the module docstring.

    Args:
        robot: the :class:`~twmm_wbc.robot.robot.Robot`; gains: settings.
    """

    #: the arrays a compiled tick keeps in its buffer
    # (:class:`~twmm_wbc.compiled.packed.KeptArrays`)
    KEPT = kept_arrays(params="params", state="state")

    def __init__(self, robot, gains: LateralGains, dt: float = 1e-3):
        self.gains = gains
        self.dt = dt
        self.robot = robot
        lever = robot.model.inertias[robot.pitch_id].lever
        self._body = (float(lever[0]), float(lever[2]))
        #: the tick's state (indices :data:`RATIO` ... :data:`Y_HOLD`), updated in place
        self.state = np.zeros(7)
        #: the parameters the compiled tick reads (indices :data:`P_R` ... :data:`P_CAN_LEAN`)
        self.params = np.array([robot.R, robot.gravity, robot.W, self._body[0], self._body[1],
                                gains.y_range, gains.omega, dt, gains.min_ratio,
                                float(gains.limit_w), 0.0])  # fmt: skip
        self.ratio = 1.0
        self.w_max = math.inf

    y_hold = state_field(Y_HOLD, "The arm CoG's y the lean is about [m].")
    y_cog_cmd = state_field(Y_CMD, "The arm CoG's y command [m].")
    dy_cog_cmd = state_field(DY_CMD, "Its rate [m/s].")
    ddy_cog_cmd = state_field(DDY_CMD, "Its acceleration [m/s^2].")
    ratio = state_field(RATIO, "The inner wheel's normal force over its static value.")
    w_max = state_field(W_MAX, "The yaw-rate limit [rad/s].")
    _y_lean = state_field(Y_LEAN, "The lean filter's lean [m].")

    @property
    def can_lean(self) -> bool:
        """Whether the task moves the CoG's y (set by :meth:`reset`)."""
        return self.params[P_CAN_LEAN] != 0.0

    @can_lean.setter
    def can_lean(self, value: bool) -> None:
        self.params[P_CAN_LEAN] = float(bool(value))

    def reset(self, cog, can_lean: bool = False, q0: float = 0.0, v: float = 0.0,
              w: float = 0.0) -> None:  # fmt: skip
        """Start at the arm CoG ``cog``, pitch q0 [rad], speed v [m/s] and yaw rate w
        [rad/s]; ``can_lean``: the task moves y. A robot already turning is taken to be
        leaning as the margin asks: the held y is the measured one less that lean."""
        self.can_lean = can_lean
        self._y_lean = self._lean(cog, q0, v * w) if can_lean else 0.0
        self.y_hold = float(cog.pos[1]) - self._y_lean
        self.y_cog_cmd = self.y_hold + self._y_lean
        self.dy_cog_cmd = self.ddy_cog_cmd = 0.0
        self.ratio = 1.0
        self.w_max = math.inf

    def _lean(self, cog, q0: float, a: float) -> float:
        """The arm CoG's lean [m] that evens the normal forces at the centripetal
        acceleration a [m/s^2], within ``y_range``."""
        r = self.robot
        m, H, _ = self._com(cog, q0)
        lean = m * a * H / (r.gravity * r.arm_mass)
        return max(-self.gains.y_range, min(self.gains.y_range, lean))

    def _com(self, cog, q0: float) -> tuple[float, float, float]:
        """Total mass [kg], CoM height above the ground [m] and lateral offset [m]."""
        r = self.robot
        cx, cz = self._body
        pos = cog.pos
        m = r.total_mass
        H, y = com_height(r.R, r.body_mass, cx, cz, r.arm_mass, m, float(q0), float(pos[1]),
                          float(pos[2]))  # fmt: skip
        return m, H, y

    def update(self, cog, q0: float, v: float, w_ref: float) -> float:
        """One tick at the arm CoG ``cog``, pitch q0 [rad], speed v [m/s] and the heading
        loop's yaw rate reference w_ref [rad/s]: the lean command (:attr:`y_cog_cmd` with
        :attr:`dy_cog_cmd`, :attr:`ddy_cog_cmd`), the
        margin of this tick (:attr:`ratio`, at the measured CoG) and the returned w limit
        [rad/s]."""
        r = self.robot
        pos = cog.pos
        return lateral_update(self.params, self.state, r.body_mass, r.arm_mass, r.total_mass,
                              float(q0), float(pos[1]), float(pos[2]), float(v),
                              float(w_ref))  # fmt: skip

    #: :meth:`log`'s entries, in its order
    log_names = ("margin", "w_max", "y_lean")

    def _log_values(self) -> tuple[float, float, float]:
        """The values of :attr:`log_names` of the last tick."""
        return float(self.ratio), float(min(self.w_max, 1e6)), float(self._y_lean)

    def log(self) -> dict[str, float]:
        """The margin (inner wheel's N over its static value) and the w limit."""
        return dict(zip(self.log_names, self._log_values(), strict=True))

    def log_into(self, out: np.ndarray | list[float], start: int = 0) -> None:
        """:meth:`log`'s values into ``out[start:start + 3]`` (an array or a list)."""
        out[start : start + 3] = self._log_values()


__all__ = ["LateralGains", "LateralMargin"]
