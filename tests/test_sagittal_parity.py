"""The planar robot is the sagittal view of the 3D one, closed loop: the 3D controller on the 3D
plant, driving the paper robot straight (psi = 0, equal wheels), reproduces the planar
controller on the planar plant tick for tick in pitch mode, with the backstepping balancer and
with the PD and the LQR.

This is the equivalence the one-stack work rests on (the planar stack can become a view of the
3D one only while it holds). Velocity mode and ``coupling="model"`` are left out on purpose:
there the two controllers differ today (the 3D velocity loop follows a moving equilibrium with a
feed-forward, the 3D exact coupling drops the yaw column), which the one-stack work must settle.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc import PhysicalState, load_robot, load_spatial_robot
from twmm_wbc.controller import Command, WholeBodyController
from twmm_wbc.sim import Plant
from twmm_wbc.sim.plant3d import Plant3D
from twmm_wbc.spatial_controller import SpatialCommand, SpatialWholeBodyController
from twmm_wbc.spatial_state import SpatialState

TABLE4 = np.radians([-30.0, 88.0, 55.0])
DT = 1e-3


def _windowed_sine(amplitude: float, t: float, start: float, stop: float) -> tuple:
    """(value, rate, acceleration) of amplitude * sin(0.2 pi (t - start)) in [start, stop)."""
    if not start <= t < stop:
        return 0.0, 0.0, 0.0
    w = 2.0 * math.pi * 0.1
    s = w * (t - start)
    return amplitude * math.sin(s), amplitude * w * math.cos(s), -amplitude * w * w * math.sin(s)


def _exp1_fields(t: float, z0: float) -> dict:
    x, dx, ddx = _windowed_sine(0.048, t, 3.0, 8.0)  # exp1's CoG half-sine
    return dict(q0=0.0, dq0=0.0, ddq0=0.0, x_cog=x, dx_cog=dx, ddx_cog=ddx, z_cog=z0)


def _exp2_fields(t: float, z0: float) -> dict:
    q0, dq0, ddq0 = _windowed_sine(math.radians(6.0), t, 3.0, 18.0)  # exp2's pitch sine
    return dict(q0=q0, dq0=dq0, ddq0=ddq0)


CASES = {
    "exp1 (cog)": ("cog", _exp1_fields, 12.0, {}),
    "exp2 (hold)": ("hold", _exp2_fields, 8.0, {}),
    "exp1 (cog-qp, daqp)": ("cog-qp", _exp1_fields, 6.0, {"qp_backend": "daqp"}),
    # the baselines: the same registered parts, built from the planar robot and from the 3D
    # robot's sagittal view (the LQR linearised at the start posture by each)
    "exp2 (hold, pd)": ("hold", _exp2_fields, 8.0, {"balancer": "pd"}),
    "exp2 (hold, lqr)": ("hold", _exp2_fields, 8.0, {"balancer": "lqr"}),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_3d_stack_on_the_paper_robot_reproduces_the_planar_closed_loop(case):
    arm_task, fields, duration, extra = CASES[case]
    common = dict(arm_task=arm_task, arm_torque="dob", **extra)

    robot = load_robot()
    plant = Plant(robot, dt=DT)
    start = PhysicalState(q=TABLE4, dq=np.zeros(3))
    plant.reset(start)
    ctrl = WholeBodyController(robot, estimator=None, **common)
    ctrl.reset(start)
    z0 = float(robot.arm_cog(*robot.reduced(start)).pos[1])

    robot3 = load_spatial_robot()
    plant3 = Plant3D(robot3, dt=DT, mu=None)
    start3 = SpatialState(q0=0.0, q=TABLE4, dq=np.zeros(3))
    plant3.reset(start3)
    ctrl3 = SpatialWholeBodyController(robot3, **common)
    ctrl3.reset(start3)

    n = round(duration / DT)
    planar = np.empty((n, 5))
    spatial = np.empty((n, 5))
    for k in range(n):
        f = fields(k * DT, z0)
        tau = ctrl.step(plant.state, Command(**f))
        plant.step(tau)
        tau3 = ctrl3.step(plant3.state, SpatialCommand(**f))
        plant3.step(tau3)
        s, s3 = plant.state, plant3.state
        planar[k] = (s.x, s.q0, s.q[0], tau.tau_w, tau.tau_arm[1])
        spatial[k] = (s3.x, s3.q0, s3.q[0], tau3.tau_r + tau3.tau_l, tau3.tau_arm[1])
        assert s3.y == 0.0 and s3.psi == 0.0  # straight: the sagittal view
    assert not ctrl.fallen and not ctrl3.fallen
    assert np.ptp(planar[:, 0]) > 0.5  # the base moved: a comparison of motion, not of rest
    # x [m], q0 [rad], q1 [rad], tau_w [N m], tau2 [N m]: equal to rounding (1e-14 measured)
    np.testing.assert_allclose(spatial, planar, rtol=0.0, atol=1e-10)
