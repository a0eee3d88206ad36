"""Both formulations against the reduced dynamics, external forces, the chart mapping."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import State
from twmm_wbc.control.command import Torques
from twmm_wbc.sim import ExternalForce, Plant
from twmm_wbc.sim.plant.dynamics import PlantDynamics, rolling_jacobian
from twmm_wbc.sim.plant.sagittal import FORMULATIONS

RNG = np.random.default_rng(99)

#: both formulations of the plant must pass the physics checks
methods = pytest.mark.parametrize("method", ["rolling", "constrained"])


def table4_state(table4, q0=0.0):
    return State.planar(q0=q0, q=table4, dq=np.zeros(3))


@methods
def test_constrained_aba_equals_reduced_dynamics(robot, table4, method):
    """The plant (either formulation) and S^T M S qdd = S^T (tau - h) agree."""
    p = Plant(robot, method=method)
    for _ in range(20):
        st = State.planar(
            theta_w=RNG.normal(), x=0.0, q0=RNG.uniform(-1, 1), q=RNG.uniform(-1.5, 1.5, 3),
            dx=RNG.normal(), dq0=RNG.normal(), dq=RNG.normal(size=3),
        )  # fmt: skip
        st.x = robot.R * st.theta_w
        p.reset(st)
        tau_w, tau_arm = RNG.uniform(-5, 5), RNG.uniform(-1, 1, 3)
        qr, vr = robot.reduced(st)
        rhs = robot.generalized_torque(tau_w, tau_arm) - robot.nonlinear_effects(qr, vr)
        expected = np.linalg.solve(robot.mass_matrix(qr), rhs)
        np.testing.assert_allclose(
            p.acceleration(Torques.sagittal(tau_w, tau_arm)), expected, atol=1e-9
        )


@methods
def test_external_force_equals_generalized_force(robot, table4, method):
    """A horizontal push at the body CoM acts like J^T f on the reduced dynamics."""
    p = Plant(robot, method=method)
    st = table4_state(table4, 0.1)
    p.reset(st)
    base = p.acceleration(Torques.sagittal(0.0, np.zeros(3)))
    p.add_force(ExternalForce("body", (5.0, 0.0), start=0.0, duration=1.0))
    pushed = p.acceleration(Torques.sagittal(0.0, np.zeros(3)))
    qr, _ = robot.reduced(st)
    # the body CoM at (R theta_w + l0 sin q0, l0 cos q0): d x / d(theta_w, q0) = (R, l0 cos q0)
    gen = np.zeros(robot.n)
    gen[0] = 5.0 * robot.R
    gen[1] = 5.0 * 0.14 * np.cos(0.1)
    expected = base + np.linalg.solve(robot.mass_matrix(qr), gen)
    np.testing.assert_allclose(pushed, expected, atol=1e-9)
    # outside the window it is gone
    p.reset(st, t=2.0)
    np.testing.assert_allclose(p.acceleration(Torques.sagittal(0.0, np.zeros(3))), base, atol=1e-12)


@pytest.mark.parametrize("name", list(FORMULATIONS))
def test_chart_mapping_round_trip(robot, name):
    """to_full(from_full(z)) = z for a rolling full-chart vector, and theta_w follows y."""
    dyn = FORMULATIONS[name](robot)
    assert isinstance(dyn, PlantDynamics)
    qr = np.concatenate(([RNG.normal(), RNG.uniform(-1, 1)], RNG.uniform(-1.5, 1.5, 3)))
    full = robot.S @ qr
    z = np.zeros(dyn.nv)
    dyn.from_full(full, z)
    np.testing.assert_allclose(dyn.to_full(z), full, atol=1e-15)
    assert dyn.theta_w(z) == pytest.approx(qr[0], abs=1e-15)
    assert dyn.ix not in dyn.angular() and len(dyn.angular()) == dyn.nv - 1
    assert dyn.D.shape == (dyn.nv, dyn.nv)


def test_rolling_jacobian_is_the_rolling_constraint(robot):
    """A v = 0 exactly for the rolling velocities S vr, and not for a wheel that slips."""
    A = rolling_jacobian(robot)
    assert A.shape == (2, robot.model.nv)
    np.testing.assert_allclose(A @ robot.S, 0.0, atol=1e-15)
    slip = np.zeros(robot.model.nv)
    slip[robot.idx_wheels[0]] = 1.0
    assert abs((A @ slip)[0]) == pytest.approx(robot.R)
