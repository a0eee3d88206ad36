"""Baseline pitch controllers with the balancer's interface: the paper's linear PD, and an LQR.

Both output a wheel angular acceleration reference [rad/s^2] from the pitch error, like
:class:`~twmm_wbc.control.balance.BacksteppingBalancer`, so the controller can swap them by name.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validation import positive, positive_fields
from .interfaces import Balancer
from .observers import wheel_nominal_inertia
from .registry import register_balancer


@dataclass(frozen=True)
class PDGains:
    """Linear PD on the pitch: qw_ddot = kp z1 + kd z1_dot.

    Defaults place the linearised VDIP's poles near a double pole at 10 rad/s
    (kp = (g / l0 + 100) / beta, kd = 20 / beta with beta = R / l0).
    """

    kp: float = 119.0  # [1/s^2]
    kd: float = 14.0  # [1/s]

    def __post_init__(self) -> None:
        positive_fields(self, "kp", "kd")


@register_balancer("pd")
class PDBalancer(Balancer):
    """The paper's comparison controller: a linear PD on the pitch error."""

    name = "pd"

    def __init__(self, gains: PDGains | None = None, dt: float = 1e-3):
        self.gains = gains or PDGains()
        self.dt = positive("dt", dt)
        self.reset()

    @classmethod
    def from_config(cls, robot, config) -> PDBalancer:
        return cls(config.pd, config.dt)

    def reset(self, terms=None, meas=None) -> None:
        """No state; clears the diagnostics."""
        self.z1 = 0.0
        self.dz1 = 0.0

    def wheel_acceleration(self, q0: float, dq0: float, ref: np.ndarray,
                           model: np.ndarray) -> float:  # fmt: skip
        """Wheel acceleration reference [rad/s^2]; ``model`` is not used (a model-free PD)."""
        self.z1 = q0 - ref[0]
        self.dz1 = dq0 - ref[1]
        return self.gains.kp * self.z1 + self.gains.kd * self.dz1

    def log(self) -> dict[str, float]:
        """Diagnostics of the last tick."""
        return {"z1": self.z1, "sigma": self.dz1, "V2": 0.0, "xi": 0.0}


def care(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Solve the continuous algebraic Riccati equation by the Hamiltonian's stable subspace."""
    n = A.shape[0]
    Rinv = np.linalg.inv(R)
    H = np.block([[A, -B @ Rinv @ B.T], [-Q, -A.T]])
    w, V = np.linalg.eig(H)
    stable = V[:, w.real < 0]
    if stable.shape[1] != n:
        raise ValueError("care: the Hamiltonian has no n-dimensional stable subspace")
    P = np.real(stable[n:] @ np.linalg.inv(stable[:n]))
    return 0.5 * (P + P.T)


@dataclass(frozen=True)
class LQRWeights:
    """Weights of the LQR on (xi, z1, z1_dot) with the wheel acceleration as input.

    Attributes:
        q_xi [1/s^2 per rad s], q_z1 [1/rad^2], q_dz1 [s^2/rad^2], r [s^4/rad^2].
    """

    q_xi: float = 400.0
    q_z1: float = 400.0
    q_dz1: float = 10.0
    r: float = 1e-3

    def __post_init__(self) -> None:
        positive_fields(self, "q_xi", "q_z1", "q_dz1", "r")


@register_balancer("lqr")
class LQRBalancer(Balancer):
    """LQR on the pitch dynamics linearised with Pinocchio about the equilibrium.

    It reads the robot's sagittal view (``robot``: the
    :class:`~twmm_wbc.robot.sagittal.SagittalView` the registry hands it, on every robot): the
    static equilibrium, the reduced M and the gravity's Jacobian.

    With the arm held and the wheels acceleration-controlled, the pitch obeys
    ``q0_ddot = a (q0 - q0_eq) + b u`` near the static equilibrium ``q0_eq``; ``b = -beta``
    (true coupling) and ``a = -(d g_r[q0] / d q0) / (M_w0 + M_00)`` come from the Pinocchio
    model (``gravity_jacobian``: Pinocchio's ``computeGeneralizedGravityDerivatives``). The
    LQR acts on (xi, z1, z1_dot) with a
    feedforward for the command.

    Args:
        robot: the controller's model; q_arm: the arm posture to linearise about [rad] (None:
            the posture of the measurement given to :meth:`reset`); weights; dt [s].
    """

    name = "lqr"

    def __init__(self, robot, q_arm=None, weights: LQRWeights | None = None, dt: float = 1e-3):
        self.weights = weights or LQRWeights()
        self.dt = positive("dt", dt)
        self.robot = robot
        self._posture = None
        if q_arm is not None:
            self.linearise(robot, q_arm)
        self.xi = self.z1 = self.dz1 = 0.0

    @classmethod
    def from_config(cls, robot, config) -> LQRBalancer:
        return cls(robot, None, config.lqr, config.dt)

    def linearise(self, robot, q_arm) -> None:
        """Linearise about the static equilibrium of arm posture ``q_arm`` and compute K."""
        q0_eq = robot.static_equilibrium_pitch(q_arm)
        qr = np.concatenate(([0.0, q0_eq], q_arm))
        M = robot.mass_matrix(qr)
        dg_r = robot.gravity_jacobian(qr)
        _, beta = wheel_nominal_inertia(M)
        denom = M[0, 1] + M[1, 1]
        self.a = -(dg_r[0, 1] + dg_r[1, 1]) / denom
        self.b = -beta
        self.q0_eq = q0_eq
        self._posture = np.array(q_arm, dtype=float)
        A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, self.a, 0.0]])
        B = np.array([[0.0], [0.0], [self.b]])
        w = self.weights
        P = care(A, B, np.diag([w.q_xi, w.q_z1, w.q_dz1]), np.array([[w.r]]))
        self.K = (B.T @ P / w.r).ravel()

    def reset(self, terms=None, meas=None) -> None:
        """Clear the integral state; linearise about the measured arm posture if it differs
        from the one linearised about."""
        if meas is not None and (
            self._posture is None or not np.array_equal(meas.q, self._posture)
        ):
            self.linearise(self.robot, meas.q)
        if self._posture is None:
            raise ValueError("LQRBalancer.reset: give q_arm or a measurement to linearise about")
        self.xi = 0.0
        self.z1 = 0.0
        self.dz1 = 0.0

    def wheel_acceleration(self, q0: float, dq0: float, ref: np.ndarray,
                           model: np.ndarray) -> float:  # fmt: skip
        """Wheel acceleration reference [rad/s^2]; the linear model replaces ``model``."""
        q0_cmd = ref[0]
        self.z1 = q0 - q0_cmd
        self.dz1 = dq0 - ref[1]
        self.xi += self.z1 * self.dt
        u_ff = (ref[2] - self.a * (q0_cmd - self.q0_eq)) / self.b
        k = self.K
        return u_ff - (k[0] * self.xi + k[1] * self.z1 + k[2] * self.dz1)

    def log(self) -> dict[str, float]:
        """Diagnostics of the last tick."""
        return {"z1": self.z1, "sigma": self.dz1, "V2": 0.0, "xi": self.xi}
