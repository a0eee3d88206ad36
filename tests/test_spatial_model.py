"""Robot: the paper's robot gives today's planar numbers; every mounted arm's CoG and
end-effector Jacobians and drifts match finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import assert_copy_has_its_own_limits
from spatial_helpers import ROBOTS, TABLE4, random_state, spatial_robot

from twmm_wbc import load_robot
from twmm_wbc.errors import RobotDescriptionError
from twmm_wbc.robot.loading import robot_from_params
from twmm_wbc.sim.plant.sagittal_model import sagittal_model

EPS = 1e-6


def _planar_map(R: float, n_arm: int) -> np.ndarray:
    """nu = P vr at psi = 0, dpsi = 0: v = R dtheta_w, dq0, dq (planar vr = [dtheta_w, dq0, dq])."""
    P = np.zeros((3 + n_arm, 2 + n_arm))
    P[0, 0] = R
    P[2, 1] = 1.0
    P[3:, 2:] = np.eye(n_arm)
    return P


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_paper_robot_matches_planar_robot(seed):
    """With psi = 0, dpsi = 0 and equal wheels: the same M, h (projected on the planar rates),
    arm CoG with Jacobian and drift (y rows zero), VDIP, gravity and total CoM (the 3D ground
    is R below the planar model's axle height 0)."""
    planar = sagittal_model(load_robot())
    r = spatial_robot("paper")
    rng = np.random.default_rng(seed)
    q_arm = TABLE4 + rng.uniform(-0.3, 0.3, 3)
    th, q0 = rng.uniform(-3, 3), rng.uniform(-0.4, 0.4)
    vr = rng.uniform(-2, 2, 5)
    qr = np.concatenate(([th, q0], q_arm))
    c = np.concatenate(([r.R * th, 0.0, 0.0, q0, th, th], q_arm))
    P = _planar_map(r.R, 3)
    nu = P @ vr
    Mr, hr = r.dynamics(c, nu)
    assert P.T @ Mr @ P == pytest.approx(planar.mass_matrix(qr), abs=1e-12)
    assert P.T @ hr == pytest.approx(planar.nonlinear_effects(qr, vr), abs=1e-12)
    assert P.T @ r.generalized_gravity(c) == pytest.approx(
        planar.generalized_gravity(qr), abs=1e-12
    )
    cog, pc = r.arm_cog(c, nu), planar.arm_cog(qr, vr)
    assert cog.pos[[0, 2]] == pytest.approx(pc.pos, abs=1e-14)
    assert cog.J[[0, 2]] == pytest.approx(pc.J, abs=1e-14)
    assert cog.dJdq[[0, 2]] == pytest.approx(pc.dJdq, abs=1e-13)
    assert cog.vel[[0, 2]] == pytest.approx(pc.vel, abs=1e-14)
    assert np.abs(cog.pos[1]) + np.abs(cog.J[1]).max() + abs(cog.dJdq[1]) < 1e-14
    assert cog.mass == planar.arm_mass
    v3, v2 = r.vdip(c, nu), planar.vdip(qr, vr)
    for name in ("m_d", "l_d", "q_d", "dq_d", "l0", "body_mass", "wheel_mass", "q0", "dq0"):
        assert getattr(v3, name) == pytest.approx(getattr(v2, name), abs=1e-13), name
    assert v3.J_qd == pytest.approx(v2.J_qd, abs=1e-13)
    assert r.total_com(c) - np.array([0, 0, r.R]) == pytest.approx(planar.total_com(qr), abs=1e-14)
    assert r.static_equilibrium_pitch(q_arm) == pytest.approx(
        planar.static_equilibrium_pitch(q_arm), abs=1e-14
    )
    assert (r.total_mass, r.wheel_mass, r.body_mass, r.arm_mass, r.l0) == (
        planar.total_mass, planar.wheel_mass, planar.body_mass, planar.arm_mass, planar.l0
    )  # fmt: skip
    assert r.wheel_effort.sum() == planar.wheel_effort


def test_from_params_is_the_shipped_robot():
    from twmm_wbc import RobotParams

    a, b = robot_from_params(RobotParams()), spatial_robot("paper")
    c = np.concatenate((np.zeros(6), TABLE4))
    assert a.mass_matrix(c) == pytest.approx(b.mass_matrix(c), abs=1e-12)


def _cog_pos(r, c):
    return r.arm_cog(c, np.zeros(r.n)).pos


def _ee_pose(r, c):
    return r.ee(c, np.zeros(r.n)).pose


def _columns_fd(r, c, f):
    """Central differences of f over the chart's (q0, arm) entries."""
    cols = [3, *range(6, r.nc)]
    out = []
    for k in cols:
        e = np.zeros(r.nc)
        e[k] = EPS
        out.append(f(c + e, c - e))
    return np.array(out).T


@pytest.mark.parametrize("name", ROBOTS)
def test_arm_cog_jacobian_and_drift_match_finite_differences(name):
    r = spatial_robot(name)
    rng = np.random.default_rng(7)
    for _ in range(3):
        c, nu = random_state(r, rng)
        cog = r.arm_cog(c, nu)
        assert cog.J.shape == (3, 1 + r.n_arm)
        J_fd = _columns_fd(r, c, lambda p, m: (_cog_pos(r, p) - _cog_pos(r, m)) / (2 * EPS))
        assert cog.J == pytest.approx(J_fd, abs=1e-6)
        assert cog.vel == pytest.approx(cog.J @ nu[2:], abs=1e-12)
        # drift: dJ/dt dq = (J(q + eps dq) - J(q - eps dq)) / (2 eps) dq, along (q0, arm)
        step = np.zeros(r.nc)
        step[3], step[6:] = nu[2], nu[3:]
        Jp = r.arm_cog(c + EPS * step, nu).J
        Jm = r.arm_cog(c - EPS * step, nu).J
        assert cog.dJdq == pytest.approx((Jp - Jm) / (2 * EPS) @ nu[2:], abs=1e-6)


@pytest.mark.parametrize("name", ROBOTS)
def test_ee_jacobian_and_drift_match_finite_differences(name):
    r = spatial_robot(name)
    rng = np.random.default_rng(9)
    for _ in range(3):
        c, nu = random_state(r, rng)
        ee = r.ee(c, nu)
        assert ee.J.shape == (6, 1 + r.n_arm)

        def twist(p, m):
            a, b = _ee_pose(r, p), _ee_pose(r, m)
            lin = (a.translation - b.translation) / (2 * EPS)
            ang = pin.log3(a.rotation @ b.rotation.T) / (2 * EPS)  # in the vehicle's axes
            return np.concatenate((lin, ang))

        assert ee.J == pytest.approx(_columns_fd(r, c, twist), abs=1e-6)
        step = np.zeros(r.nc)
        step[3], step[6:] = nu[2], nu[3:]
        Jp, Jm = r.ee(c + EPS * step, nu).J, r.ee(c - EPS * step, nu).J
        assert ee.dJdq == pytest.approx((Jp - Jm) / (2 * EPS) @ nu[2:], abs=1e-6)


@pytest.mark.parametrize("name", ROBOTS)
def test_quantities_are_in_the_vehicle_frame(name):
    """Moving the base (x, y, psi, wheels) changes neither the arm CoG nor the EE pose in the
    vehicle frame; the reduced inertia is symmetric positive definite."""
    r = spatial_robot(name)
    rng = np.random.default_rng(4)
    c, nu = random_state(r, rng)
    c2 = c.copy()
    c2[[0, 1, 2, 4, 5]] = rng.uniform(-2, 2, 5)
    assert r.arm_cog(c2, nu).pos == pytest.approx(r.arm_cog(c, nu).pos, abs=1e-12)
    assert r.ee(c2, nu).pose.homogeneous == pytest.approx(r.ee(c, nu).pose.homogeneous, abs=1e-12)
    M = r.mass_matrix(c)
    assert M == pytest.approx(M.T, abs=1e-12)
    assert np.linalg.eigvalsh(M).min() > 0.0
    com = r.total_com(c)
    assert r.total_com_vehicle(c) == pytest.approx(
        np.array([[np.cos(c[2]), np.sin(c[2]), 0], [-np.sin(c[2]), np.cos(c[2]), 0], [0, 0, 1]])
        @ (com - [c[0], c[1], r.R]),
        abs=1e-12,
    )


def test_payload_moves_the_cog_and_the_mass():
    r = spatial_robot("panda").copy()
    c, nu = random_state(r, np.random.default_rng(1))
    before = r.arm_cog(c, nu)
    ee = r.ee(c, nu).pose.translation
    r.set_payload(2.0)
    after = r.arm_cog(c, nu)
    assert after.mass == pytest.approx(before.mass + 2.0)
    expect = (before.mass * before.pos + 2.0 * ee) / (before.mass + 2.0)
    assert after.pos == pytest.approx(expect, abs=1e-12)
    r.set_payload(0.0)
    assert r.arm_cog(c, nu).pos == pytest.approx(before.pos, abs=1e-14)


def test_a_copys_joint_limits_are_its_own():
    assert_copy_has_its_own_limits(spatial_robot("z1"))


def test_no_ee_frame_is_an_error():
    r = spatial_robot("paper").copy()
    r.ee_frame = None
    with pytest.raises(RobotDescriptionError, match="end-effector"):
        r.ee(np.zeros(r.nc), np.zeros(r.n))
