"""PD and LQR baselines."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import TwmmInputError, load_robot
from twmm_wbc.control.baselines import LQRBalancer, LQRWeights, PDBalancer, PDGains, care
from twmm_wbc.control.controller import Controller


def test_care_solves_the_riccati_equation():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(3, 3))
    B = rng.normal(size=(3, 1))
    Q, R = np.eye(3), np.array([[0.1]])
    P = care(A, B, Q, R)
    res = A.T @ P + P @ A - P @ B @ np.linalg.inv(R) @ B.T @ P + Q
    np.testing.assert_allclose(res, 0.0, atol=1e-9)
    K = np.linalg.inv(R) @ B.T @ P
    assert np.all(np.linalg.eigvals(A - B @ K).real < 0)


def test_lqr_linearisation_matches_finite_differences(robot, table4):
    """a = d(q0_ddot)/d q0 at the equilibrium, from Pinocchio's gravity derivatives."""
    lqr = LQRBalancer(robot, table4)

    def gamma(q0):  # exact pitch drift with the arm held and no wheel acceleration
        qr = np.concatenate(([0.0, q0], table4))
        M, h = robot.mass_matrix(qr), robot.nonlinear_effects(qr, np.zeros(5))
        return -(h[0] + h[1]) / (M[0, 1] + M[1, 1])

    eps = 1e-6
    a_fd = (gamma(lqr.q0_eq + eps) - gamma(lqr.q0_eq - eps)) / (2 * eps)
    assert lqr.a == pytest.approx(a_fd, rel=1e-6)
    assert gamma(lqr.q0_eq) == pytest.approx(0.0, abs=1e-12)
    assert lqr.b == pytest.approx(-1.16, abs=0.01)
    # the closed loop of the linear model is stable
    A = np.array([[0, 1, 0], [0, 0, 1], [0, lqr.a, 0]])
    B = np.array([[0], [0], [lqr.b]])
    assert np.all(np.linalg.eigvals(A - B @ lqr.K[None, :]).real < 0)


def test_pd_is_linear_in_the_error():
    pd = PDBalancer(PDGains(kp=100.0, kd=10.0))
    pm = np.array([1.0, 1.0, 1.0])
    assert pd.wheel_acceleration(0.1, 0.2, np.zeros(3), pm) == pytest.approx(12.0)


@pytest.mark.parametrize("cls, field", [(PDGains, "kp"), (PDGains, "kd"), (LQRWeights, "r"),
                                        (LQRWeights, "q_z1")])  # fmt: skip
def test_bad_gains_are_named(cls, field):
    with pytest.raises(TwmmInputError, match=field):
        cls(**{field: -1.0})


def test_controller_selects_baselines_by_name(robot, table4):
    from twmm_wbc import State

    st = State.planar(q=table4, dq=np.zeros(3))
    for name, cls in (("pd", PDBalancer), ("lqr", LQRBalancer)):
        c = Controller(load_robot(), sagittal=True, balancer=name)
        c.reset(st)
        assert isinstance(c.balancer, cls)
    with pytest.raises(TwmmInputError, match="balancer"):
        Controller(load_robot(), sagittal=True, balancer="mpc")
