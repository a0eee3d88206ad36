"""The CoG task: the paper's planar task (its NumPy oracle) as its 2-row case, the closed-form
3-row solve."""

from __future__ import annotations

import numpy as np
import pytest
from control3d_helpers import robot_and_posture
from oracles import CoGTaskOracle
from spatial_helpers import spatial_robot

from twmm_wbc import load_robot
from twmm_wbc.control.cog_kernels import CoGGains, check_solvable
from twmm_wbc.control.cog_task import (
    TASK_ROWS,
    SpatialCoGTask,
    task_rows,
    wpi_solve3,
)
from twmm_wbc.control.command import Command
from twmm_wbc.control.controller import Controller
from twmm_wbc.control.observers import D_HAT
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.state import State
from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.plant.sagittal_model import sagittal_model


def test_two_rows_give_the_planar_tasks_accelerations():
    """The paper's robot in 3D, the x and z rows: the same joint accelerations as the paper's
    planar task (the NumPy oracle of eq. 46-54) on the planar model's CoG terms, tick after tick
    (workspace DOB and null space included)."""
    planar, spatial = sagittal_model(load_robot()), spatial_robot("paper")
    rng = np.random.default_rng(3)
    p_task = CoGTaskOracle()
    s_task = SpatialCoGTask(3, (0, 2))
    assert s_task.null == "manipulability"
    q = np.radians([-30.0, 88.0, 55.0])
    first = True
    for _ in range(20):
        q0, dq0 = rng.uniform(-0.2, 0.2), rng.uniform(-0.5, 0.5)
        q = q + rng.uniform(-0.05, 0.05, 3)
        dq = rng.uniform(-1.0, 1.0, 3)
        x, v = rng.uniform(-1, 1), rng.uniform(-1, 1)
        meas = State.planar(x=x, theta_w=x / planar.R, q0=q0, q=q, dx=v, dq0=dq0, dq=dq)
        qr, vr = planar.reduced(meas)
        terms = planar.terms(qr, vr)
        c = np.concatenate(([0.0, 0.0, 0.3, q0, 1.0, 2.0], q))
        nu = np.concatenate(([v, 0.4, dq0], dq))
        cog3 = spatial.arm_cog(c, nu)
        np.testing.assert_allclose(cog3.pos[[0, 2]], terms.cog.pos, atol=1e-12)
        if first:  # both hold the CoG at "reset"
            p_task.reset(terms.cog.vel)
            s_task.reset(cog3, q)
            first = False
        cmd = np.array([0.05, 0.4, 0.01, -0.02, 0.3, 0.1])
        want = p_task.step(terms.cog, vr[1:], cmd)
        s_task._cmd[:] = cmd
        got = s_task.step(cog3, np.concatenate(([q0], q)), nu[2:])
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(s_task.wdob.d_hat, p_task.d_hat, rtol=1e-9, atol=1e-9)


def test_three_row_solve_is_the_weighted_pseudo_inverse():
    rng = np.random.default_rng(0)
    for n1 in (4, 7, 8):
        J = rng.normal(size=(3, n1))
        w_inv = np.concatenate(([1e-3], rng.uniform(0.5, 2.0, n1 - 1)))
        b, qn = rng.normal(size=3), rng.normal(size=n1)
        Wi = np.diag(w_inv)
        Jp = Wi @ J.T @ np.linalg.inv(J @ Wi @ J.T)
        for project in (True, False):
            out = np.empty(n1)
            det = wpi_solve3(J, w_inv, b, qn, project, out)
            check_solvable(det)
            want = Jp @ (b - J @ qn) + qn if project else Jp @ b + qn
            np.testing.assert_allclose(out, want, rtol=1e-10, atol=1e-12)
            np.testing.assert_allclose(J @ out, b + (0 if project else J @ qn), atol=1e-10)


def test_three_row_solve_refuses_a_singular_task():
    J = np.zeros((3, 5))
    J[0, 1] = J[2, 2] = 1.0  # no lateral row: the paper's arm
    out = np.ones(5)
    det = wpi_solve3(J, np.ones(5), np.ones(3), np.zeros(5), True, out)
    assert not out.any()
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        check_solvable(det)


