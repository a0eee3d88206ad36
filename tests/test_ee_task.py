"""The end-effector task below the CoG task: its prioritized solve, its world-frame target,
and reach-while-driving on the exact plant."""

from __future__ import annotations

import math

import numpy as np
import pytest
from control3d_helpers import PANDA_DOWN, Z1_DOWN, reach_while_driving, turn_gripper

from twmm_wbc.compiled.ee_kernels import (
    cholesky,
    cholesky_back,
    ee_pose_tick,
    ee_reference,
    ee_rot_reference,
    packed_correction,
)
from twmm_wbc.control.ee_task import EETask, EETaskGains
from twmm_wbc.control.rotations import exp_map, rotation_log, yaw_matrix
from twmm_wbc.errors import TwmmInputError


def _solve(J1, w_inv, J2, b2, qdd1, damping):
    m1, n1 = J1.shape
    m2 = J2.shape[0]
    out = np.empty(n1)
    # the packed work arrays: A1, A1inv, C, D, J2P1, A2, L, r, y
    work = np.empty(2 * m1 * m1 + 2 * m2 * m1 + m2 * n1 + 2 * m2 * m2 + 2 * m2)
    ok = packed_correction(J1, w_inv, J2, m2, b2, qdd1, damping, work, out)
    return ok, out


@pytest.mark.parametrize("m1", [2, 3])
def test_correction_keeps_the_cog_rows_and_meets_the_ee_rows(m1):
    rng = np.random.default_rng(m1)
    n1 = 8
    J1, J2 = rng.normal(size=(m1, n1)), rng.normal(size=(3, n1))
    w_inv = np.concatenate(([1e-3], rng.uniform(0.5, 2.0, n1 - 1)))
    qdd1, b2 = rng.normal(size=n1), rng.normal(size=3)
    ok, out = _solve(J1, w_inv, J2, b2, qdd1, 0.0)
    assert ok
    np.testing.assert_allclose(J1 @ out, J1 @ qdd1, atol=1e-10)  # the CoG task untouched
    np.testing.assert_allclose(J2 @ out, b2, atol=1e-10)  # redundant enough: met exactly
    # the W-weighted least change: the numpy formula
    Wi = np.diag(w_inv)
    P1 = np.eye(n1) - Wi @ J1.T @ np.linalg.solve(J1 @ Wi @ J1.T, J1)
    J2P1 = J2 @ P1
    want = qdd1 + Wi @ J2P1.T @ np.linalg.solve(J2P1 @ Wi @ J2P1.T, b2 - J2 @ qdd1)
    np.testing.assert_allclose(out, want, atol=1e-10)
    ok, damped = _solve(J1, w_inv, J2, b2, qdd1, 0.5)  # damped: still no CoG change
    np.testing.assert_allclose(J1 @ damped, J1 @ qdd1, atol=1e-10)


def test_cholesky_and_its_back_substitution_solve():
    rng = np.random.default_rng(2)
    for m in (1, 3, 6):
        B = rng.normal(size=(m, m))
        A = B @ B.T + m * np.eye(m)
        r = rng.normal(size=m)
        L, y = np.zeros((m, m)), np.empty(m)
        assert cholesky(A, L)
        np.testing.assert_allclose(L @ L.T, A, atol=1e-12)
        cholesky_back(L, r, y)
        np.testing.assert_allclose(A @ y, r, atol=1e-12)
    assert not cholesky(-np.eye(2), np.empty((2, 2)))


