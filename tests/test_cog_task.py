"""The CoG task's kernels (eq. 46-51, 54): the closed-form pseudo-inverse, the manipulability
gradient, the null-space term, and the 3D task's one-call tick composed of them."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from oracles import manipulability, manipulability_gradient, weighted_pinv

from twmm_wbc import TwmmInputError
from twmm_wbc.control.cog_kernels import (
    CoGGains,
    check_solvable,
    null_space_reference,
    task_rhs,
    wpi_solve,
)


def wpi(J, w_inv, b):
    """The kernel's weighted pseudo-inverse solution J+ b (no null-space term)."""
    out = np.empty(J.shape[1])
    det = wpi_solve(J, w_inv, np.asarray(b, dtype=float), np.zeros(J.shape[1]), False, out)
    return out, det


RNG = np.random.default_rng(11)


def random_cog(robot):
    qr = np.concatenate((RNG.uniform(-0.4, 0.4, 2), RNG.uniform(-1.2, 1.2, 3)))
    vr = RNG.normal(size=5) * 0.3
    return qr, vr, robot.arm_cog(qr, vr)


def test_weighted_pinv_is_eq47(robot):
    """The closed-form kernel equals W^-1 J^T (J W^-1 J^T)^-1 b for any b."""
    w_inv = np.array([1e-3, 1.0, 1.0, 1.0])
    for _ in range(20):
        _, _, cog = random_cog(robot)
        J = cog.J
        Jp = weighted_pinv(J, w_inv)
        np.testing.assert_allclose(J @ Jp, np.eye(2), atol=1e-10)
        for b in (np.array([1.0, 0.0]), np.array([0.0, 1.0]), RNG.normal(size=2)):
            x, det = wpi(J, w_inv, b)
            np.testing.assert_allclose(x, Jp @ b, rtol=1e-10, atol=1e-12)
            assert det == pytest.approx(np.linalg.det(J @ np.diag(w_inv) @ J.T), rel=1e-10)
    # with W = I it is the Moore-Penrose pseudo-inverse
    b = RNG.normal(size=2)
    np.testing.assert_allclose(wpi(J, np.ones(4), b)[0], np.linalg.pinv(J) @ b, atol=1e-10)


def test_singular_jacobian_raises(robot):
    J = np.array([[1.0, 2.0, 3.0, 4.0], [2.0, 4.0, 6.0, 8.0]])
    out, det = wpi(J, np.ones(4), np.ones(2))
    assert abs(det) < 1e-12 and not out.any()  # zeroed, and the caller raises:
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        check_solvable(det)


def test_pitch_component_vanishes_as_w11_grows(robot, table4):
    cog = robot.arm_cog(np.concatenate(([0.0, 0.05], table4)), np.zeros(5))
    b = np.array([0.3, -0.2])
    comps = []
    for w11 in (1.0, 10.0, 1e3, 1e6):
        x = wpi(cog.J, np.array([1 / w11, 1, 1, 1]), b)[0]
        comps.append(abs(x[0]))
        np.testing.assert_allclose(cog.J @ x, b, atol=1e-9)  # the task is met every time
    assert all(a > b for a, b in itertools.pairwise(comps))
    assert comps[-1] < 1e-5 * comps[0]


def test_manipulability_gradient_matches_finite_differences(robot):
    eps = 1e-6
    for _ in range(20):
        qr, vr, cog = random_cog(robot)
        grad = manipulability_gradient(cog.J, cog.H)
        fd = np.zeros(4)
        for k in range(1, 5):
            d = np.zeros(5)
            d[k] = eps
            vp = manipulability(robot.arm_cog(qr + d, vr).J)
            vm = manipulability(robot.arm_cog(qr - d, vr).J)
            fd[k - 1] = (vp - vm) / (2 * eps)
        np.testing.assert_allclose(grad, fd, atol=1e-8)


def test_task_is_met_with_the_null_space_term(robot):
    g = CoGGains()
    w_inv = np.array([1.0 / g.w11, 1.0, 1.0, 1.0])
    for _ in range(10):
        _, vr, cog = random_cog(robot)
        xdd = RNG.normal(size=2)
        qn, b, qdd = np.empty(4), np.empty(2), np.empty(4)
        V = null_space_reference(cog.J, g.knp, np.array(g.knv), vr[1:], qn)
        task_rhs(xdd, cog.dJdq, True, b)
        check_solvable(wpi_solve(cog.J, w_inv, b, qn, True, qdd))
        # eq. 46: J qdd + Jdot qdot = xdd, whatever the null-space motion
        np.testing.assert_allclose(cog.J @ qdd + cog.dJdq, xdd, atol=1e-9)
        assert V > 0 and np.abs(qn[1:]).max() > 0.0