@pytest.mark.parametrize("rows", [(0, 1, 2), (0, 1)])
def test_three_rows_meet_the_workspace_reference(rows):
    """On a spatial arm the solution realises x_ddot_ref + d_hat exactly: J qdd + dJ dq, on
    the three rows and on the balance's x, y ("xy": the height left free)."""
    robot = spatial_robot("z1")
    rng = np.random.default_rng(1)
    task = SpatialCoGTask(robot.n_arm, rows)
    assert task.null == "posture"  # the planar manipulability only for the planar x, z
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    q = 0.5 * (lo + hi) + rng.uniform(-0.2, 0.2, robot.n_arm)
    c = np.concatenate(([0.0, 0.0, 0.0, 0.05, 0.0, 0.0], q))
    nu = rng.uniform(-0.5, 0.5, robot.n)
    cog = robot.arm_cog(c, nu)
    task.reset(cog, q)
    r = list(rows)
    task._cmd[: len(r)] = cog.pos[r] + np.array([0.01, -0.02, 0.005])[r]
    qdd = task.step(cog, np.concatenate(([c[3]], q)), nu[2:])
    want = task.x_ddot_ref + task.wdob.d_hat
    np.testing.assert_allclose(cog.J[r] @ qdd + cog.dJdq[r], want, atol=1e-9)
    assert abs(qdd[0]) < 1e-2 * np.max(np.abs(qdd[1:]))  # the pitch weighted out


def test_a_joint_the_task_drives_into_its_limit_is_locked():
    """A Z1 joint on its upper limit that the solution would drive further up is locked for
    the tick: its acceleration is 0 and the task's rows are still met by the other joints
    (the workspace DOB is told what the arm can make); commanded the other way it is free
    again, and the weights of the tick are the nominal ones."""
    robot = spatial_robot("z1")
    q = np.radians([0.0, 140.0, -100.0, 20.0, 0.0, 0.0])
    c = np.concatenate(([0.0, 0.0, 0.0, -0.2, 0.0, 0.0], q))
    nu = np.zeros(robot.n)
    cog = robot.arm_cog(c, nu)
    free = SpatialCoGTask(robot.n_arm, (0, 1, 2))  # no limits: the unlocked solution
    free.reset(cog, q)
    free._cmd[:3] = cog.pos + np.array([0.02, 0.0, 0.01])
    qdd_free = free.step(cog, np.concatenate(([c[3]], q)), nu[2:]).copy()
    j = int(np.argmax(np.abs(qdd_free[1:]))) + 1  # the joint the task moves most
    sign = np.sign(qdd_free[j])
    lower, upper = robot.lower.copy(), robot.upper.copy()
    (upper if sign > 0 else lower)[j - 1] = q[j - 1]  # that joint is on its limit
    task = SpatialCoGTask(robot.n_arm, (0, 1, 2), limits=(lower, upper))
    task.reset(cog, q)
    task._cmd[:3] = free._cmd[:3]
    qdd = task.step(cog, np.concatenate(([c[3]], q)), nu[2:])
    assert qdd[j] == 0.0 and task.w_inv[j] == 0.0
    np.testing.assert_allclose(cog.J @ qdd + cog.dJdq, task.x_ddot_ref + task.wdob.d_hat,
                               atol=1e-9)  # fmt: skip
    assert np.max(np.abs(qdd - qdd_free)) > 1e-3  # the other joints make up for it
    task._cmd[:3] = cog.pos - np.array([0.02, 0.0, 0.01])  # the other way: off the limit
    qdd = task.step(cog, np.concatenate(([c[3]], q)), nu[2:])
    assert sign * qdd[j] < 0.0
    np.testing.assert_array_equal(task.w_inv, task.w_nom)
    with pytest.raises(TwmmInputError, match="limits"):
        SpatialCoGTask(robot.n_arm, (0, 1, 2), limits=(lower[:2], upper))


def _move_into_a_stop(robot, q: np.ndarray, known: bool, n: int = 3000):
    """The CoG commanded 6 cm forward and 4 cm down over 1 s, standing (v = 0), on the exact
    plant with its joint stops; ``known``: the task knows the joint limits (else they are
    wiped from it). The arm's angles and the joint DOB's estimates per tick, the controller
    and the plant."""
    state0 = State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm))
    plant = Plant3D(robot, mu=None)
    plant.reset(state0)
    ctrl = Controller(robot)
    ctrl.reset(state0)
    if not known:
        ctrl._task.limits[0], ctrl._task.limits[1] = -np.inf, np.inf
    p0 = robot.arm_cog(state0.chart(), state0.rates()).pos.copy()
    Q, D = np.empty((n, robot.n_arm)), np.empty((n, robot.n_arm))
    for k in range(n):
        s = min(k * plant.dt, 1.0)
        sm = 3 * s * s - 2 * s**3
        tau = ctrl.step(plant.state, Command(v=0.0, x_cog=p0[0] + 0.06 * sm,
                                             z_cog=p0[2] - 0.04 * sm))  # fmt: skip
        plant.step(tau)
        Q[k], D[k] = plant.state.q, ctrl.joint_dob.state[D_HAT]
    return Q, D, ctrl, plant


