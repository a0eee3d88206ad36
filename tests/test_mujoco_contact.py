"""The wheel contacts read from MuJoCo: forces in the vehicle frame, point velocities, status."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

from spatial_helpers import arm_posture, spatial_robot

from twmm_wbc.robot.state import State
from twmm_wbc.sim.plant.contact import LIFT_OFF, OK, SLIP
from twmm_wbc.sim.plant.mujoco_plant import MujocoPlant


def _standing(psi: float = 0.0, **rates) -> MujocoPlant:
    robot = spatial_robot("paper")
    q = arm_posture(robot)
    plant = MujocoPlant(robot, mu=1.0)
    s = State(psi=psi, q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(3), **rates)
    plant.reset(s)
    return plant


def test_rolling_wheels_have_still_contact_points_and_carry_the_body():
    plant = _standing(psi=1.2, v=0.5, dpsi=0.4)
    assert np.max(np.abs(plant.wheels.point_velocities(1.2))) < 1e-12
    c = plant.wheels.contact(0.0)
    assert c.status == OK and c.N_r > 0.0 and c.N_l > 0.0


def test_a_sideways_slide_is_a_slip_seen_in_the_vehicle_frame():
    plant = _standing(psi=0.7)
    d = plant.data
    d.qvel[0:2] += 0.3 * np.array([-np.sin(0.7), np.cos(0.7)])  # 0.3 m/s to the left
    plant._mj.mj_forward(plant.model, d)
    vel = plant.wheels.point_velocities(0.7)
    assert np.allclose(vel[:, 1], 0.3, atol=1e-12) and np.allclose(vel[:, 0], 0.0, atol=1e-12)
    c = plant.wheels.contact(0.0)
    assert c.status == SLIP and c.wheel == "right"
    assert c.F_r[1] < 0.0 and c.F_l[1] < 0.0  # friction pushes back, to the right


def test_a_lifted_robot_has_no_contact():
    plant = _standing()
    plant.data.qpos[2] += 0.01
    plant._mj.mj_forward(plant.model, plant.data)
    c = plant.wheels.contact(0.0)
    assert c.status == LIFT_OFF and c.N_r == c.N_l == 0.0
