"""The 3D CoG task as a QP ("cog-qp"): the pseudo-inverse without active bounds, for every
backend; the joint position, velocity and torque limits; the end-effector task over it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from control3d_helpers import reach_while_driving, robot_and_posture

from twmm_wbc import TwmmInputError
from twmm_wbc.control.cog_qp import SpatialQPCoGTask, installed_backends
from twmm_wbc.control.cog_task import SpatialCoGTask
from twmm_wbc.control.config import ControllerConfig
from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.control.qp_solvers import FAST_BACKENDS
from twmm_wbc.robot.state import State
from twmm_wbc.sim.plant.exact import Plant3D

CASES = [(False, b) for b in installed_backends()] + [
    (True, b) for b in FAST_BACKENDS if b in installed_backends()
]
IDS = [f"{'qp-fast' if fast else 'qp'}:{b}" for fast, b in CASES]
#: the robots and their task rows: the spatial arms (3 rows), the paper's planar arm (x, z)
ROBOTS = (("z1", (0, 1, 2)), ("panda", (0, 1, 2)), ("paper", (0, 2)))


def _tick(robot, q_arm, rng):
    """The arm CoG terms, (q0, arm) angles and rates at a state near ``q_arm``."""
    c = np.zeros(robot.nc)
    c[3] = rng.uniform(-0.02, 0.02)
    c[6:] = q_arm + rng.uniform(-0.01, 0.01, robot.n_arm)
    nu = np.zeros(robot.n)
    nu[2:] = rng.normal(size=robot.n - 2) * 0.02
    return robot.arm_cog(c, nu), np.concatenate(([c[3]], c[6:])), nu[2:].copy()


def _inside(task, x, q, dq) -> bool:
    lb, ub = task.bounds(q[1:], dq[1:])
    return bool(np.all(x[1:] >= lb) and np.all(x[1:] <= ub) and abs(x[0]) <= task.pitch_bound)


@pytest.mark.parametrize("name, rows", ROBOTS, ids=[r[0] for r in ROBOTS])
@pytest.mark.parametrize("fast, backend", CASES, ids=IDS)
def test_qp_equals_pseudo_inverse_per_tick(name, rows, fast, backend):
    """With no bound active the QP's solution is the pseudo-inverse's to 1e-6, tick by tick
    at random states (the workspace DOB restarted at each, for both tasks at once)."""
    robot, q_arm = robot_and_posture(name)
    rng = np.random.default_rng(3)
    qp = SpatialQPCoGTask(robot, rows, backend=backend, fast=fast)
    wpi = SpatialCoGTask(robot.n_arm, rows)
    cog, _, _ = _tick(robot, q_arm, np.random.default_rng(0))
    qp.reset(cog, q_arm)
    wpi.reset(cog, q_arm)
    checked = 0
    for _ in range(40):
        cog, q, dq = _tick(robot, q_arm, rng)
        qp.wdob.reset(cog.vel[qp.rows], rng.normal(size=qp.m) * 0.1)
        wpi.wdob.state[:] = qp.wdob.state
        ref = wpi.step(cog, q, dq).copy()
        got = qp.step(cog, q, dq)
        if not _inside(qp, ref, q, dq):
            continue
        assert qp.status == "optimal"
        np.testing.assert_allclose(got, ref, rtol=0.0, atol=1e-6)
        np.testing.assert_allclose(qp.wdob.state, wpi.wdob.state, rtol=0.0, atol=1e-9)
        checked += 1
    assert checked >= 30, checked


def _closed_loop(name: str, duration: float, **options):
    """The controller on the exact plant, the CoG x on a 1.5 cm sine at 0.5 Hz, standing
    (velocity mode, v = 0); returns the torques per tick, the qp_status and the controller."""
    robot, q = robot_and_posture(name)
    state0 = State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm))
    plant = Plant3D(robot, mu=None)
    plant.reset(state0)
    ctrl = Controller(robot, **options)
    ctrl.reset(state0)
    x0 = float(robot.arm_cog(state0.chart(), state0.rates()).pos[0])
    n = round(duration / plant.dt)
    taus, status = np.empty((n, 2 + robot.n_arm)), np.zeros(n)
    for k in range(n):
        w = 2.0 * math.pi * 0.5
        t = k * plant.dt
        cmd = Command(v=0.0, x_cog=x0 + 0.015 * math.sin(w * t),
                             dx_cog=0.015 * w * math.cos(w * t))  # fmt: skip
        tau = ctrl.step(plant.state, cmd)
        status[k] = ctrl.log().get("qp_status", 0.0)
        taus[k] = (tau.tau_r, tau.tau_l, *tau.tau_arm)
        plant.step(tau)
    return taus, status, ctrl


@pytest.mark.parametrize("name", ["z1", "panda", "paper"])
def test_qp_equals_pseudo_inverse_in_closed_loop(name):
    """Over 0.5 s on the exact plant no bound is active and "cog-qp" gives the "cog" torques
    to 1e-6 for every backend, fast and through qpsolvers."""
    ref, _, _ = _closed_loop(name, 0.5)
    for fast, backend in CASES:
        got, status, ctrl = _closed_loop(name, 0.5, arm_task="cog-qp", qp_backend=backend,
                                         qp_fast=fast)  # fmt: skip
        assert ctrl._task.solver == f"{'qp-fast' if fast else 'qp'}:{backend}"
        assert np.all(status == 0.0), (backend, fast)
        np.testing.assert_allclose(got, ref, rtol=0.0, atol=1e-6, err_msg=f"{backend} {fast}")


def _move(name: str, duration: float = 3.0, **options):
    """Move the CoG 6 cm forward and 4 cm down over 1 s (standing); the joint angles, the
    qp_status and the CoG error per tick, the controller and the plant."""
    robot, q = robot_and_posture(name)
    state0 = State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm))
    plant = Plant3D(robot, mu=None)
    plant.reset(state0)
    ctrl = Controller(robot, **options)
    ctrl.reset(state0)
    p0 = robot.arm_cog(state0.chart(), state0.rates()).pos.copy()
    n = round(duration / plant.dt)
    Q, status = np.empty((n, robot.n_arm)), np.zeros(n)
    for k in range(n):
        s = min(k * plant.dt / 1.0, 1.0)
        sm = 3 * s * s - 2 * s**3
        tau = ctrl.step(plant.state, Command(v=0.0, x_cog=p0[0] + 0.06 * sm,
                                                    z_cog=p0[2] - 0.04 * sm))  # fmt: skip
        status[k] = ctrl.log().get("qp_status", 0.0)
        plant.step(tau)
        Q[k] = plant.state.q
        if ctrl.fallen:
            break
    return q, Q, status, ctrl, plant


@pytest.mark.parametrize("name", ["z1", "panda"])
def test_tightened_limit_is_respected_in_closed_loop(name):
    """The pseudo-inverse drives the joint that moves most through a limit tightened to half
    its excursion; the QP holds the joint at the limit and the robot stays balanced."""
    q, Q, _, _, _ = _move(name)
    d = Q - q
    j = int(np.argmax(np.max(np.abs(d), axis=0)))
    sign = float(np.sign(d[np.argmax(np.abs(d[:, j])), j]))
    limit = q[j] + sign * 0.5 * float(np.max(np.abs(d[:, j])))
    assert np.max(sign * (Q[:, j] - limit)) > 0.1  # the pseudo-inverse crosses it by > 0.1 rad
    robot, _ = robot_and_posture(name)
    lower, upper = robot.lower.copy(), robot.upper.copy()
    (upper if sign > 0 else lower)[j] = limit
    _, Q2, _, ctrl, plant = _move(name, arm_task="cog-qp", joint_lower=tuple(lower),
                                  joint_upper=tuple(upper))  # fmt: skip
    assert not ctrl.fallen and plant.contact_event is None
    beyond = float(np.max(sign * (Q2[:, j] - limit)))
    # the bound is on the commanded acceleration, which the joint DOB (on the inverse
    # dynamics' residual, 1 rad/s) tracks with an error: measured z1 4 mrad short of the
    # limit, the panda 5.4 mrad past it (0.3 deg; the pseudo-inverse: 0.43 rad)
    assert beyond < 1e-2, beyond
    assert beyond > -1e-2  # it reached the limit (the bound was active)
    # balanced: the pitch at rest at the end
    assert abs(plant.state.dq0) < 0.05, plant.state.dq0
    assert abs(plant.state.v) < 0.05, plant.state.v


def _limited_tick(name: str):
    robot, q_arm = robot_and_posture(name)
    task = SpatialQPCoGTask(robot, (0, 1, 2), backend="daqp")
    wpi = SpatialCoGTask(robot.n_arm, (0, 1, 2))
    rng = np.random.default_rng(7)
    cog, _, _ = _tick(robot, q_arm, rng)
    task.reset(cog, q_arm)
    wpi.reset(cog, q_arm)
    return robot, task, wpi, rng, q_arm


def _exact(task, x):
    """The task residual |J x - b| of the last tick [m/s^2]."""
    return float(np.max(np.abs(task._J @ x - task._work[2])))


def test_velocity_bound_is_respected_when_active():
    """A velocity limit tightened so that the pseudo-inverse's acceleration of the joint that
    accelerates most would take it past the limit within T_v: the QP keeps dq + a T_v inside
    every limit, and the CoG task exact where the task can be met inside them."""
    robot, task, wpi, rng, q_arm = _limited_tick("panda")
    hits = checked = 0
    for _ in range(30):
        cog, q, dq = _tick(robot, q_arm, rng)
        wpi.wdob.state[:] = task.wdob.state
        ref = wpi.step(cog, q, dq).copy()
        j = int(np.argmax(np.abs(ref[1:])))
        vmax = abs(dq[1 + j] + 0.8 * ref[1 + j] * task.Tv)  # 80 % of the step the WPI asks
        if vmax <= abs(dq[1 + j]) + 1e-3:
            continue
        task.vmax[:] = robot.velocity_limit
        task.vmax[j] = vmax
        x = task.step(cog, q, dq).copy()
        assert abs(dq[1 + j] + ref[1 + j] * task.Tv) > vmax + 1e-3  # the WPI would cross it
        vel = dq[1:] + x[1:] * task.Tv
        assert np.all(np.abs(vel) <= task.vmax + 1e-6)
        checked += 1
        if task.status == "optimal":  # else the task cannot be met inside the limits (soft)
            assert _exact(task, x) < 1e-6
            hits += 1
    assert checked >= 20 and hits >= 0.6 * checked, (checked, hits)


def test_torque_bound_is_respected_when_active():
    """Through the joint DOB's model tau = Mn a + d_hat + feed-forward, a torque limit the
    pseudo-inverse's acceleration of the joint that accelerates most exceeds (the limit allows
    80 % of its acceleration): the QP keeps the modelled torques inside and the CoG task
    exact."""
    robot, task, wpi, rng, q_arm = _limited_tick("panda")
    n = robot.n_arm
    d_hat, nominal, ff = np.zeros(n), np.full(n, 0.05), np.zeros(n)
    effort = np.full(n, 10.0)
    task.use_torque_model(d_hat, nominal, effort, ff)
    hits = 0
    for _ in range(30):
        cog, q, dq = _tick(robot, q_arm, rng)
        wpi.wdob.state[:] = task.wdob.state
        ref = wpi.step(cog, q, dq).copy()
        j = int(np.argmax(np.abs(ref[1:])))
        sj = np.sign(ref[1 + j])
        d_hat[:] = 0.0
        ff[:] = 0.0
        ff[j] = -0.5 * sj  # the feed-forward counts
        d_hat[j] = sj * (effort[j] - 0.8 * nominal[j] * abs(ref[1 + j])) - ff[j]
        x = task.step(cog, q, dq).copy()
        assert abs(nominal[j] * ref[1 + j] + d_hat[j] + ff[j]) > effort[j] + 1e-3  # WPI: beyond
        tau = nominal * x[1:] + d_hat + ff
        assert np.all(np.abs(tau) <= effort + 1e-6)
        if task.status == "optimal":  # else the task cannot be met inside the limits (soft)
            assert _exact(task, x) < 1e-6
            hits += 1
    assert hits >= 18, hits


def test_controller_bounds_the_torques_through_the_joint_dob():
    """The controller hands the QP the joint DOB's estimate and nominal inertias (the
    arrays it updates) and, with the inverse dynamics, its feed-forward."""
    robot, _ = robot_and_posture("z1")
    ctrl = Controller(robot, arm_task="cog-qp")
    d_hat, nominal, effort = ctrl._task._torque_model
    assert d_hat is ctrl.joint_dob.d_hat and nominal is ctrl.joint_dob.nominal
    assert ctrl._task._offset is ctrl._tau_ff
    np.testing.assert_array_equal(effort, robot.arm_effort)
    dob = Controller(robot, arm_task="cog-qp", arm_torque="dob")
    assert dob._task._offset is None


def test_bad_options_name_the_field():
    with pytest.raises(TwmmInputError, match=r"qp_backend: 'gurobi'.*allowed: \["):
        ControllerConfig(arm_task="cog-qp", qp_backend="gurobi")
    with pytest.raises(TwmmInputError, match=r"qp_backend: 'quadprog'.*fast path"):
        ControllerConfig(arm_task="cog-qp", qp_backend="quadprog")
    ControllerConfig(arm_task="cog-qp", qp_backend="quadprog", qp_fast=False)
    for bad in (0.0, -0.1):
        with pytest.raises(TwmmInputError, match="limit_horizon"):
            ControllerConfig(arm_task="cog-qp", limit_horizon=bad)
    with pytest.raises(TwmmInputError, match="qp_fast"):
        ControllerConfig(arm_task="cog-qp", qp_fast="yes")
    robot, _ = robot_and_posture("z1")
    with pytest.raises(TwmmInputError, match="joint_upper"):
        Controller(robot, arm_task="cog-qp", joint_upper=(1.0, 2.0))
    with pytest.raises(TwmmInputError, match="backend"):
        SpatialQPCoGTask(robot, (0, 1, 2), backend="gurobi")


def test_default_backend_is_daqp():
    assert ControllerConfig().qp_backend == "daqp"  # installed here


def test_ee_task_over_the_qp_equals_the_prioritized_solution():
    """With the end-effector task active and no bound active, "cog-qp" limits the
    prioritized solution (CoG pseudo-inverse + the end effector's correction) and returns it:
    the same run as "cog" to 1e-6."""
    ref, err_ref, moved = reach_while_driving(duration=1.0)
    got, err, _ = reach_while_driving(duration=1.0, arm_task="cog-qp")
    assert not got.fallen
    assert np.linalg.norm(moved) > 0.05  # the end-effector task moved the arm (7 cm offset)
    np.testing.assert_allclose(err, err_ref, rtol=0.0, atol=1e-6)
    for sig in ("q0", "x", "y", "psi", "v"):
        np.testing.assert_allclose(getattr(got, sig), getattr(ref, sig), rtol=0.0, atol=1e-6)
