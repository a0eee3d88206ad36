"""The MJCF built from a robot's Pinocchio model: the same masses, axes, limits and motors."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

import mujoco
from spatial_helpers import ROBOTS, spatial_robot

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.sim.mujoco_model import MujocoOptions, mjcf_of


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
