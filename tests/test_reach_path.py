"""The planned CoG targets of a scenario (sim.run.reach_path): the base's nominal path, the frame
changes of a moving point, the end-effector path across windows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc.control.config import STATION_KEEPING
from twmm_wbc.sim.run.policy import initial_state
from twmm_wbc.sim.run.reach_path import (
    PlannedCoG,
    nominal_base,
    to_vehicle,
    to_vehicle_motion,
    to_world,
    to_world_motion,
)
from twmm_wbc.sim.scenario.parse import load_scenario


def test_frame_changes_round_trip_and_differentiate():
    rng = np.random.default_rng(5)
    pose, base_v, w, R = np.array([1.0, -0.5, 0.7]), np.array([0.3, 0.1]), 0.4, 0.2
    p, v, a = rng.normal(size=(3, 3))
    pw, vw, aw = to_world_motion(pose, base_v, w, R, p, v, a)
    back = to_vehicle_motion(pose, base_v, w, R, pw, vw, aw)
    for x, y in zip((p, v, a), back, strict=True):
        np.testing.assert_allclose(x, y, atol=1e-12)
    # the world velocity is the derivative of the point carried by the moving, turning frame
    # (constant base velocity and yaw rate: the neglected accelerations are zero)
    h = 1e-6

    def world(t):
        pz = np.array([pose[0] + base_v[0] * t, pose[1] + base_v[1] * t, pose[2] + w * t])
        return to_world(pz, R, p + v * t + 0.5 * a * t * t)

    np.testing.assert_allclose((world(h) - world(-h)) / (2 * h), vw, atol=1e-6)
    np.testing.assert_allclose((world(h) - 2 * world(0.0) + world(-h)) / h**2, aw, atol=1e-3)
    np.testing.assert_allclose(to_vehicle(pose, R, to_world(pose, R, p)), p, atol=1e-12)


def test_the_nominal_base_drives_the_shipped_2_m():
    sc = load_scenario("reach-while-driving")
    t, pose, lean = nominal_base(sc.control, initial_state(sc), sc.duration, STATION_KEEPING,
                                 9.81)  # fmt: skip
    assert pose[-1][0] == pytest.approx(2.0, abs=1e-3)
    assert np.allclose(pose[:, 1:], 0.0)
    # slowing at 0.15 m/s^2 leans back by about atan(0.15 / g) once the filter has settled
    # and the jerk-limited reference has caught up with the ramp (0.5 s time constant)
    k = np.searchsorted(t, 7.5)
    assert lean[k] == pytest.approx(-math.atan(0.15 / 9.81), rel=0.02)


def test_the_planned_path_is_continuous_across_its_windows():
    sc = load_scenario("reach-while-driving")
    from twmm_wbc.sim.run.plant3d_setup import build_plant

    robot = build_plant(sc).robot
    planned = PlannedCoG(sc.control, robot, initial_state(sc), STATION_KEEPING)
    seam = sc.control.ee[1].start
    before, after = planned.path(seam - 1e-6), planned.path(seam + 1e-6)
    assert np.linalg.norm(after - before) < 1e-5  # 0.3 m/s at most: 0.6 um across 2 us
    # at the end the world point is where the plan put the end effector, 0.35 m ahead of 2 m
    np.testing.assert_allclose(planned.path(sc.duration), (0.35, 0.0, 0.5), atol=2e-3)
    plan = planned.plan
    assert plan.residual < 1e-8
    assert np.ptp(plan.cog[:, 0]) > 0.05  # the CoG moves with the reach
