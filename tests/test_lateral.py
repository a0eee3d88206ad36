"""The lateral margin: its quasi-static normal forces against the exact plant's, the lean."""

from __future__ import annotations

import math

import numpy as np
import pytest
from control3d_helpers import robot_and_posture, run

from twmm_wbc.control.controller import Command
from twmm_wbc.control.lateral import LateralGains, LateralMargin
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.state import State


def _steady_turn(gains: LateralGains):
    robot, q = robot_and_posture("z1")
    state = State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm),
                         v=1.5)  # fmt: skip
    r = run(robot, state, lambda t: Command(v=1.5, w=1.0 if t > 0.5 else 0.0), 3.5,
            lateral=gains)  # fmt: skip
    assert not r.fallen and r.contact_event is None
    late = r.after(2.5)
    measured = float(np.mean(np.minimum(r.N_r, r.N_l)[late])) / r.N_static
    return r, late, measured


def test_margin_predicts_the_plants_normal_forces_and_the_lean_raises_it():
    """1.5 m/s at 1 rad/s: the inner wheel's share of its static N from the controller's
    quasi-static model is the exact plant's to 0.01; leaning the arm's CoG 8 cm into the turn
    raises it (measured 0.68 -> 0.78)."""
    r0, late0, upright = _steady_turn(LateralGains(y_range=0.0))
    assert float(np.mean(r0.log["margin"][late0])) == pytest.approx(upright, abs=0.01)
    r1, late1, leaning = _steady_turn(LateralGains())
    assert float(np.mean(r1.log["margin"][late1])) == pytest.approx(leaning, abs=0.01)
    assert float(np.mean(r1.log["y_cog"][late1])) > float(np.mean(r0.log["y_cog"][late0])) + 0.07
    assert leaning > upright + 0.05
    assert float(np.mean(r1.dpsi[late1])) == pytest.approx(1.0, abs=0.01)  # w kept


def test_yaw_rate_limit_formula():
    robot, q = robot_and_posture("z1")
    c = np.concatenate(([0.0] * 6, q))
    cog = robot.arm_cog(c, np.zeros(robot.n))
    lat = LateralMargin(robot, LateralGains(y_range=0.0, min_ratio=0.5))
    lat.reset(cog, can_lean=False)
    w_max = lat.update(cog, 0.0, 2.0, 0.0)
    _, H, _ = lat._com(cog, 0.0)
    a_max = 0.5 * robot.gravity * robot.W / 2.0 / H
    assert w_max == pytest.approx(a_max / 2.0)
    # at that w the predicted inner share is the margin asked (the CoG on the midplane)
    cog.pos[1] = 0.0
    lat.update(cog, 0.0, 2.0, w_max)
    assert lat.ratio == pytest.approx(0.5)
    assert math.isinf(LateralMargin(robot, LateralGains(limit_w=False)).w_max)


def test_settings_are_checked():
    with pytest.raises(TwmmInputError, match="y_range"):
        LateralGains(y_range=-0.1)
    with pytest.raises(TwmmInputError, match="min_ratio"):
        LateralGains(min_ratio=0.0)
