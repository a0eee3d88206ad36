"""Start postures (twmm_wbc.control.posture): a posture outside the joint limits, or one at which
the CoG task is singular, is an input error naming the key, from the check and from the
controllers' reset (not numpy's LinAlgError on the first tick)."""

from __future__ import annotations

import numpy as np
import pytest
from spatial_helpers import spatial_robot

from twmm_wbc import Controller, State, load_robot
from twmm_wbc.control.posture import SINGULAR, check_posture, task_singular_values
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.sim.plant.sagittal_model import sagittal_model

TABLE4 = np.radians([-30.0, 88.0, 55.0])


def test_the_straight_arm_is_singular_and_table4_is_not():
    robot = sagittal_model(load_robot())
    s_straight, _ = task_singular_values(robot, np.zeros(3))
    s_table4, _ = task_singular_values(robot, TABLE4)
    assert s_straight < 1e-12 and s_table4 > 50 * SINGULAR
    check_posture(robot, TABLE4)  # no error
    with pytest.raises(TwmmInputError, match=r"q_deg: the CoG task is singular at \[0, 0, 0\]"):
        check_posture(robot, np.zeros(3))
    check_posture(robot, np.zeros(3), cog_task=False)  # the posture held: no CoG task


def test_a_posture_outside_the_limits_is_refused_naming_the_joint():
    robot = spatial_robot("z1")
    q = robot.ready.copy()
    q[5] = np.radians(170.0)
    with pytest.raises(TwmmInputError, match=r"start\[5\]: must be in \[-160, 160\] deg .* 170"):
        check_posture(robot, q, key="start")
    check_posture(robot, q, key="start", limits=False)  # a measurement may be past a limit


def test_a_singular_start_is_an_input_error_of_the_controllers_reset():
    planar = Controller(load_robot(), sagittal=True, arm_task="cog")
    with pytest.raises(TwmmInputError, match=r"measurement\.q: the CoG task is singular"):
        planar.reset(State.planar(q=np.zeros(3), dq=np.zeros(3)))
    Controller(load_robot(), sagittal=True).reset(State.planar(q=np.zeros(3), dq=np.zeros(3)))
    spatial = Controller(spatial_robot("paper"))
    with pytest.raises(TwmmInputError, match=r"measurement\.q: the CoG task is singular"):
        spatial.reset(State(q=np.zeros(3), dq=np.zeros(3)))
