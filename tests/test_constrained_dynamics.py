"""The constrained reference: its constraint force keeps every wheel rolling."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from twmm_wbc.sim import ExternalForce
from twmm_wbc.sim.plant.constrained_dynamics import ConstrainedDynamics

RNG = np.random.default_rng(99)


def test_constraint_force_keeps_the_acceleration_rolling(robot):
    """A a = 0 (with A v = 0 the rolling holds to second order), with friction and a push on a
    wheel rim; plain ABA, without the constraint force, would let the wheels slip."""
    dyn = ConstrainedDynamics(robot, arm_damping=0.05, wheel_damping=0.3)
    dyn.forces.append(ExternalForce("left_wheel", (3.0, 2.0), 0.0, 1.0, point=(0.0, 0.0, -0.2)))
    for t in (0.5, 2.0):  # the push on, then off
        qr = np.concatenate(([RNG.normal(), RNG.uniform(-1, 1)], RNG.uniform(-1.5, 1.5, 3)))
        y, v = robot.S @ qr, robot.S @ RNG.normal(size=5)
        tau = RNG.normal(size=dyn.nv)
        a = dyn.acceleration(y, v, tau.copy(), t)
        np.testing.assert_allclose(dyn.A @ a, 0.0, atol=1e-9)
        free = pin.aba(dyn.model, dyn.data, robot.chart_to_q(y), v, tau)
        assert np.abs(dyn.A @ free).max() > 1e-3
