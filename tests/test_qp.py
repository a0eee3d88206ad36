"""The CoG task as a QP on the paper robot (x and z rows): the backends, the bounds, the
fallbacks (the pseudo-inverse equivalence for every backend: tests/test_cog_qp3d.py)."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import TwmmInputError, load_robot
from twmm_wbc.control.cog_qp import SpatialQPCoGTask, installed_backends

ROWS = (0, 2)  # the paper's arm moves its CoG in the sagittal plane only


@pytest.fixture(scope="module")
def paper():
    return load_robot()


def test_several_backends_are_installed():
    assert {"osqp", "daqp"} <= set(installed_backends())


def test_bounds_brake_before_the_limit(paper):
    task = SpatialQPCoGTask(paper, ROWS, backend="daqp")
    up = paper.upper
    q = up - 0.01
    lb, ub = task.bounds(q, np.array([1.0, 1.0, 1.0]))
    assert np.all(ub < 0.0)  # moving towards the limit 10 mrad away: must decelerate
    lb, ub = task.bounds(np.zeros(3), np.zeros(3))
    assert np.all(lb < 0.0) and np.all(ub > 0.0)
    # crossed bounds (beyond the position limit and too fast) still give lb <= ub
    lb, ub = task.bounds(up + 0.1, -2 * np.pi * np.ones(3) - 1.0)
    assert np.all(lb <= ub)


def test_infeasible_task_falls_back_and_is_finite(paper):
    task = SpatialQPCoGTask(paper, ROWS, backend="osqp", fast=True)
    c = np.zeros(paper.nc)
    c[6:] = (-0.5, 1.5, 0.9)
    nu = np.zeros(paper.n)
    cog = paper.arm_cog(c, nu)
    task.reset(cog, c[6:])
    task._cmd[:2] += 5.0 / task.gains.kp  # x_ddot_ref = 5 m/s^2 in each row (the PD's)
    task.set_torque_bounds(np.full(3, -1e-3), np.full(3, 1e-3))  # almost no torque
    x = task.step(cog, np.concatenate(([0.0], c[6:])), nu[2:])
    assert task.status in ("soft", "clipped")
    assert np.all(np.isfinite(x))
    assert np.all(np.abs(x[1:]) <= 1e-3 + 1e-9)
    assert task.log()["qp_status"] > 0


def test_unknown_backend_lists_installed(paper):
    with pytest.raises(TwmmInputError, match="installed"):
        SpatialQPCoGTask(paper, ROWS, backend="gurobi")
    with pytest.raises(TwmmInputError, match="fast path"):
        SpatialQPCoGTask(paper, ROWS, backend="quadprog", fast=True)
