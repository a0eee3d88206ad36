"""The virtual double inverted pendulum (VDIP) of section 2.2: eq. 7-13 and 32-35, with errata.

The arm's links are lumped into one virtual link from arm joint 1 to the arm CoG: mass m_d
(eq. 9), length l_d (eq. 10) and **absolute** angle q_d from the vertical (eq. 13 and 35 need
the absolute angle, not eq. 11's relative one; see docs/paper-notes.md). Body and virtual link
are point masses and the wheels' rotational inertia is ignored, as in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..compiled.jit import kernel


@kernel
def virtual_link(l0, q0, pos, J, dq, J_qd):
    """The virtual link from arm joint 1 to the arm CoG (eq. 9-11, errata: absolute angle).

    Args:
        l0: body length, axle to joint 1 [m]; q0: pitch [rad].
        pos: arm CoG (x, z) in the vehicle frame [m]; J: its Jacobian over (q0, arm).
        dq: rates over (q0, arm) [rad/s].
        J_qd: output, d q_d / d(q0, arm).

    Returns:
        (l_d [m], q_d [rad], dq_d [rad/s]).
    """
    x0 = l0 * math.sin(q0)  # arm joint 1 in the vehicle frame
    z0 = l0 * math.cos(q0)
    dx = pos[0] - x0
    dz = pos[1] - z0
    l_d2 = dx * dx + dz * dz
    # q_d = atan2(dx, dz); its Jacobian (dz d(dx) - dx d(dz)) / l_d^2, where joint 1 moves
    # with q0 only: d(x0, z0)/dq0 = (z0, -x0).
    dq_d = 0.0
    for k in range(J.shape[1]):
        jk = (dz * J[0, k] - dx * J[1, k]) / l_d2
        if k == 0:
            jk -= (dz * z0 + dx * x0) / l_d2
        J_qd[k] = jk
        dq_d += jk * dq[k]
    return math.sqrt(l_d2), math.atan2(dx, dz), dq_d


@kernel
def vdip_eta(m_d, l_d, q_d, dq_d, q0, body_mass, l0, ddq_d):
    """eta of eq. 35 with the squared rate (errata) [1/s^2]."""
    s = math.sin(q0 - q_d)
    c = math.cos(q0 - q_d)
    return m_d * l_d * (c * ddq_d + dq_d * dq_d * s) / ((body_mass + m_d) * l0)


@kernel
def vdip_gamma(g, l0, q0):
    """gamma = g sin(q0) / l0 [1/s^2] (eq. 33)."""
    return g * math.sin(q0) / l0


@kernel
def vdip_beta(R, l0, q0):
    """beta = R cos(q0) / l0 [-] (eq. 34): the VDIP's wheel-to-pitch coupling."""
    return R * math.cos(q0) / l0


@kernel(inline=True)
def vdip_pitch_model(params, m_d, q0, pos, J, dq, ddq_arm, J_qd, out):
    """(gamma, beta, eta) of eq. 33-35 into ``out``, the controller's hot path.

    Args:
        params: (l0 [m], body mass m0 [kg], g [m/s^2], R [m]); m_d: arm mass [kg];
        q0, pos, J, dq, J_qd: as :func:`virtual_link`;
        ddq_arm: the arm's commanded accelerations [rad/s^2], which give q_d's acceleration
            (the pitch is not commanded; see docs/paper-notes.md).
    """
    l0, body_mass, g, R = params[0], params[1], params[2], params[3]
    l_d, q_d, dq_d = virtual_link(l0, q0, pos, J, dq, J_qd)
    ddq_d = 0.0
    for k in range(ddq_arm.shape[0]):
        ddq_d += J_qd[1 + k] * ddq_arm[k]
    out[0] = vdip_gamma(g, l0, q0)
    out[1] = vdip_beta(R, l0, q0)
    out[2] = vdip_eta(m_d, l_d, q_d, dq_d, q0, body_mass, l0, ddq_d)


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
        return vdip_gamma(self.g, self.l0, self.q0)

    def beta(self) -> float:
        """beta = R cos(q0) / l0 [-] (eq. 34): the VDIP's wheel-to-pitch coupling."""
        return vdip_beta(self.R, self.l0, self.q0)

    def eta(self, ddq_d: float) -> float:
        """eta [1/s^2] of eq. 35 with the squared rate (errata).

        Args:
            ddq_d: virtual-link angular acceleration [rad/s^2], from the arm's reference.
        """
        return vdip_eta(self.m_d, self.l_d, self.q_d, self.dq_d, self.q0, self.body_mass,
                        self.l0, float(ddq_d))  # fmt: skip