@pytest.mark.parametrize(
    "field, value",
    [("kp", 0.0), ("kv", -1.0), ("w11", 0.0), ("knp", float("nan")),
     ("cutoff_workspace", -5.0), ("knv", (80.0, 0.0, 20.0))],
)  # fmt: skip
def test_bad_gains_are_named(field, value):
    with pytest.raises(TwmmInputError, match=field):
        CoGGains(**{field: value})


def test_planar_gradient_equals_the_generic_formula(robot):
    """The O(n) kernel (planar Hessian structure) equals the einsum over the full Hessian."""
    from twmm_wbc.control.cog_kernels import planar_manipulability_gradient
    from twmm_wbc.robot.params import RobotParams
    from twmm_wbc.sim.plant.sagittal_model import PlanarRobot

    seven = PlanarRobot.from_params(RobotParams.with_arm(7))
    for r in (robot, seven):
        for _ in range(20):
            qr = RNG.uniform(-1.2, 1.2, r.n)
            cog = r.arm_cog(qr, np.zeros(r.n))
            grad = np.empty(r.n_arm + 1)
            V = planar_manipulability_gradient(cog.J, grad)
            assert V == pytest.approx(manipulability(cog.J), rel=1e-12)
            np.testing.assert_allclose(grad, manipulability_gradient(cog.J, cog.H), atol=1e-12)


def test_fused_tick_equals_the_step_by_step_path(robot):
    """The CoG task's one-call tick (the 3D task on the x and z rows, :func:`task_tick3`)
    equals its kernels composed one by one (workspace command + DOB, null-space term,
    right-hand side, pseudo-inverse, anti-windup)."""
    from types import SimpleNamespace

    from twmm_wbc.control.cog_kernels import achieved_task, workspace_command
    from twmm_wbc.control.cog_task import SpatialCoGTask
    from twmm_wbc.control.observers import TAU_PREV

    def rows3(cog):  # the planar (x, z) terms as the 3D task's (x, y, z), y zero
        out = SimpleNamespace()
        for name in ("pos", "vel", "dJdq"):
            v = getattr(cog, name)
            setattr(out, name, np.array([v[0], 0.0, v[1]]))
        out.J = np.vstack((cog.J[0], np.zeros(cog.J.shape[1]), cog.J[1]))
        return out

    fused, plain = SpatialCoGTask(3, (0, 2)), SpatialCoGTask(3, (0, 2))
    qr, vr = RNG.uniform(-0.4, 0.4, 5), np.zeros(5)
    for task in (fused, plain):
        task.reset(rows3(robot.arm_cog(qr, vr)), qr[2:])
    g = plain.gains
    for _ in range(50):
        qr, vr, cog = random_cog(robot)
        cmd = np.concatenate((RNG.normal(size=2) * 0.05, RNG.normal(size=2) * 0.1,
                              RNG.normal(size=2)))  # fmt: skip
        fused._cmd[:] = cmd
        a = fused.step(rows3(cog), qr[1:], vr[1:]).copy()
        work, qn, rhs = np.empty((3, 2)), np.empty(4), np.empty(2)
        gains = np.array([g.kp, g.kv, g.knp, g.drift, g.project_null], dtype=float)
        workspace_command(gains, cmd, cog.pos, cog.vel, plain.wdob.state, work)
        xdd = work[1]
        V = null_space_reference(cog.J, g.knp, plain.knv, vr[1:], qn)
        task_rhs(xdd, cog.dJdq, g.drift, rhs)
        b = np.empty(4)
        wpi_solve(cog.J, plain.w_nom, rhs, qn, g.project_null, b)
        achieved_task(cog.J, b, cog.dJdq, g.drift, plain.wdob.state[TAU_PREV])
        np.testing.assert_allclose(a, b, atol=1e-12)
        assert fused.V == pytest.approx(V, rel=1e-12)
    np.testing.assert_allclose(fused.wdob.d_hat, plain.wdob.d_hat, atol=1e-12)
    assert np.abs(fused.wdob.d_hat).max() > 1e-3
