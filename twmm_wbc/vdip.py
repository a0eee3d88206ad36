"""The virtual double inverted pendulum (VDIP) of section 2.2: eq. 7-13 and 32-35, with errata.

The arm's links are lumped into one virtual link from arm joint 1 to the arm CoG: mass m_d
(eq. 9), length l_d (eq. 10) and **absolute** angle q_d from the vertical (DESIGN.md errata to
eq. 11: eq. 13 and 35 need the absolute angle). Body and virtual link are point masses and the
wheels' rotational inertia is ignored, as in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class VDIPState:
    """VDIP parameters and state of one configuration.

    Attributes:
        wheel_mass: M [kg]; body_mass: m0 [kg]; l0: body length [m]; R: wheel radius [m];
        g: gravity [m/s^2]; m_d: virtual-link mass [kg]; l_d: virtual-link length [m];
        q_d: absolute virtual-link angle from the vertical [rad], > 0 leaning forward;
        dq_d: its rate [rad/s]; J_qd: d q_d / d(q0, q1..qn) [rad/rad];
        q0, dq0: pitch [rad] and its rate [rad/s].
    """

    wheel_mass: float
    body_mass: float
    l0: float
    R: float
    g: float
    m_d: float
    l_d: float
    q_d: float
    dq_d: float
    J_qd: np.ndarray
    q0: float
    dq0: float

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """M-bar, H-bar, g-bar of eq. 12-13 in the coordinates (q_w, q0, q_d).

        Errata: the second "H23" of eq. 13 is H32 = -m_d l0 l_d dq0 sin(q0 - q_d); with it
        H-bar is the Christoffel-form Coriolis matrix, so d/dt M-bar - 2 H-bar is skew.
        """
        M, m0, md, l0, ld, R, g = (
            self.wheel_mass,
            self.body_mass,
            self.m_d,
            self.l0,
            self.l_d,
            self.R,
            self.g,
        )
        q0, qd, dq0, dqd = self.q0, self.q_d, self.dq0, self.dq_d
        c0, s0 = math.cos(q0), math.sin(q0)
        cd, sd = math.cos(qd), math.sin(qd)
        c0d, s0d = math.cos(q0 - qd), math.sin(q0 - qd)
        m12 = (m0 + md) * l0 * R * c0
        m13 = md * ld * R * cd
        m23 = md * l0 * ld * c0d
        Mbar = np.array(
            [
                [(M + m0 + md) * R * R, m12, m13],
                [m12, (m0 + md) * l0 * l0, m23],
                [m13, m23, md * ld * ld],
            ]
        )
        Hbar = np.array(
            [
                [0.0, -(m0 + md) * l0 * R * dq0 * s0, -md * ld * R * dqd * sd],
                [0.0, 0.0, md * l0 * ld * dqd * s0d],
                [0.0, -md * l0 * ld * dq0 * s0d, 0.0],
            ]
        )
        gbar = np.array([0.0, -(m0 + md) * g * l0 * s0, -md * g * ld * sd])
        return Mbar, Hbar, gbar

    def gamma(self) -> float:
        """gamma = g sin(q0) / l0 [1/s^2] (eq. 33)."""
        return self.g * math.sin(self.q0) / self.l0

    def beta(self) -> float:
        """beta = R cos(q0) / l0 [-] (eq. 34): the VDIP's wheel-to-pitch coupling."""
        return self.R * math.cos(self.q0) / self.l0

    def eta(self, ddq_d: float) -> float:
        """eta [1/s^2] of eq. 35 with the squared rate (errata).

        Args:
            ddq_d: virtual-link angular acceleration [rad/s^2], from the arm's reference.
        """
        s, c = math.sin(self.q0 - self.q_d), math.cos(self.q0 - self.q_d)
        num = self.m_d * self.l_d * (c * ddq_d + self.dq_d**2 * s)
        return num / ((self.body_mass + self.m_d) * self.l0)
