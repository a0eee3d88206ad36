"""Traction: the base speed as a real robot can know it, with a wheel that may slip.

On a real robot the base speed comes from the wheel encoders, ``v_enc = R (dtheta_r +
dtheta_l) / 2``, which reads the rim's speed: when a wheel slips, faster than the base moves.
Fed to the velocity loop, that error lowers the pitch command, the balancer adds wheel torque
and the wheel slips more. :class:`SpeedEstimator` is the controller's side of it: a
complementary filter of the body's forward acceleration (an accelerometer, gravity removed)
integrated over a tick and the encoder speed, blended in with the time constant ``blend``, and
slip detection: when the encoder speed and the integrated acceleration part by more than
``slip_speed``, the encoders are not trusted (the estimate runs on the acceleration alone)
until they agree again for ``grip_time``. The controller reads :attr:`SpeedEstimator.v`
instead of the encoder speed; :attr:`SpeedEstimator.slipping` says when it ignores them.

:class:`TractionLimit` is the controller's other side of it: each wheel's torque capped by what
the floor can transmit, ``|tau| <= mu_est N_est R``, with ``mu_est`` a setting (the floor's
friction as the user knows it) and ``N_est`` the wheel's normal force by the quasi-static model
of :mod:`twmm_wbc.control.lateral` (the weight, split between the wheels by the CoM's lateral offset
and the centripetal load ``v w`` at the CoM's height). A torque above the cap does not push the
base harder, it spins the wheel up; but its reaction still turns the body, which is what
catches a balancing robot, so the cap takes authority the balance uses (docs/mujoco.md,
"Traction", shows it on MuJoCo ice): the controller has it off by default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from twmm_wbc.control.lateral import com_height
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.validation import as_scalar, positive

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

__all__ = ["SpeedEstimator", "TractionConfig", "TractionLimit"]


@dataclass(frozen=True)
class TractionConfig:
    """The speed estimator's settings.

    Attributes:
        blend: the complementary filter's time constant [s]: how slowly the encoder speed
            corrects the integrated acceleration (larger: trusts the accelerometer longer).
        slip_speed: the disagreement [m/s] between the encoder speed and the prediction that
            says a wheel slips; None: no slip detection (the plain complementary filter).
        grip_time: how long [s] the two must agree again before the encoders are trusted.
    """

    blend: float = 0.2
    slip_speed: float | None = 0.05
    grip_time: float = 0.05

    def check(self) -> TractionConfig:
        """These settings, checked.

        Raises:
            TwmmInputError: a field that is not a positive number (named).
        """
        positive("blend", self.blend)
        if self.slip_speed is not None:
            positive("slip_speed", self.slip_speed)
        if not (math.isfinite(self.grip_time) and self.grip_time >= 0.0):
            raise TwmmInputError(f"grip_time: must be a number >= 0 [s], got {self.grip_time!r}")
        return self


class SpeedEstimator:
    """The base's forward speed from the encoders and an accelerometer, not trusting a
    slipping wheel (see the module's text).

    Args:
        dt: the tick [s]. config: the settings (:class:`TractionConfig`).

    Raises:
        TwmmInputError: a bad ``dt`` or setting (named).
    """

    def __init__(self, dt: float, config: TractionConfig = TractionConfig()):
        self.dt = positive("dt", dt)
        self.config = config.check()
        self._k = min(1.0, self.dt / config.blend)
        self.reset(0.0)

    def reset(self, v: float) -> None:
        """Start from the speed ``v`` [m/s] (known, e.g. at rest), the wheels gripping."""
        self.v = as_scalar("v", v)
        self.slipping = False
        self.residual = 0.0
        self._agree = 0.0
        self.slip_ticks = 0

    def update(self, v_enc: float, accel: float) -> float:
        """One tick: the new estimate [m/s].

        Args:
            v_enc: the encoder speed [m/s] of this tick.
            accel: the body's forward acceleration [m/s^2] over the tick (gravity removed).

        Returns:
            The speed estimate :attr:`v` [m/s].
        """
        cfg = self.config
        predicted = self.v + accel * self.dt
        self.residual = v_enc - predicted
        if cfg.slip_speed is not None:
            if abs(self.residual) > cfg.slip_speed:
                self.slipping, self._agree = True, 0.0
            elif self.slipping:
                self._agree += self.dt
                self.slipping = self._agree < cfg.grip_time - 1e-12
        self.slip_ticks += int(self.slipping)
        self.v = predicted if self.slipping else predicted + self._k * self.residual
        return self.v


class TractionLimit:
    """Each wheel's torque capped at ``mu N_est R`` (see the module's text).

    Args:
        robot: the controller's model (a :class:`~twmm_wbc.robot.robot.Robot`; its
            masses are read each tick, so a payload estimate written into it counts).
        mu: the floor's friction coefficient the controller assumes [N/N].
        body_com: the body's CoM (x, z) in its frame [m].

    Raises:
        TwmmInputError: ``mu`` not a number > 0 (named ``traction_mu``).
    """

    def __init__(self, robot, mu: float, body_com: tuple[float, float]):
        self.mu = positive("traction_mu", mu)
        self.robot = robot
        self._body_com = body_com
        self.reset()

    def reset(self) -> None:
        """Forget the last tick (both wheels at half the weight, nothing limited)."""
        r = self.robot
        self.n_r = self.n_l = 0.5 * r.total_mass * r.gravity
        #: how many wheels the cap limited at the last tick (0, 1 or 2)
        self.limited = 0
        #: the ticks at which it limited a wheel, since the reset
        self.limited_ticks = 0

    def normal_forces(self, q0: float, y_arm: float, z_arm: float,
                      a_lat: float) -> tuple[float, float]:  # fmt: skip
        """The wheels' quasi-static normal forces (N_r, N_l) [N], each >= 0.

        Args:
            q0: the pitch [rad]. y_arm, z_arm: the arm CoG's y, z in the vehicle frame [m].
            a_lat: the centripetal acceleration ``v w`` [m/s^2] (> 0 towards +y, a left turn).

        Returns:
            ``m g / 2 -+ m (g y_c - a_lat H) / W``: the right wheel's, the left wheel's.
        """
        r = self.robot
        m, g = r.total_mass, r.gravity
        cx, cz = self._body_com
        H, y_c = com_height(r.R, r.body_mass, cx, cz, r.arm_mass, m, q0, y_arm, z_arm)
        shift = m * (g * y_c - a_lat * H) / r.W
        return max(0.0, 0.5 * m * g - shift), max(0.0, 0.5 * m * g + shift)

    def limit(
        self, tau_r: float, tau_l: float, q0: float, y_arm: float, z_arm: float, v: float, w: float
    ) -> tuple[float, float]:
        """The wheel torques [N m] capped at ``mu N R`` each, at the measured pitch q0 [rad],
        arm CoG (y_arm, z_arm) [m], speed v [m/s] and yaw rate w [rad/s]; :attr:`limited`
        says how many it changed."""
        self.n_r, self.n_l = self.normal_forces(q0, y_arm, z_arm, v * w)
        cap_r = self.mu * self.n_r * self.robot.R
        cap_l = self.mu * self.n_l * self.robot.R
        out_r = min(cap_r, max(-cap_r, tau_r))
        out_l = min(cap_l, max(-cap_l, tau_l))
        self.limited = int(out_r != tau_r) + int(out_l != tau_l)
        self.limited_ticks += self.limited > 0
        return out_r, out_l

    #: :meth:`log`'s entries, in its order
    log_names = ("traction_limited", "n_est_r", "n_est_l")

    def log(self) -> dict[str, float]:
        """The last tick's wheels limited and normal-force estimates [N]."""
        return {"traction_limited": float(self.limited), "n_est_r": self.n_r,
                "n_est_l": self.n_l}  # fmt: skip

    def log_into(self, out: np.ndarray | list[float], start: int = 0) -> None:
        """:meth:`log`'s values into ``out[start:start + 3]`` (an array or a list)."""
        out[start : start + 3] = (float(self.limited), self.n_r, self.n_l)
