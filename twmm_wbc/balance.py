"""Balance layer: backstepping with sliding mode on the VDIP (section 3.1, eq. 14-36, 44).

Error variables: z1 = q0 - q0_cmd (eq. 14), xi = integral of z1 (eq. 16), virtual control
alpha = -lambda xi - c1 z1 + dq0_cmd (eq. 21) and sliding surface sigma = dq0 - alpha (eq. 27).
With the pitch model q0_ddot = gamma - beta qw_ddot - eta (eq. 32), the wheel acceleration

    qw_ddot = (gamma + c2 sigma + K sat(sigma / phi) + (1 + lambda) z1 + c1 z1_dot
               - q0_ddot_cmd - eta) / beta                                      (eq. 36, 44)

makes V2 = (lambda xi^2 + z1^2 + sigma^2) / 2 decrease (eq. 37).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .jit import kernel
from .validation import one_of, positive, positive_fields

COUPLINGS = ("vdip", "model")


@dataclass(frozen=True)
class BalanceGains:
    """Backstepping / sliding-mode design parameters (Table 4).

    Attributes:
        lam: lambda, integral weight of V1 [1/s^2].
        c1: first-step gain [1/s].
        c2: second-step gain [1/s].
        K: switching gain [rad/s^2].
        phi: boundary-layer thickness of sat() [rad/s].
        coupling: where (gamma, beta, eta) come from: ``"vdip"`` = the paper's VDIP formulas
            (eq. 33-35), ``"model"`` = the exact whole-body coupling from the Pinocchio model
            (the motor's reaction on the body and the wheels' inertia included).
    """

    lam: float = 40.0
    c1: float = 7.0
    c2: float = 20.0
    K: float = 1.0
    phi: float = 0.6
    coupling: str = "vdip"

    def __post_init__(self) -> None:
        positive_fields(self, "lam", "c1", "c2", "K", "phi")
        one_of("coupling", self.coupling, COUPLINGS)


@dataclass
class PitchModel:
    """The pitch dynamics q0_ddot = gamma - beta qw_ddot - eta of one tick (eq. 32).

    Attributes:
        gamma [1/s^2], beta [-], eta [1/s^2].
    """

    gamma: float
    beta: float
    eta: float


def sat(x: float) -> float:
    """Saturation of eq. 44: x inside [-1, 1], its sign outside."""
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


@kernel
def backstepping_law(lam, c1, c2, K, phi, dt, state, q0, dq0, q0_cmd, dq0_cmd, ddq0_cmd,
                     gamma, beta, eta):  # fmt: skip
    """Wheel angular acceleration reference [rad/s^2] (eq. 14-36 with sat of eq. 44).

    ``state`` = (xi, z1, sigma, V2) is updated in place: the integral xi (rectangle rule) and
    the diagnostics of this tick.
    """
    z1 = q0 - q0_cmd  # eq. 14
    dz1 = dq0 - dq0_cmd  # eq. 15
    xi = state[0] + z1 * dt  # eq. 16
    alpha = -lam * xi - c1 * z1 + dq0_cmd  # eq. 21
    sigma = dq0 - alpha  # eq. 27
    s = sigma / phi
    s = -1.0 if s < -1.0 else (1.0 if s > 1.0 else s)  # eq. 44
    u = (gamma + c2 * sigma + K * s + (1.0 + lam) * z1 + c1 * dz1 - ddq0_cmd - eta) / beta  # eq. 36
    state[0] = xi
    state[1] = z1
    state[2] = sigma
    state[3] = 0.5 * (lam * xi * xi + z1 * z1 + sigma * sigma)  # eq. 28
    return u


class BacksteppingBalancer:
    """Regulates / tracks the passive pitch through the wheel acceleration (eq. 14-36).

    Args:
        gains: design parameters; dt: sample time [s] (integrates xi).
    """

    name = "backstepping"

    def __init__(self, gains: BalanceGains | None = None, dt: float = 1e-3):
        self.gains = gains or BalanceGains()
        self.dt = positive("dt", dt)
        self.reset()

    def reset(self) -> None:
        """Clear the integral state."""
        #: (xi, z1, sigma, V2), updated in place by the compiled law
        self.state = np.zeros(4)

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

    def wheel_acceleration(
        self,
        q0: float,
        dq0: float,
        q0_cmd: float,
        dq0_cmd: float,
        ddq0_cmd: float,
        pm: PitchModel,
    ) -> float:
        """Wheel angular acceleration reference [rad/s^2] (eq. 36 with sat of eq. 44)."""
        g = self.gains
        return backstepping_law(g.lam, g.c1, g.c2, g.K, g.phi, self.dt, self.state, q0, dq0,
                                q0_cmd, dq0_cmd, ddq0_cmd, pm.gamma, pm.beta, pm.eta)  # fmt: skip

    def log(self) -> dict[str, float]:
        """Diagnostics of the last tick."""
        return {"z1": self.z1, "sigma": self.sigma, "V2": self.V2, "xi": self.xi}
