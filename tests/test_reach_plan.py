"""The reach plan (twmm_wbc.planning.reach_plan): postures that reach and balance, the CoG targets
and their sensitivity, and why the Z1 needs one (its arm CoG follows half its end effector)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.planning.reach_plan import plan_reach
from twmm_wbc.robot.equilibrium import cog_equilibrium_pitch, cog_equilibrium_rates
from twmm_wbc.sim.scenario.robots import load_robot3d

Q_Z1 = np.radians([0.0, 140.0, -100.0, 20.0, 0.0, 0.0])


def _chart(robot, q0, q):
    c = np.zeros(robot.nc)
    c[3], c[6:] = q0, q
    return c


def _line(p0, p1, t_end):
    return lambda t: p0 + (p1 - p0) * min(t / t_end, 1.0)


@pytest.fixture(scope="module")
def z1():
    return load_robot3d("z1")


def test_the_z1_arm_cog_follows_half_its_end_effector(z1):
    """The reason for the plan: on the Z1 the elbow and wrist-pitch joints move the arm CoG by
    about half of what they move the end effector (within 5 %), at any posture, so in the
    sagittal plane CoG - EE / 2 depends on the shoulder nearly alone."""
    rng = np.random.default_rng(3)
    nu = np.zeros(z1.n)
    for _ in range(5):
        q = Q_Z1 + rng.uniform(-0.3, 0.3, 6)
        c = _chart(z1, rng.uniform(-0.2, 0.1), q)
        Jc = z1.arm_cog(c, nu).J
        Je = z1.ee(c, nu).J[:3]
        for joint in (3, 4):  # columns: q0, joint1..6
            np.testing.assert_allclose(Jc[[0, 2], joint], 0.5 * Je[[0, 2], joint], rtol=0.05,
                                       atol=1e-4)  # fmt: skip


def test_each_sample_reaches_and_balances(z1):
    p0 = z1.ee(_chart(z1, z1.static_equilibrium_pitch(Q_Z1), Q_Z1), np.zeros(z1.n))
    start = p0.pose.translation.copy()
    goal = start + np.array([-0.1, 0.0, 0.05])
    plan = plan_reach(z1, Q_Z1, _line(start, goal, 0.5), 0.6, lean=lambda t: 0.02 * t)
    assert plan.residual < 1e-8
    np.testing.assert_allclose(plan.ee[-1], goal, atol=1e-12)
    lever = z1.model.inertias[z1.pitch_id].lever
    com = (lever[0], lever[2])
    for k in (0, len(plan.t) // 2, len(plan.t) - 1):
        c = _chart(z1, plan.q0[k], plan.q[k])
        kin = z1.ee(c, np.zeros(z1.n))
        np.testing.assert_allclose(kin.pose.translation, plan.ee[k], atol=1e-8)
        cog = z1.arm_cog(c, np.zeros(z1.n)).pos
        np.testing.assert_allclose(cog, plan.cog[k], atol=1e-12)
        q0_eq = cog_equilibrium_pitch(z1.body_mass, com, z1.arm_mass, cog[0])
        assert plan.q0[k] == pytest.approx(q0_eq + 0.02 * plan.t[k], abs=1e-8)
    # without a lean the whole robot's CoM is over the axle
    still = plan_reach(z1, Q_Z1, lambda t: goal, 0.05)
    c = _chart(z1, still.q0[-1], still.q[-1])
    assert abs(z1.total_com_vehicle(c)[0]) < 1e-8
    # the moving CoG's rate is its derivative
    k = len(plan.t) // 2
    dt = plan.t[1] - plan.t[0]
    np.testing.assert_allclose(plan.dcog[k], (plan.cog[k + 1] - plan.cog[k - 1]) / (2 * dt))
    assert np.linalg.norm(plan.dcog[k]) > 0.01


def test_the_sensitivity_is_the_plans_derivative(z1):
    start = np.array([0.30, 0.0, 0.70])
    h = 1e-5
    base = plan_reach(z1, Q_Z1, lambda t: start, 0.02)
    for axis in range(3):
        d = np.zeros(3)
        d[axis] = h
        moved = plan_reach(z1, base.q[-1], lambda t, d=d: start + d, 0.02)
        np.testing.assert_allclose((moved.cog[-1] - base.cog[-1]) / h,
                                   base.sensitivity[-1][:, axis], atol=2e-4)  # fmt: skip


def test_cog_at_interpolates_and_shifts_with_the_run_target(z1):
    start = np.array([0.30, 0.0, 0.70])
    plan = plan_reach(z1, Q_Z1, _line(start, start + np.array([0.05, 0.0, 0.0]), 0.3), 0.3)
    t = 0.155
    k = int(t / 0.01)
    a = t / 0.01 - k
    pos, vel, _ = plan.cog_at(t)
    np.testing.assert_allclose(pos, (1 - a) * plan.cog[k] + a * plan.cog[k + 1])
    np.testing.assert_allclose(vel, (1 - a) * plan.dcog[k] + a * plan.dcog[k + 1])
    planned = (1 - a) * plan.ee[k] + a * plan.ee[k + 1]
    off = np.array([0.004, 0.0, -0.002])
    shifted, _, _ = plan.cog_at(t, planned + off)
    np.testing.assert_allclose(shifted - pos, plan.sensitivity[k + 1] @ off)
    # held beyond the ends
    np.testing.assert_allclose(plan.cog_at(-1.0)[0], plan.cog[0])
    np.testing.assert_allclose(plan.cog_at(9.0)[0], plan.cog[-1])


def test_an_unreachable_target_is_named(z1):
    with pytest.raises(TwmmInputError, match=r"t = 0.000 s .* cannot reach .* while balanced"):
        plan_reach(z1, Q_Z1, lambda t: np.array([0.35, 0.0, 0.3]), 0.02)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"t_end": 0.0}, "t_end"),
        ({"dt": -1.0}, "dt"),
        ({"pull": 1.5}, "pull"),
        ({"q_arm": np.zeros(3)}, "q_arm"),
    ],
)
def test_bad_arguments_are_named(z1, kwargs, match):
    args = {"q_arm": Q_Z1, "ee_path": lambda t: np.array([0.3, 0.0, 0.7]), "t_end": 0.1}
    args.update(kwargs)
    with pytest.raises(TwmmInputError, match=match):
        plan_reach(z1, **args)


def test_a_non_finite_path_is_named(z1):
    with pytest.raises(TwmmInputError, match=r"ee_path\(0.000\)"):
        plan_reach(z1, Q_Z1, lambda t: np.array([math.nan, 0.0, 0.7]), 0.1)


def test_the_equilibrium_rates_are_the_pitchs_derivatives():
    mb, com, ma = 8.47, (0.0002, 0.265), 4.75
    h = 1e-6
    for x, dx, ddx in ((0.1, 0.2, -0.5), (-0.05, -0.1, 0.3), (0.14, 0.0, 1.0)):
        x_of = lambda t, x=x, dx=dx, ddx=ddx: x + dx * t + 0.5 * ddx * t * t  # noqa: E731
        q = [cog_equilibrium_pitch(mb, com, ma, x_of(t)) for t in (-h, 0.0, h)]
        dq, ddq = cog_equilibrium_rates(mb, com, ma, x, dx, ddx)
        assert dq == pytest.approx((q[2] - q[0]) / (2 * h), rel=1e-6, abs=1e-9)
        assert ddq == pytest.approx((q[2] - 2 * q[1] + q[0]) / h**2, rel=1e-3, abs=1e-4)
    assert cog_equilibrium_rates(mb, com, ma, 0.1, 0.0, 0.0) == (0.0, 0.0)