def test_world_target_moves_with_the_turning_frame():
    """A world-fixed point seen from the driving, turning vehicle: the reference's velocity
    and acceleration are the finite differences of its vehicle-frame position."""
    R, v, w, dv, dw = 0.2, 0.7, 0.4, 0.3, -0.5
    target = np.array([1.2, -0.4, 0.9, 0, 0, 0, 0, 0, 0], dtype=float)

    def vehicle_point(t):
        psi = 0.1 + w * t + 0.5 * dw * t * t
        # the base: forward speed v + dv t along the heading, integrated to second order
        x0, y0 = 0.3, -0.2
        s = v * t + 0.5 * dv * t * t
        x, y = x0 + s * math.cos(0.1 + 0.5 * w * t), y0 + s * math.sin(0.1 + 0.5 * w * t)
        d = target[:2] - (x, y)
        c_, s_ = math.cos(psi), math.sin(psi)
        return np.array([c_ * d[0] + s_ * d[1], -s_ * d[0] + c_ * d[1], target[2] - R])

    c = np.array([0.3, -0.2, 0.1, 0.0, 0.0, 0.0])
    nu = np.array([v, w, 0.0])
    zeros3, J = np.zeros(3), np.zeros((3, 1))
    err, b_acc, b_vel = np.empty(3), np.empty(3), np.empty(3)
    ee_reference(0.0, 0.0, True, c, nu, R, dv, dw, target, zeros3, J, zeros3, np.zeros(1), err,
                 b_acc)  # fmt: skip
    ee_reference(0.0, 1.0, True, c, nu, R, dv, dw, target, zeros3, J, zeros3, np.zeros(1), err,
                 b_vel)  # fmt: skip
    h = 1e-4
    p_m, p_0, p_p = vehicle_point(-h), vehicle_point(0.0), vehicle_point(h)
    np.testing.assert_allclose(err, p_0, atol=1e-12)
    np.testing.assert_allclose(b_vel - b_acc, (p_p - p_m) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(b_acc, (p_p - 2 * p_0 + p_m) / h**2, atol=2e-3)


def test_set_target_checks_its_input():
    task = EETask(3, 2)
    assert not task.active
    with pytest.raises(TwmmInputError, match="frame"):
        task.set_target((0, 0, 0), frame="body")
    with pytest.raises(TwmmInputError, match="position"):
        task.set_target((0, 0))
    task.set_target((0.1, 0.0, 0.5), velocity=(0.0, 0.1, 0.0), frame="vehicle")
    assert task.active and not task.world
    np.testing.assert_allclose(task.target[:6], [0.1, 0, 0.5, 0, 0.1, 0])
    task.clear_target()
    assert not task.active
    with pytest.raises(TwmmInputError, match="kp"):
        EETaskGains(kp=0.0)


@pytest.mark.slow  # the acceptance runs on the Panda, several simulated seconds each
@pytest.mark.parametrize(("v", "push", "ee_rms_max"), [(0.5, 0.0, 0.02), (0.0, 40.0, 0.005)])
def test_reach_while_driving(v, push, ee_rms_max):
    """Issue 13: the Panda's end effector on a world-frame path while it drives a 1.5 m
    circle at 0.5 m/s (< 2 cm RMS), and on a world-fixed point while it stands and a 40 N
    push moves its base (< 5 mm RMS), the CoG task holding its target to < 3 mm RMS."""
    r, err, moved = reach_while_driving(v=v, push=push)
    assert not r.fallen and r.contact_event is None
    after = r.after(1.0)
    ee_rms = float(np.sqrt(np.mean(err[after] ** 2)))
    assert ee_rms < ee_rms_max, ee_rms  # measured 0.39 mm (driving), 0.86 mm (pushed 9.8 cm)
    cog_rms = float(np.sqrt(np.mean(r.cog_error() ** 2)))
    assert cog_rms < 3e-3, cog_rms  # measured 0.06, 0.37 mm
    if push:  # the base moved; in the vehicle frame, so did the end effector
        assert np.max(np.abs(r.x)) > 0.05
    else:  # the 7 cm offset was reached
        np.testing.assert_allclose(moved, (0.05, 0.03, -0.04), atol=2e-3)


def test_world_orientation_moves_with_the_turning_frame():
    """A world orientation turning at Omega(t) seen from the turning vehicle: the error is
    log(R_t R^T) in the vehicle axes, and the reference's angular velocity and acceleration
    are the finite differences of the target's vehicle-frame rotation."""
    w, dw, psi0 = 0.4, -0.5, 0.3
    Om0, dOm = np.array([0.2, -0.1, 0.7]), np.array([-0.3, 0.4, 0.2])
    R0 = exp_map(np.array([0.3, -0.2, 0.5]))

    def world_rot(t):  # the target: Omega(t) = Om0 + dOm t, to second order
        return exp_map(Om0 * t + 0.5 * dOm * t * t) @ R0

    def vehicle_rot(t):
        return yaw_matrix(psi0 + w * t + 0.5 * dw * t * t).T @ world_rot(t)

    c = np.array([0.0, 0.0, psi0, 0.0, 0.0])
    nu = np.array([0.0, w, 0.0])
    wtarget = np.concatenate((Om0, dOm))
    rot = exp_map(np.array([0.1, 0.05, -0.2]))  # the end effector's, off the target
    J, dJdq, dq = np.zeros((6, 1)), np.zeros(6), np.zeros(1)
    err, b_acc, b_vel, E = np.empty(3), np.zeros(6), np.zeros(6), np.empty((3, 3))
    ee_rot_reference(0.0, 0.0, True, c, nu, dw, world_rot(0.0), wtarget, rot, J, dJdq, dq, E,
                     err, b_acc)  # fmt: skip
    ee_rot_reference(0.0, 1.0, True, c, nu, dw, world_rot(0.0), wtarget, rot, J, dJdq, dq, E,
                     err, b_vel)  # fmt: skip
    want = np.empty(3)
    rotation_log(vehicle_rot(0.0) @ rot.T, want)
    np.testing.assert_allclose(err, want, atol=1e-12)
    h = 1e-4
    Rm, R0v, Rp = vehicle_rot(-h), vehicle_rot(0.0), vehicle_rot(h)
    om_m, om_p = np.empty(3), np.empty(3)  # the rotation's angular velocity (vehicle axes)
    rotation_log(R0v @ Rm.T, om_m)
    rotation_log(Rp @ R0v.T, om_p)
    np.testing.assert_allclose(b_vel[3:] - b_acc[3:], (om_m + om_p) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(b_acc[3:], (om_p - om_m) / h**2, atol=2e-3)
    # the vehicle frame: the target as given, no frame terms
    ee_rot_reference(0.0, 1.0, False, c, nu, dw, world_rot(0.0), wtarget, rot, J, dJdq, dq, E,
                     err, b_vel)  # fmt: skip
    rotation_log(world_rot(0.0) @ rot.T, want)
    np.testing.assert_allclose(err, want, atol=1e-12)
    np.testing.assert_allclose(b_vel[3:], Om0 + dOm, atol=1e-12)  # kv = 1: omega_t + alpha_t


def test_pose_rows_keep_the_cog_rows_and_meet_the_pose():
    """The six pose rows in the CoG task's null space: met exactly when the arm has the
    joints (n1 = 10 > 3 + 6), the CoG rows untouched, and the orientation rows' weight
    changes nothing then; on 8 joints (rank 5 < 6, damped) the weight trades orientation for
    position."""
    rng = np.random.default_rng(7)
    for n1, exact in ((10, True), (8, False)):
        m1 = 3
        J1 = rng.normal(size=(m1, n1))
        J = rng.normal(size=(6, n1))
        w_inv = np.concatenate(([1e-3], rng.uniform(0.5, 2.0, n1 - 1)))
        qdd1, dq = rng.normal(size=n1), np.zeros(n1)
        target = np.concatenate((rng.normal(size=3), np.zeros(6)))
        c, nu = np.zeros(5), np.zeros(3)
        rot = exp_map(np.array([0.1, -0.2, 0.3]))
        outs = {}
        for w_rot in (1.0, 0.01):
            gains = np.array([10.0, 1.0, 10.0, 1.0, w_rot, 0.0 if exact else 0.05])
            work = np.zeros(2 * m1 * m1 + 12 * m1 + 12 * n1 + 93)
            err, err_rot, b2, out = np.empty(3), np.empty(3), np.empty(6), np.empty(n1)
            assert ee_pose_tick(gains, False, c, nu, 0.2, 0.0, 0.0, target, np.eye(3),
                                np.zeros(6), np.zeros(3), rot, J, np.zeros(6), dq, err, err_rot,
                                b2, J1, w_inv, qdd1, work, out)  # fmt: skip
            np.testing.assert_allclose(J1 @ out, J1 @ qdd1, atol=1e-9)  # the CoG task untouched
            want = np.concatenate((10.0 * target[:3], 10.0 * err_rot))  # b2 unscaled
            np.testing.assert_allclose(err_rot, -_log3(rot), atol=1e-12)
            outs[w_rot] = (J @ out - want, out)
        if exact:
            np.testing.assert_allclose(outs[1.0][0], 0.0, atol=1e-8)
            np.testing.assert_allclose(outs[0.01][1], outs[1.0][1], atol=1e-8)
        else:  # less weight on the orientation: a smaller position residual, a larger rotation's
            r1, r2 = outs[1.0][0], outs[0.01][0]
            assert np.linalg.norm(r2[:3]) < np.linalg.norm(r1[:3])
            assert np.linalg.norm(r2[3:]) > np.linalg.norm(r1[3:])


def _log3(R: np.ndarray) -> np.ndarray:
    out = np.empty(3)
    rotation_log(R, out)
    return out


def test_set_target_with_an_orientation():
    task = EETask(3, 2)
    q = (math.cos(0.25), 0.0, 0.0, math.sin(0.25))  # (w, x, y, z): 0.5 rad about z
    task.set_target((0.1, 0.0, 0.5), orientation=q, angular_velocity=(0, 0, 0.2))
    assert task.oriented and task.active
    np.testing.assert_allclose(task.orientation, yaw_matrix(0.5), atol=1e-12)
    task.set_target((0.1, 0.0, 0.5), orientation=yaw_matrix(-0.3), frame="vehicle")
    np.testing.assert_allclose(task.orientation, yaw_matrix(-0.3), atol=1e-12)
    task.set_target((0.1, 0.0, 0.5))  # position only again
    assert not task.oriented and task.orientation is None
    for bad, needle in (((1, 0, 0), "orientation"), (np.ones((3, 3)), "not a rotation"),
                        ((0, 0, 0, 0), "zero")):  # fmt: skip
        with pytest.raises(TwmmInputError, match=needle):
            task.set_target((0.2, 0.0, 0.4), orientation=bad)
        np.testing.assert_allclose(task.target[:3], (0.1, 0.0, 0.5))  # nothing kept
    with pytest.raises(TwmmInputError, match="angular_velocity"):
        task.set_target((0.1, 0.0, 0.5), angular_velocity=(0, 0, 1))
    with pytest.raises(TwmmInputError, match="w_rot"):
        EETaskGains(w_rot=0.0)


@pytest.mark.parametrize(("name", "v", "arm_task"), [("z1", 0.0, "cog"), ("z1", 0.3, "cog"),
                                                     ("panda", 0.0, "cog"), ("panda", 0.3, "cog"),
                                                     ("z1", 0.0, "cog-qp")])  # fmt: skip
def test_gripper_turns_45_deg_about_the_vertical_on_a_held_point(name, v, arm_task):
    """Issue 22: hold a world point while the gripper turns 45 deg about the vertical over
    2 s, at rest and driving at 0.3 m/s (the point carried along), from the tool-down
    postures Z1_DOWN, PANDA_DOWN: position < 5 mm and orientation < 2 deg RMS from 1 s after
    the turn, CoG < 3 mm RMS; the end effector did turn, as the plant's state says. (The
    "cog-qp" case runs the step's unfused path.)
    Measured (position mm / orientation deg / CoG mm RMS): Z1 0.42 / 0.027 / 0.41 at rest,
    0.72 / 0.025 / 0.41 driving; Panda 0.64 / 0.052 / 0.38 and 0.84 / 0.052 / 0.38."""
    q = (Z1_DOWN if name == "z1" else PANDA_DOWN).copy()
    r, err, rot, turned = turn_gripper(name, q, v=v, arm_task=arm_task)
    assert not r.fallen and r.contact_event is None
    after = r.after(3.5)
    pos_rms = float(np.sqrt(np.mean(err[after] ** 2)))
    rot_rms = math.degrees(float(np.sqrt(np.mean(rot[after] ** 2))))
    cog_rms = float(np.sqrt(np.mean(r.cog_error() ** 2)))
    assert pos_rms < 5e-3, pos_rms
    assert rot_rms < 2.0, rot_rms
    assert cog_rms < 3e-3, cog_rms
    assert abs(math.degrees(turned) - 45.0) < 2.0, math.degrees(turned)
    if v:
        assert r.x[-1] > 0.3 * 4.0  # it drove
