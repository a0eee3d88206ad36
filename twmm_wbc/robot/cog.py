"""The arm's centre of gravity in the vehicle frame and its kinematics (eq. 7-8, 46-48).

The vehicle frame has its origin on the wheel axle and world-parallel axes. The arm CoG
(x_cog, z_cog) is the centre of mass of links 1..n in it (the paper's virtual link); its
Jacobian J_w has the columns (q0, q1..qn). Every joint of the planar chain turns about +y, which
gives the Hessian a closed form (:attr:`ArmCoG.H`) and the drift dJ_w/dt dq a single loop
(:func:`chain_rates`, which the 3D model's planar chain uses too).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..compiled.jit import kernel


@dataclass
class ArmCoG:
    """Arm centre of gravity in the vehicle frame (eq. 7-8) and its kinematics.

    Attributes:
        pos: (x_cog, z_cog) [m], relative to the wheel axle, world-parallel axes.
        vel: its rate [m/s].
        J: 2 x (1 + n_arm) Jacobian J_w, columns (q0, q1..qn) (eq. 46-48).
        dJdq: drift dJ_w/dt * dq [m/s^2].
        mass: arm mass m_d [kg].
    """

    pos: np.ndarray
    vel: np.ndarray
    J: np.ndarray
    dJdq: np.ndarray
    mass: float

    @classmethod
    def zeros(cls, n_arm: int, mass: float) -> ArmCoG:
        """Zeroed buffers for an arm of ``n_arm`` joints and mass ``mass`` [kg]."""
        return cls(np.zeros(2), np.zeros(2), np.zeros((2, 1 + n_arm)), np.zeros(2), mass)

    @property
    def H(self) -> np.ndarray:
        """Second derivatives ``H[j, k] = d^2 (x_cog, z_cog) / dq_j dq_k`` over (q0, q1..qn),
        shape (1 + n, 1 + n, 2) [m/rad^2].

        For the planar chain (every joint about +y) column j of J_w is (m_j / m) E (c_j - p_j):
        the CoM c_j of the subtree beyond joint j (mass m_j) turning about the joint's position
        p_j (index 0: the pitch, about the axle, carrying the whole arm); E rotates (x, z) to
        (z, -x). Turning joint k moves that vector by E again when k <= j, or moves only the
        part beyond k when k > j; with E^2 = -I both cases give
        H[j, k] = -(m_s / m) (c_s - p_s) = E J[:, s], s = max(j, k).
        """
        J = self.J
        n1 = J.shape[1]
        ii = np.arange(n1)
        EJ = np.empty((n1, 2))
        EJ[:, 0] = J[1]
        EJ[:, 1] = -J[0]
        return EJ[np.maximum(ii[:, None], ii[None, :])]

    def copy(self) -> ArmCoG:
        """An independent copy (the controller's own terms are refilled every tick)."""
        return ArmCoG(self.pos.copy(), self.vel.copy(), self.J.copy(), self.dJdq.copy(),
                      self.mass)  # fmt: skip


@kernel
def chain_rates(J, x, z, w):
    """The velocity and drift rows x, z of a planar chain's CoG (every joint about +y, in
    series) from its Jacobian ``J`` (rows ``x`` and ``z`` of it: the x and z ones, a column
    per joint) at the joint rates ``w`` (q0, arm) [rad/s], by the chain's Hessian
    H[j, k] = E J[:, max(j, k)] (:attr:`ArmCoG.H`): sum_jk H[j, k] dq_j dq_k =
    E sum_s J[:, s] dq_s (dq_s + 2 sum_{j<s} dq_j).

    Returns:
        (vx, vz) [m/s] and the drift (ax, az) [m/s^2].
    """
    vx = 0.0
    vz = 0.0
    ax = 0.0
    az = 0.0
    prefix = 0.0
    for s in range(w.shape[0]):
        ws = w[s]
        jx = J[x, s]
        jz = J[z, s]
        vx += jx * ws
        vz += jz * ws
        ws2 = ws * (ws + 2.0 * prefix)
        prefix += ws
        ax += ws2 * jz
        az -= ws2 * jx
    return vx, vz, ax, az


@kernel
def _cog_kinematics(Js, com, x_axle, cols, vr, J, pos, vel, drift):
    """The arm CoG in the vehicle frame from its subtree CoM and CoM Jacobian (world).

    Args:
        Js: the arm subtree's CoM Jacobian, 3 x nv; com: its CoM [m]; x_axle: axle x [m].
        cols: velocity indices of (pitch, arm joints); vr: reduced rates.
        J, pos, vel, drift: outputs J_w (2 x (1 + n_arm)), (x, z) [m], their rate [m/s] and
            dJ_w/dt dq [m/s^2].

    J_w's columns (q0, arm) leave out the axle's own motion, so J_w dq is the rate relative to
    the axle; the rate and drift are :func:`chain_rates`'.
    """
    for s in range(cols.shape[0]):
        J[0, s] = Js[0, cols[s]]
        J[1, s] = Js[2, cols[s]]
    pos[0] = com[0] - x_axle
    pos[1] = com[2]
    vel[0], vel[1], drift[0], drift[1] = chain_rates(J, 0, 1, vr[1:])
