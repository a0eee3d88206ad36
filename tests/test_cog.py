"""The arm CoG in the vehicle frame: its Jacobian, drift and Hessian (eq. 7-8, 46-48)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from helpers import random_state

from twmm_wbc import RobotParams
from twmm_wbc.robot.cog import ArmCoG
from twmm_wbc.sim.plant.sagittal_model import PlanarRobot

RNG = np.random.default_rng(4321)


def test_cog_jacobian_matches_finite_differences(robot):
    eps = 1e-6
    for _ in range(20):
        qr, vr = random_state(RNG, robot)
        cog = robot.arm_cog(qr, vr)
        J_fd = np.zeros((2, robot.n - 1))
        for k in range(1, robot.n):
            dq = np.zeros(robot.n)
            dq[k] = eps
            J_fd[:, k - 1] = (robot.arm_cog(qr + dq, vr).pos - robot.arm_cog(qr - dq, vr).pos) / (
                2 * eps
            )
        np.testing.assert_allclose(cog.J, J_fd, atol=1e-6)
        # the wheel angle does not move the CoG in the vehicle frame
        dq = np.zeros(robot.n)
        dq[0] = 0.1
        np.testing.assert_allclose(robot.arm_cog(qr + dq, vr).pos, cog.pos, atol=1e-14)
        np.testing.assert_allclose(cog.vel, cog.J @ vr[1:], atol=1e-12)


def test_cog_drift_matches_finite_differences_of_jacobian(robot):
    eps = 1e-6
    for _ in range(20):
        qr, vr = random_state(RNG, robot)
        cog = robot.arm_cog(qr, vr)
        Jp = robot.arm_cog(qr + eps * vr, vr).J
        Jm = robot.arm_cog(qr - eps * vr, vr).J
        Jdot = (Jp - Jm) / (2 * eps)
        np.testing.assert_allclose(cog.dJdq, Jdot @ vr[1:], atol=1e-6)


def test_cog_hessian_matches_finite_differences_of_jacobian(robot):
    eps = 1e-6
    for _ in range(20):
        qr, vr = random_state(RNG, robot)
        H = robot.arm_cog(qr, vr).H
        assert H.shape == (4, 4, 2)
        for k in range(1, robot.n):
            dq = np.zeros(robot.n)
            dq[k] = eps
            dJ = (robot.arm_cog(qr + dq, vr).J - robot.arm_cog(qr - dq, vr).J) / (2 * eps)
            np.testing.assert_allclose(H[:, k - 1, :], dJ.T, atol=1e-6)
        np.testing.assert_allclose(H, H.transpose(1, 0, 2), atol=1e-14)


def test_seven_dof_hessian(tmp_path):
    r = PlanarRobot.from_params(RobotParams.with_arm(7))
    qr = RNG.uniform(-1, 1, r.n)
    eps = 1e-6
    H = r.arm_cog(qr, np.zeros(r.n)).H
    dq = np.zeros(r.n)
    dq[5] = eps
    dJ = (r.arm_cog(qr + dq, np.zeros(r.n)).J - r.arm_cog(qr - dq, np.zeros(r.n)).J) / (2 * eps)
    np.testing.assert_allclose(H[:, 4, :], dJ.T, atol=1e-6)


def test_cog_drift_equals_pinocchio_subtree_acceleration(robot):
    """The drift from the planar Hessian equals Pinocchio's subtree CoM acceleration at
    zero joint acceleration (a second, independent route: no finite differences)."""
    m = robot.model
    d = m.createData()
    j1 = robot.arm_ids[0]
    for _ in range(20):
        qr, vr = random_state(RNG, robot, 2.0)
        q, v = robot.q_pin(qr), robot.S @ vr
        pin.centerOfMass(m, d, q, v, np.zeros(m.nv), True)
        acc = d.oMi[j1].rotation @ d.acom[j1]  # subtree quantities are in the joint frame
        np.testing.assert_allclose(robot.arm_cog(qr, vr).dJdq, acc[[0, 2]], atol=1e-10)


def test_cog_drift_is_the_hessian_contracted_with_the_rates(robot):
    """The kernel's one-loop drift equals sum_jk H[j, k] dq_j dq_k with the Hessian tensor."""
    for _ in range(20):
        qr, vr = random_state(RNG, robot, 2.0)
        cog = robot.arm_cog(qr, vr)
        dq = vr[1:]
        np.testing.assert_allclose(cog.dJdq, np.einsum("jkc,j,k->c", cog.H, dq, dq), atol=1e-12)


def test_zeros_and_copy_are_independent_buffers():
    cog = ArmCoG.zeros(3, 2.15)
    assert cog.J.shape == (2, 4) and cog.mass == 2.15
    twin = cog.copy()
    twin.pos[0], twin.J[1, 2] = 1.0, 2.0
    assert cog.pos[0] == 0.0 and cog.J[1, 2] == 0.0