@pytest.mark.slow
@pytest.mark.parametrize("name", ["z1", "panda"])
def test_a_joint_held_on_its_stop_winds_nothing_up(name):
    """The joint the CoG move turns most, its stop put at half its excursion (the plant's and
    the model's limit): with the limit known the joint rests on its stop, its DOB estimate
    stays small and the robot stands; wiped from the task, the task drives the joint into
    the stop and its DOB winds up (measured 4.2 against 113 N m on the Z1, 1.3 against 1212
    N m and a lift-off at 1.7 s on the Panda)."""
    robot, q = robot_and_posture(name)
    Q, _, _, _ = _move_into_a_stop(robot, q, True)
    d = Q - q
    j = int(np.argmax(np.max(np.abs(d), axis=0)))
    sign = float(np.sign(d[np.argmax(np.abs(d[:, j])), j]))
    robot = robot.copy()
    (robot.upper if sign > 0 else robot.lower)[j] = q[j] + 0.5 * sign * np.max(np.abs(d[:, j]))
    Q, D, ctrl, plant = _move_into_a_stop(robot, q, True)
    limit = robot.upper[j] if sign > 0 else robot.lower[j]
    assert np.max(sign * (Q[:, j] - limit)) > -1e-9  # it reached its stop
    assert not ctrl.fallen and plant.contact_event is None
    assert np.max(np.abs(D[:, j])) < 10.0, np.max(np.abs(D[:, j]))
    assert abs(plant.state.v) < 0.05 and abs(plant.state.dq0) < 0.05
    _, D, _, _ = _move_into_a_stop(robot, q, False)
    assert np.max(np.abs(D[:, j])) > 50.0  # without the lock: wound up


def test_bad_settings_are_refused():
    with pytest.raises(TwmmInputError, match="rows"):
        SpatialCoGTask(3, (1, 2))
    with pytest.raises(TwmmInputError, match="null"):
        SpatialCoGTask(6, (0, 1, 2), CoGGains(null="manipulability"))
    with pytest.raises(TwmmInputError, match="null"):
        CoGGains(null="nope")
    with pytest.raises(TwmmInputError, match="k_posture"):
        CoGGains(k_posture=0.0)


def test_task_rows_are_the_choice_or_what_the_arm_can_move():
    """An explicit choice is its rows; "auto" is x, z for the paper's arm (all joints about
    the pitch axis: its CoG cannot move sideways) and x, y, z for the Z1 and the Panda."""
    paper = spatial_robot("paper")
    for choice, rows in TASK_ROWS.items():
        assert task_rows(paper, choice) == rows
    assert task_rows(paper, "auto") == (0, 2)
    assert task_rows(spatial_robot("z1"), "auto") == (0, 1, 2)
    assert task_rows(spatial_robot("panda"), "auto") == (0, 1, 2)


def test_the_arm_task_interface_on_a_sagittal_view_is_the_task_on_the_3d_cog():
    """``reset(terms, meas)`` and ``accelerations(terms, qr, vr, cmd)`` (the ArmTask interface,
    on the paper robot's planar terms: the x, z rows) give what ``reset(cog, q)`` and ``step``
    give on the 3D model's CoG; a task with the y row refuses a sagittal view."""
    robot = load_robot()
    planar = sagittal_model(robot)
    q, q0 = np.radians([-30.0, 88.0, 55.0]), 0.05
    dq, dq0 = np.array([0.2, -0.1, 0.3]), 0.1
    qr, vr = np.array([0.0, q0, *q]), np.array([0.0, dq0, *dq])
    c, nu = np.array([0.0, 0.0, 0.0, q0, 0.0, 0.0, *q]), np.array([0.0, 0.0, dq0, *dq])
    sag, spatial = SpatialCoGTask(3, (0, 2)), SpatialCoGTask(3, (0, 2))
    terms = planar.terms(qr, vr)
    cog = robot.arm_cog(c, nu)
    sag.reset(terms, State.planar(q0=q0, q=q, dq=dq, dq0=dq0))
    spatial.reset(cog, q)
    np.testing.assert_allclose(sag.hold, spatial.hold, rtol=0.0, atol=1e-12)
    cmd = Command(dx_cog=0.01, ddz_cog=0.05)
    got = sag.accelerations(terms, qr, vr, cmd).copy()
    spatial.set_command(cmd)
    want = spatial.step(cog, qr[1:], vr[1:])
    np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-9)
    np.testing.assert_array_equal(sag.cog_command(), sag.cog3[[0, 2]])
    with pytest.raises(TwmmInputError, match="y row"):
        SpatialCoGTask(3, (0, 1, 2)).accelerations(terms, qr, vr, cmd)


def test_the_cog_task_has_one_gains_class_on_every_robot():
    """The gains a planar config gave and the 3D task's are one class (its 0.2 name an alias),
    and the config keeps the object it is given."""
    from twmm_wbc.control.cog_task import SpatialCoGGains
    from twmm_wbc.control.config import ControllerConfig

    assert SpatialCoGGains is CoGGains
    g = CoGGains(kp=100.0, knv=(50.0, 20.0, 20.0))
    for sagittal in (True, False):
        assert ControllerConfig(cog=g).for_robot(sagittal).cog is g
