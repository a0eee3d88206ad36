"""SagittalView: on the paper's robot every planar quantity of the 3D model's sagittal view
equals the PlanarRobot's to 1e-12, at random postures and rates and at any heading (the view
is in the vehicle frame); on a mounted arm the view agrees with the 3D model it reads."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from spatial_helpers import TABLE4, arm_posture, spatial_robot

from twmm_wbc import load_robot
from twmm_wbc.errors import RobotDescriptionError
from twmm_wbc.robot.loading import robot_from_params
from twmm_wbc.robot.params import RobotParams
from twmm_wbc.robot.sagittal import SagittalView
from twmm_wbc.robot.state import State
from twmm_wbc.sim.plant.sagittal_model import PlanarRobot, sagittal_model

TOL = 1e-12
HEADINGS = (0.0, 0.7, -2.4)


def _planar_gravity_jacobian(planar, qr: np.ndarray) -> np.ndarray:
    """Oracle: S^T (d g / d q) S of the planar model (the planar LQR's linearisation)."""
    dg = pin.computeGeneralizedGravityDerivatives(planar.model, planar.data, planar.q_pin(qr))
    return planar.S.T @ dg @ planar.S


def _pairs():
    """(PlanarRobot, its 3D twin) from the shipped URDF and from RobotParams."""
    params = RobotParams()
    return [
        (sagittal_model(load_robot()), spatial_robot("paper")),
        (PlanarRobot.from_params(params), robot_from_params(params)),
    ]


@pytest.mark.parametrize("pair", [0, 1], ids=["urdf", "params"])
@pytest.mark.parametrize("psi", HEADINGS)
def test_the_paper_robots_sagittal_view_is_the_planar_robot(pair, psi):
    planar, robot3 = _pairs()[pair]
    view = robot3.sagittal.at_heading(psi)
    rng = np.random.default_rng(HEADINGS.index(psi) + 7 * pair)
    for _ in range(4):
        qr = np.concatenate(([rng.uniform(-3, 3), rng.uniform(-0.4, 0.4)],
                             TABLE4 + rng.uniform(-0.4, 0.4, 3)))  # fmt: skip
        vr = rng.uniform(-2.0, 2.0, 5)
        M, h = view.dynamics(qr, vr)
        np.testing.assert_allclose(M, planar.mass_matrix(qr), rtol=0, atol=TOL)
        np.testing.assert_allclose(h, planar.nonlinear_effects(qr, vr), rtol=0, atol=TOL)
        np.testing.assert_allclose(view.mass_matrix(qr), M, rtol=0, atol=0)
        np.testing.assert_allclose(view.nonlinear_effects(qr, vr), h, rtol=0, atol=0)
        np.testing.assert_allclose(view.generalized_gravity(qr), planar.generalized_gravity(qr),
                                   rtol=0, atol=TOL)  # fmt: skip
        np.testing.assert_allclose(
            view.gravity_jacobian(qr), _planar_gravity_jacobian(planar, qr), rtol=0, atol=TOL
        )
        tau_arm = rng.uniform(-5, 5, 3)
        np.testing.assert_allclose(
            view.generalized_torque(1.3, tau_arm),
            planar.generalized_torque(1.3, tau_arm),
            rtol=0,
            atol=TOL,
        )
        cog, pc = view.arm_cog(qr, vr), planar.arm_cog(qr, vr)
        for name in ("pos", "vel", "J", "dJdq"):
            np.testing.assert_allclose(getattr(cog, name), getattr(pc, name), rtol=0, atol=TOL,
                                       err_msg=name)  # fmt: skip
        assert cog.mass == pytest.approx(pc.mass, abs=TOL)
        v3, v2 = view.vdip(qr, vr), planar.vdip(qr, vr)
        for name in ("m_d", "l_d", "q_d", "dq_d", "l0", "R", "g", "body_mass", "wheel_mass",
                     "q0", "dq0"):  # fmt: skip
            assert getattr(v3, name) == pytest.approx(getattr(v2, name), abs=TOL), name
        np.testing.assert_allclose(v3.J_qd, v2.J_qd, rtol=0, atol=TOL)
        for a, b in zip(v3.matrices(), v2.matrices(), strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-11)
        assert v3.gamma() == pytest.approx(v2.gamma(), abs=TOL)
        assert v3.beta() == pytest.approx(v2.beta(), abs=TOL)
        q_arm = qr[2:]
        assert view.static_equilibrium_pitch(q_arm) == pytest.approx(
            planar.static_equilibrium_pitch(q_arm), abs=TOL
        )
        x_cog = float(pc.pos[0])
        assert view.cog_equilibrium_pitch(x_cog) == pytest.approx(
            planar.cog_equilibrium_pitch(x_cog), abs=TOL
        )
        c, nu = view.chart(qr, vr)
        assert c[2] == psi and nu[1] == 0.0
        back = view.from_chart(c, nu)
        np.testing.assert_allclose(back[0], qr, rtol=0, atol=1e-15)
        np.testing.assert_allclose(back[1], vr, rtol=0, atol=1e-15)


@pytest.mark.parametrize("pair", [0, 1], ids=["urdf", "params"])
def test_the_sagittal_views_constants_are_the_planar_robots(pair):
    planar, robot3 = _pairs()[pair]
    view = robot3.sagittal
    assert (view.n, view.n_arm) == (planar.n, planar.n_arm)
    for name in ("R", "tread", "l0", "gravity", "wheel_mass", "body_mass", "arm_mass",
                 "total_mass", "wheel_effort"):  # fmt: skip
        assert getattr(view, name) == pytest.approx(getattr(planar, name), abs=TOL), name
    assert view.body_com == pytest.approx(planar.body_com, abs=TOL)
    for name in ("lower", "upper", "velocity_limit", "arm_effort"):
        np.testing.assert_allclose(getattr(view, name), getattr(planar, name), rtol=0, atol=0)


def test_the_view_follows_a_payload_and_a_copy_has_its_own():
    robot = spatial_robot("z1").copy()
    view = robot.sagittal
    assert robot.sagittal is view  # built once
    before = view.arm_mass
    robot.set_payload(0.5)
    assert view.arm_mass == pytest.approx(before + 0.5, abs=1e-12)
    twin = robot.copy()
    assert twin.sagittal.robot is twin and twin.sagittal is not view


@pytest.mark.parametrize("name", ["z1", "panda"])
def test_a_mounted_arms_view_reads_the_3d_model(name):
    """M, h are the 3D reduced dynamics' rows (v, q0, arm) in theta_w (v = R dtheta_w); the
    gravity Jacobian is the derivative of the gravity (central differences)."""
    robot = spatial_robot(name)
    view = robot.sagittal.at_heading(1.1)
    rng = np.random.default_rng(3)
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    qr = np.concatenate(([rng.uniform(-2, 2), rng.uniform(-0.3, 0.3)], rng.uniform(lo, hi)))
    vr = rng.uniform(-1, 1, view.n)
    c, nu = view.chart(qr, vr)
    M3, h3 = robot.dynamics(c, nu)
    keep = [0, *range(2, robot.n)]
    scale = np.ones(view.n)
    scale[0] = robot.R
    M, h = view.dynamics(qr, vr)
    np.testing.assert_allclose(M, M3[np.ix_(keep, keep)] * np.outer(scale, scale), atol=1e-12)
    np.testing.assert_allclose(h, h3[keep] * scale, atol=1e-12)
    eps = 1e-6
    fd = np.empty((view.n, view.n))
    for k in range(view.n):
        d = np.zeros(view.n)
        d[k] = eps
        fd[:, k] = (view.generalized_gravity(qr + d) - view.generalized_gravity(qr - d)) / (2 * eps)
    np.testing.assert_allclose(view.gravity_jacobian(qr), fd, rtol=0, atol=1e-6)
    cog3 = robot.arm_cog(c, nu)
    cog = view.arm_cog(qr, vr)
    np.testing.assert_allclose(cog.J, cog3.J[[0, 2]], rtol=0, atol=0)
    assert isinstance(robot.sagittal, SagittalView)
    state = State.from_arrays(c, nu)
    for got, want in zip(view.reduced(state), (qr, vr), strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
    with pytest.raises(RobotDescriptionError, match=rf"state\.q: the robot has {robot.n_arm} arm"):
        view.reduced(State(q=np.zeros(3), dq=np.zeros(3)))


@pytest.mark.parametrize("name", ["paper", "z1", "panda"])
def test_lean_acceleration_is_the_steady_acceleration_a_lean_buys(name):
    """Oracle (the arm held): accelerating at a with the pitch held at q0_eq + delta, the
    wheel and pitch rows of the reduced dynamics sum to (M_ww + M_w0) a / R + h_w + h_0 = 0
    (the motor's torque cancels), so a = -R (h_w + h_0) / (M_ww + M_w0) from Pinocchio's h
    at that pitch. A CoG task leans only the body: a lean buys less on a mounted arm."""
    robot = spatial_robot(name)
    view = robot.sagittal
    q = arm_posture(robot)
    q0_eq = view.static_equilibrium_pitch(q)
    qr = np.concatenate(([0.0, q0_eq], q))
    per_lean = view.lean_acceleration(qr, cog_held=False)
    delta = 1e-3
    tilted = np.concatenate(([0.0, q0_eq + delta], q))
    M, h = view.dynamics(tilted, None)
    a = -view.R * (h[0] + h[1]) / (M[0, 0] + M[0, 1])
    assert per_lean == pytest.approx(a / np.tan(delta), rel=2e-3)
    held = view.lean_acceleration(qr, cog_held=True)
    assert 0.0 < held < per_lean
    if name != "paper":  # measured: 0.23 g (Z1), 0.18 g (Panda) against 0.66-0.67 g
        assert held < 0.3 * robot.gravity < per_lean
