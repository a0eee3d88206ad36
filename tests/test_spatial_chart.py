"""The 3D coordinates: Pinocchio's planar root moves in its own frame, S is constant, and the
reduced dynamics need no S-dot term (compared with a root whose S is not constant)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from spatial_helpers import random_state, spatial_robot

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.assembly import body_model_from_urdf
from twmm_wbc.robot.description import default_urdf_path, read_urdf

EPS = 1e-6


def test_planar_root_velocity_is_in_its_own_frame():
    """Pinocchio's planar joint: d/dt of the frame's world position is Rz(psi) (vx, vy), its
    heading rate wz, whatever psi (what makes no-skid simply vy = 0)."""
    m = pin.Model()
    j = m.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "root")
    d = m.createData()
    rng = np.random.default_rng(3)
    for _ in range(5):
        psi = rng.uniform(-np.pi, np.pi)
        q = np.array([*rng.uniform(-1, 1, 2), np.cos(psi), np.sin(psi)])
        v = rng.uniform(-1, 1, 3)

        def pose(qq):
            pin.forwardKinematics(m, d, qq)
            return d.oMi[j].copy()

        plus, minus = pose(pin.integrate(m, q, EPS * v)), pose(pin.integrate(m, q, -EPS * v))
        rate = (plus.translation - minus.translation) / (2 * EPS)
        c, s = np.cos(psi), np.sin(psi)
        assert rate[:2] == pytest.approx([c * v[0] - s * v[1], s * v[0] + c * v[1]], abs=1e-9)
        turn = pin.log3(plus.rotation @ minus.rotation.T) / (2 * EPS)
        assert turn == pytest.approx([0.0, 0.0, v[2]], abs=1e-9)


@pytest.mark.parametrize("name", ["paper", "panda"])
def test_chart_rate_matches_pinocchio_velocity(name):
    """Moving the chart by G(c) nu moves Pinocchio's q as integrating v = S nu does."""
    r = spatial_robot(name)
    rng = np.random.default_rng(5)
    for _ in range(4):
        c, nu = random_state(r, rng)
        dc = r.chart.rate(c, nu)
        q0 = r.q_pin(c)
        v = r.v_pin(nu)
        dq_chart = pin.difference(r.model, r.q_pin(c - EPS * dc), r.q_pin(c + EPS * dc)) / (2 * EPS)
        assert dq_chart == pytest.approx(v, abs=1e-8)
        # and the chart's q is Pinocchio's: integrating S nu from it lands on the chart's step
        q1 = pin.integrate(r.model, q0, 1e-3 * v)
        assert np.abs(pin.difference(r.model, q1, r.q_pin(c + 1e-3 * dc))).max() < 1e-6


def _xy_yaw_model(R: float) -> pin.Model:
    """The paper's robot on three root joints PX, PY, RZ: velocities (dx, dy, dpsi) in the
    world, so the map from nu is S(psi) (dx = v cos psi, dy = v sin psi), not constant."""
    base = pin.Model()
    jx = base.addJoint(0, pin.JointModelPX(), pin.SE3(np.eye(3), np.array([0, 0, R])), "px")
    jy = base.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), "py")
    jz = base.addJoint(jy, pin.JointModelRZ(), pin.SE3.Identity(), "rz")
    base.addJointFrame(jz)
    frame = base.addBodyFrame("yawed", jz, pin.SE3.Identity(), -1)
    facts = read_urdf(default_urdf_path())
    return pin.appendModel(
        base, body_model_from_urdf(facts.text, "urdf"), frame, pin.SE3.Identity()
    )


def test_constant_S_needs_no_Sdot_term():
    """S^T M S dnu = S^T (tau - h) with the planar root equals the reduction on a PX-PY-RZ
    root, whose S(psi) is not constant and needs its S-dot nu term; without that term the
    second one is wrong (the check can fail)."""
    r = spatial_robot("paper")
    alt = _xy_yaw_model(r.R)
    d_alt = alt.createData()
    rng = np.random.default_rng(11)
    for _ in range(5):
        c, nu = random_state(r, rng)
        nu[0], nu[1] = 1.5, 2.0  # a turn: S-dot nu = dpsi v (-sin psi, cos psi) is not small
        tau_pin = np.concatenate((np.zeros(3), rng.uniform(-2, 2, r.model.nv - 3)))  # joints
        Mr, hr = r.dynamics(c, nu)
        dnu = np.linalg.solve(Mr, r.S.T @ tau_pin - hr)
        q, v = r.q_pin(c), r.v_pin(nu)
        psi = c[2]
        q_alt = np.concatenate(([c[0], c[1], psi], q[4:]))
        S_alt = r.S.copy()  # the same but for the root's dx, dy
        S_alt[0, 0], S_alt[1, 0] = np.cos(psi), np.sin(psi)
        Sdot_nu = np.zeros(alt.nv)
        Sdot_nu[0] = -nu[0] * np.sin(psi) * nu[1]
        Sdot_nu[1] = nu[0] * np.cos(psi) * nu[1]
        v_alt = S_alt @ nu
        assert v_alt[3:] == pytest.approx(v[3:], abs=1e-14)
        M = pin.crba(alt, d_alt, q_alt)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(alt, d_alt, q_alt, v_alt)
        A = S_alt.T @ M @ S_alt
        dnu_alt = np.linalg.solve(A, S_alt.T @ (tau_pin - h - M @ Sdot_nu))
        assert dnu == pytest.approx(dnu_alt, abs=1e-10)
        dnu_wrong = np.linalg.solve(A, S_alt.T @ (tau_pin - h))
        assert np.abs(dnu_wrong - dnu).max() > 1e-3


def test_chart_checks_sizes():
    r = spatial_robot("paper")
    with pytest.raises(TwmmInputError, match="c: expected 9"):
        r.q_pin(np.zeros(4))
    with pytest.raises(TwmmInputError, match="nu: expected 6"):
        r.arm_cog(np.zeros(9), np.zeros(2))
    with pytest.raises(TwmmInputError, match="c: values must be finite"):
        r.mass_matrix(np.full(9, np.nan))
