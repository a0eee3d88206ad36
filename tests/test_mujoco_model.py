"""The MJCF built from a robot's Pinocchio model: the same masses, axes, limits and motors."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

import mujoco
from spatial_helpers import ROBOTS, spatial_robot

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.sim.plant.mujoco_model import MujocoOptions, mjcf_of
from twmm_wbc.sim.plant.terrain import Bump, Terrain


@pytest.mark.parametrize("name", ROBOTS)
def test_the_mujoco_model_is_the_pinocchio_model(name):
    robot = spatial_robot(name)
    m = mujoco.MjModel.from_xml_string(mjcf_of(robot, mu=0.7))
    assert mujoco.mj_getTotalmass(m) == pytest.approx(robot.total_mass, rel=1e-12)
    assert m.nu == 2 + robot.n_arm and m.nv == 6 + 2 + robot.n_arm
    limits = np.concatenate((robot.wheel_effort, robot.arm_effort))
    assert np.allclose(m.actuator_ctrlrange[:, 1], limits) and np.all(m.actuator_ctrllimited)
    for k, joint in enumerate(robot.arm_joint_names):
        assert np.allclose(m.jnt_range[m.joint(joint).id], (robot.lower[k], robot.upper[k]))
    assert np.allclose(m.geom_friction[m.geom("floor").id][0], 0.7)
    # the arm's CoG at the zero posture: MuJoCo's subtree centre of mass against Pinocchio's
    d = mujoco.MjData(m)
    d.qpos[2] = robot.R
    mujoco.mj_forward(m, d)
    com = robot.total_com(np.zeros(robot.nc))
    assert np.allclose(d.subtree_com[m.body("body").id], com, atol=1e-12)


def test_options_off_the_menu_name_the_field():
    for field, value in (("integrator", "leapfrog"), ("timestep", 0.0), ("impratio", 0.5),
                         ("iterations", -1)):  # fmt: skip
        with pytest.raises(TwmmInputError, match=field):
            MujocoOptions(**{field: value}).check()


def _floor_height(m, x: float) -> float:
    """The floor's height [m] at (x, 0) found by a ray cast down from 10 m (the robot's
    geoms excluded: only the world's static geoms)."""
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    geom = np.zeros(1, dtype=np.int32)
    dist = mujoco.mj_ray(m, d, np.array([x, 0.0, 10.0]), np.array([0.0, 0.0, -1.0]), None, 1,
                         m.body("body").id, geom)  # fmt: skip
    return 10.0 - dist


def test_the_floor_geoms_are_the_terrain():
    """The ray-cast height of the built floor equals Terrain.height: flat before slope_x, the
    ramp's rise (up and down) after it, a bump's top over its length; flat, the floor is
    the plane alone (the model of before the terrain)."""
    robot = spatial_robot("paper")
    assert mjcf_of(robot, 0.7) == mjcf_of(robot, 0.7, terrain=Terrain())
    for terrain in (Terrain(5.0, 0.5, (Bump(0.01, -0.5, 0.2),)), Terrain(-8.0, 1.0)):
        m = mujoco.MjModel.from_xml_string(mjcf_of(robot, 0.7, terrain=terrain))
        for x in (-0.45, -0.2, 0.4, 0.9, 1.7, 3.0):
            assert _floor_height(m, x) == pytest.approx(terrain.height(x), abs=1e-9)
        assert np.allclose(m.geom_friction[m.geom("floor").id][0], 0.7)
