"""The CoG task as a QP: equivalence with the pseudo-inverse, bounds, fallbacks, backends."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import TwmmInputError
from twmm_wbc.control.planar_cog_qp import FAST_BACKENDS, QPCoGTask, installed_backends
from twmm_wbc.control.planar_cog_task import CoGTask

RNG = np.random.default_rng(5)
CASES = [("qp", b) for b in installed_backends()] + [
    ("qp-fast", b) for b in FAST_BACKENDS if b in installed_backends()
]


def test_several_backends_are_installed():
    assert {"osqp", "daqp"} <= set(installed_backends())


@pytest.mark.parametrize("kind, backend", CASES)
def test_qp_equals_pseudo_inverse_without_active_bounds(robot, kind, backend):
    task = QPCoGTask(robot, backend=backend, fast=kind == "qp-fast")
    wpi = CoGTask(3)
    checked = 0
    for _ in range(60):
        qr = np.concatenate((RNG.uniform(-0.5, 0.5, 2), RNG.uniform(-1.2, 1.2, 3)))
        vr = RNG.normal(size=5) * 0.2
        cog = robot.arm_cog(qr, vr)
        xdd = RNG.normal(size=2) * 0.5
        ref = wpi.solve(cog, xdd, qr, vr)
        lb, ub = task.bounds(qr[2:], vr[2:])
        if np.any(ref[1:] < lb) or np.any(ref[1:] > ub) or abs(ref[0]) > task.pitch_bound:
            continue
        got = task.solve(cog, xdd, qr, vr)
        assert task.status == "optimal"
        np.testing.assert_allclose(got, ref, atol=1e-6)
        checked += 1
    assert checked >= 40


def test_bounds_brake_before_the_limit(robot):
    task = QPCoGTask(robot, backend="daqp")
    up = robot.upper
    q = up - 0.01
    lb, ub = task.bounds(q, np.array([1.0, 1.0, 1.0]))
    assert np.all(ub < 0.0)  # moving towards the limit 10 mrad away: must decelerate
    lb, ub = task.bounds(np.zeros(3), np.zeros(3))
    assert np.all(lb < 0.0) and np.all(ub > 0.0)
    # crossed bounds (beyond the position limit and too fast) still give lb <= ub
    lb, ub = task.bounds(up + 0.1, -2 * np.pi * np.ones(3) - 1.0)
    assert np.all(lb <= ub)


def test_infeasible_task_falls_back_and_is_finite(robot):
    task = QPCoGTask(robot, backend="osqp", fast=True)
    qr = np.array([0.0, 0.0, -0.5, 1.5, 0.9])
    vr = np.zeros(5)
    cog = robot.arm_cog(qr, vr)
    task.set_torque_bounds(np.full(3, -1e-3), np.full(3, 1e-3))  # almost no torque
    x = task.solve(cog, np.array([5.0, 5.0]), qr, vr)
    assert task.status in ("soft", "clipped")
    assert np.all(np.isfinite(x))
    assert np.all(np.abs(x[1:]) <= 1e-3 + 1e-9)
    assert task.log()["qp_status"] > 0


def test_unknown_backend_lists_installed(robot):
    with pytest.raises(TwmmInputError, match="installed"):
        QPCoGTask(robot, backend="gurobi")
    with pytest.raises(TwmmInputError, match="fast path"):
        QPCoGTask(robot, backend="quadprog", fast=True)
