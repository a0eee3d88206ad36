"""The VDIP formulas (eq. 12-13, 32-35 with the errata) against Pinocchio."""

from __future__ import annotations

import re

import numpy as np
import pytest

from twmm_wbc import RobotParams, load_robot, make_urdf
from twmm_wbc.sim.plant.sagittal_model import sagittal_model

RNG = np.random.default_rng(7)
ZERO_INERTIA = '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'


@pytest.fixture(scope="module")
def point_mass_robot(tmp_path_factory):
    """The robot the VDIP assumes: point-mass body at l0, wheels without rotational inertia,
    and the arm reduced to one link whose point mass m_d sits at l_d = 0.16 m."""
    p = RobotParams(
        link_masses=(2.15,),
        link_lengths=(0.32,),
        lower_limits=(-3.0,),
        upper_limits=(3.0,),
        arm_effort=(10.0,),
    )
    text = re.sub(r"<inertia [^>]*/>", ZERO_INERTIA, make_urdf(p))
    path = tmp_path_factory.mktemp("vdip") / "point_mass.urdf"
    path.write_text(text)
    return sagittal_model(load_robot(path))


def test_vdip_matrices_equal_pinocchio_double_pendulum(point_mass_robot):
    r = point_mass_robot
    # reduced coordinates (theta_w, q0, q1 relative) = T (q_w, q0, q_d absolute)
    T = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 1.0]])
    for _ in range(50):
        qbar = RNG.uniform(-1.2, 1.2, 3)
        dqbar = RNG.normal(size=3) * 2.0
        qr, vr = T @ qbar, T @ dqbar
        vd = r.vdip(qr, vr)
        assert vd.m_d == pytest.approx(2.15)
        assert vd.l_d == pytest.approx(0.16, abs=1e-12)
        assert vd.q_d == pytest.approx(qbar[2], abs=1e-12)  # absolute angle (errata to eq. 11)
        assert vd.dq_d == pytest.approx(dqbar[2], abs=1e-12)
        Mbar, Hbar, gbar = vd.matrices()
        np.testing.assert_allclose(Mbar, T.T @ r.mass_matrix(qr) @ T, atol=1e-9)
        np.testing.assert_allclose(Hbar, T.T @ r.coriolis_matrix(qr, vr) @ T, atol=1e-9)
        np.testing.assert_allclose(gbar, T.T @ r.generalized_gravity(qr), atol=1e-9)


def test_hbar_is_christoffel_form(point_mass_robot):
    """d/dt M-bar - 2 H-bar is skew-symmetric (the check that catches the H32 erratum)."""
    r = point_mass_robot
    T = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 1.0]])
    eps = 1e-6
    for _ in range(20):
        qbar = RNG.uniform(-1.0, 1.0, 3)
        dqbar = RNG.normal(size=3)

        def mbar(qb, dqb=dqbar):
            return r.vdip(T @ qb, T @ dqb).matrices()[0]

        Mdot = (mbar(qbar + eps * dqbar) - mbar(qbar - eps * dqbar)) / (2 * eps)
        H = r.vdip(T @ qbar, T @ dqbar).matrices()[1]
        N = Mdot - 2 * H
        np.testing.assert_allclose(N, -N.T, atol=1e-8)


def test_pitch_acceleration_eq32_solves_row_two():
    """q0-ddot = gamma - beta qw-ddot - eta is row 2 of eq. 12 with no torque on the pitch."""
    r = sagittal_model(load_robot())
    for _ in range(20):
        qr = np.concatenate((RNG.uniform(-0.5, 0.5, 2), np.radians([-30, 88, 55])))
        vr = RNG.normal(size=5)
        vd = r.vdip(qr, vr)
        Mbar, Hbar, gbar = vd.matrices()
        ddqw, ddqd = RNG.normal(size=2)
        dq = np.array([vr[0], vd.dq0, vd.dq_d])
        # solve row 2 for q0-ddot
        rest = Mbar[1, 0] * ddqw + Mbar[1, 2] * ddqd + Hbar[1] @ dq + gbar[1]
        ddq0 = -rest / Mbar[1, 1]
        assert ddq0 == pytest.approx(vd.gamma() - vd.beta() * ddqw - vd.eta(ddqd), abs=1e-12)
