"""Balance layer: backstepping with sliding mode on the VDIP (section 3.1, eq. 14-36, 44).

Error variables: z1 = q0 - q0_cmd (eq. 14), xi = integral of z1 (eq. 16), virtual control
alpha = -lambda xi - c1 z1 + dq0_cmd (eq. 21) and sliding surface sigma = dq0 - alpha (eq. 27).
With the pitch model q0_ddot = gamma - beta qw_ddot - eta (eq. 32), the wheel acceleration

    qw_ddot = (gamma + c2 sigma + K sat(sigma / phi) + (1 + lambda) z1 + c1 z1_dot
               - q0_ddot_cmd - eta) / beta                                      (eq. 36, 44)

makes V2 = (lambda xi^2 + z1^2 + sigma^2) / 2 decrease (eq. 37).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..compiled.jit import kernel
from ..compiled.packed import KeptArrays, kept_arrays
from ..validation import positive, positive_fields
from .interfaces import Balancer
from .registry import register_balancer


@dataclass(frozen=True)
class BalanceGains:
    """Backstepping / sliding-mode design parameters (Table 4).

    Attributes:
        lam: lambda, integral weight of V1 [1/s^2].
        c1: first-step gain [1/s].
        c2: second-step gain [1/s].
        K: switching gain [rad/s^2].
        phi: boundary-layer thickness of sat() [rad/s].
    """

    lam: float = 40.0
    c1: float = 7.0
    c2: float = 20.0
    K: float = 1.0
    phi: float = 0.6

    def __post_init__(self) -> None:
        positive_fields(self, "lam", "c1", "c2", "K", "phi")

    def packed(self) -> np.ndarray:
        """The gains as the array (lam, c1, c2, K, phi) the compiled law reads."""
        return np.array([self.lam, self.c1, self.c2, self.K, self.phi])


@kernel
def sat(x):
    """Saturation of eq. 44: x inside [-1, 1], its sign outside."""
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


@kernel(inline=True)
def backstepping_law(gains, dt, state, q0, dq0, ref, model):
    """Wheel angular acceleration reference [rad/s^2] (eq. 14-36 with sat of eq. 44).

    Args:
        gains: (lam, c1, c2, K, phi), see :class:`BalanceGains`; dt: sample time [s].
        state: (xi, z1, sigma, V2), updated in place: the integral xi (rectangle rule) and the
            diagnostics of this tick.
        q0 [rad], dq0 [rad/s]: measured pitch and rate.
        ref: (q0_cmd [rad], dq0_cmd [rad/s], ddq0_cmd [rad/s^2]).
        model: (gamma [1/s^2], beta [-], eta [1/s^2]) of eq. 32.
    """
    lam, c1, c2, K, phi = gains[0], gains[1], gains[2], gains[3], gains[4]
    z1 = q0 - ref[0]  # eq. 14
    dz1 = dq0 - ref[1]  # eq. 15
    xi = state[0] + z1 * dt  # eq. 16
    alpha = -lam * xi - c1 * z1 + ref[1]  # eq. 21
    sigma = dq0 - alpha  # eq. 27
    u = (model[0] + c2 * sigma + K * sat(sigma / phi) + (1.0 + lam) * z1 + c1 * dz1 - ref[2]
         - model[2]) / model[1]  # eq. 36, 44  # fmt: skip
    state[0] = xi
    state[1] = z1
    state[2] = sigma
    state[3] = 0.5 * (lam * xi * xi + z1 * z1 + sigma * sigma)  # eq. 28
    return u


@register_balancer("backstepping")
class BacksteppingBalancer(KeptArrays, Balancer):
    """The paper's balancer: backstepping with sliding mode on the pitch (eq. 14-36, 44).

    Args:
        gains: design parameters; dt: sample time [s] (integrates xi).
    """

    name = "backstepping"
    #: the arrays a compiled tick keeps in its buffer
    # (:class:`~twmm_wbc.compiled.packed.KeptArrays`)
    KEPT = kept_arrays(gains="_gains", state="state")

    def __init__(self, gains: BalanceGains | None = None, dt: float = 1e-3):
        self.gains = gains or BalanceGains()
        self._gains = self.gains.packed()
        self.dt = positive("dt", dt)
        #: (xi, z1, sigma, V2), updated in place by the compiled law
        self.state = np.zeros(4)

    @classmethod
    def from_config(cls, robot, config) -> BacksteppingBalancer:
        return cls(config.balance, config.dt)

    def reset(self, terms=None, meas=None) -> None:
        """Clear the integral state."""
        self.state[:] = 0.0

    def bumpless_start(self, model: np.ndarray) -> None:
        """Start the integral xi (eq. 16) where eq. 36 asks no wheel acceleration at rest on
        the reference: with z1 = dz1 = 0 and sigma = lambda xi, eq. 36 is zero for
        c2 lambda xi + K sat(lambda xi / phi) = -(gamma - eta), so (gamma - eta) there is the
        pitch model's error and not a kick (the VDIP puts the body's mass at the arm's mount,
        l0, which for the mounted arms is twice the body CoM's height)."""
        g = self.gains
        g0 = model[0] - model[2]
        xi = -g0 / (g.lam * (g.c2 + g.K / g.phi))
        if abs(g.lam * xi) > g.phi:
            xi = (-g0 - math.copysign(g.K, -g0)) / (g.c2 * g.lam)
        self.xi = xi

    @property
    def xi(self) -> float:
        """Integral of the pitch error [rad s] (eq. 16)."""
        return float(self.state[0])

    @xi.setter
    def xi(self, value: float) -> None:
        self.state[0] = value

    @property
    def z1(self) -> float:
        """Pitch error of the last tick [rad] (eq. 14)."""
        return float(self.state[1])

    @property
    def sigma(self) -> float:
        """Sliding variable of the last tick [rad/s] (eq. 27)."""
        return float(self.state[2])

    @property
    def V2(self) -> float:
        """Lyapunov function of the last tick (eq. 28)."""
        return float(self.state[3])

    def wheel_acceleration(self, q0: float, dq0: float, ref: np.ndarray,
                           model: np.ndarray) -> float:  # fmt: skip
        """Wheel angular acceleration reference [rad/s^2] (eq. 36 with sat of eq. 44)."""
        return backstepping_law(self._gains, self.dt, self.state, q0, dq0, ref, model)

    def log(self) -> dict[str, float]:
        """Diagnostics of the last tick."""
        return {"z1": self.z1, "sigma": self.sigma, "V2": self.V2, "xi": self.xi}
