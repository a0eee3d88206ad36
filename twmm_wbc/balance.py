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
        self.xi = 0.0
        self.z1 = 0.0
        self.sigma = 0.0
        self.V2 = 0.0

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
        z1 = q0 - q0_cmd  # eq. 14
        dz1 = dq0 - dq0_cmd  # eq. 15
        xi = self.xi + z1 * self.dt  # eq. 16 (rectangle rule)
        alpha = -g.lam * xi - g.c1 * z1 + dq0_cmd  # eq. 21
        sigma = dq0 - alpha  # eq. 27
        u = (
            pm.gamma
            + g.c2 * sigma
            + g.K * sat(sigma / g.phi)
            + (1.0 + g.lam) * z1
            + g.c1 * dz1
            - ddq0_cmd
            - pm.eta
        ) / pm.beta  # eq. 36
        self.xi, self.z1, self.sigma = xi, z1, sigma
        self.V2 = 0.5 * (g.lam * xi * xi + z1 * z1 + sigma * sigma)  # eq. 28
        return u

    def log(self) -> dict[str, float]:
        """Diagnostics of the last tick."""
        return {"z1": self.z1, "sigma": self.sigma, "V2": self.V2, "xi": self.xi}
