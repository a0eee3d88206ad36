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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.validation import as_scalar, positive

__all__ = ["SpeedEstimator", "TractionConfig"]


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
