"""Hard stops at the joint limits (sim/plant/joint_stops.py) in both plants: the joints stay within
their limits, energy is lost only at an impact (by the plastic loss), and a run that reaches no
stop is today's fast path exactly."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from twmm_wbc import State
from twmm_wbc.control.command import Torques
from twmm_wbc.sim import Plant
from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.plant.joint_stops import _hermite_root
from twmm_wbc.sim.scenario.robots import load_robot3d

ONE_DEG = math.radians(1.0)


def _z1_plant(joint_stops: bool) -> Plant3D:
    """The Z1 at rest, arm mid-range, at its static equilibrium pitch."""
    r = load_robot3d("z1")
    q = 0.5 * (np.maximum(r.lower, -np.pi) + np.minimum(r.upper, np.pi))
    p = Plant3D(r, joint_stops=joint_stops)
    p.reset(State(q0=r.static_equilibrium_pitch(q), q=q, dq=np.zeros(r.n_arm)))
    return p


def test_z1_with_30_nm_on_every_joint_stays_within_its_limits():
    """30 N m on every arm joint for 1 s: every joint runs into its upper stop and stays
    within 1 deg of its limits all along (without stops the same run turns joints through
    hundreds of degrees beyond them)."""
    p = _z1_plant(True)
    r = p.robot
    tau = np.full(r.n_arm, 30.0)
    worst = 0.0
    for _ in range(1000):
        info = p.step(Torques.per_wheel(0.0, 0.0, tau))
        q = p.state.q
        worst = max(worst, float(np.max(q - r.upper)), float(np.max(r.lower - q)))
    assert worst <= ONE_DEG
    assert info.at_stop == tuple(range(r.n_arm))  # each joint ended on a stop...
    np.testing.assert_allclose(p.state.q, r.upper, atol=ONE_DEG)  # ...its upper one
    free = _z1_plant(False)
    for _ in range(300):
        free.step(Torques.per_wheel(0.0, 0.0, tau))
    assert np.max(free.state.q - r.upper) > math.radians(90.0)


@pytest.mark.parametrize("method", ["rolling", "constrained"])
def test_planar_arm_at_its_torque_limits_stays_within_its_limits(method):
    """The planar arm's motors at their torque limits (limit_torques clips 1e3 N m to them)
    for 1 s: every joint ends on its upper stop, none ever beyond it by 1 deg."""
    p = Plant(method=method)
    r = p.robot
    p.reset(State.planar(q=np.array([0.3, 0.5, -0.2]), dq=np.zeros(3)))
    worst = 0.0
    for _ in range(1000):
        info = p.step(Torques.sagittal(0.0, np.full(3, 1e3)))
        q = p.state.q
        worst = max(worst, float(np.max(q - r.upper)), float(np.max(r.lower - q)))
    assert worst <= ONE_DEG
    assert info.at_stop == (0, 1, 2)
    np.testing.assert_allclose(p.state.q, r.upper, atol=1e-12)
    assert p.rolling_residual() < 1e-9  # the stops keep the wheels rolling


def _constrained_inverse_mass(p: Plant, j: int) -> float:
    """e_j^T M_c^-1 e_j of arm joint j on the full model with the rolling constraint A:
    M_c^-1 = M^-1 - M^-1 A^T (A M^-1 A^T)^-1 A M^-1 (the plant's metric, built here from
    Pinocchio's CRBA on its own)."""
    q = p.robot.chart_to_q(p.y)
    M = pin.crba(p.model, p.data, q)
    M = np.triu(M) + np.triu(M, 1).T
    Mi = np.linalg.inv(M)
    A = p.A
    Mc = Mi - Mi @ A.T @ np.linalg.solve(A @ Mi @ A.T, A @ Mi)
    e = np.zeros(p.model.nv)
    e[p.robot.idx_arm[j]] = 1.0
    return float(e @ Mc @ e)


def _impact_state(state: State, j: int, limit: float, dt: float) -> Plant:
    """A plant without stops at the instant joint j reaches ``limit`` from ``state``, found by
    bisection on the length of one step (RK4, exact to ~1e-13 at these lengths)."""
    free = Plant(joint_stops=False, max_step_angle=None)
    lo, hi = 0.0, dt
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        free.reset(state)
        free.dt = mid
        free.step(Torques.sagittal(0.0, np.zeros(3)))
        if free.state.q[j] < limit:
            lo = mid
        else:
            hi = mid
    free.reset(state)
    free.dt = lo
    free.step(Torques.sagittal(0.0, np.zeros(3)))
    return free


def test_energy_is_lost_only_at_the_impact_by_the_plastic_loss():
    """Zero motor torque, gravity: joint 1 falls onto its upper stop. The total energy is
    constant before the impact and while the joint is held (to 1e-9 J, the integrator's
    error), and drops at the impact by 1/2 dq^2 / (e^T M^-1 e) at the impact state, which the
    test finds on a plant without stops (to 1e-6 relative)."""
    p = Plant(max_step_angle=None)
    p.reset(State.planar(q=np.array([math.radians(100.0), 0.0, 0.0]), dq=np.zeros(3)))
    e0 = sum(p.energy())
    k_impact, before = None, None
    for k in range(400):
        start = p.state
        e_start = sum(p.energy())
        info = p.step(Torques.sagittal(0.0, np.zeros(3)))
        if info.at_stop:
            k_impact, before = k, (start, e_start)
            break
        assert abs(sum(p.energy()) - e0) < 1e-9
    assert k_impact is not None and k_impact > 50  # it fell for a while first
    drop = before[1] - sum(p.energy())
    hit = _impact_state(before[0], 0, p.robot.upper[0], p.dt)
    dq = hit.state.dq[0]
    assert dq > 1.0  # a real impact
    loss = 0.5 * dq**2 / _constrained_inverse_mass(hit, 0)
    assert drop == pytest.approx(loss, rel=1e-6)
    assert p.state.q[0] == p.robot.upper[0] and p.state.dq[0] == 0.0
    e_held, n_held = sum(p.energy()), 0
    while n_held < 200:  # held (until the falling body pulls it off): the stop does no work
        info = p.step(Torques.sagittal(0.0, np.zeros(3)))
        if info.at_stop != (0,):
            break
        n_held += 1
        assert abs(sum(p.energy()) - e_held) < 1e-9
    assert n_held >= 20


def test_a_joint_leaves_its_stop_when_the_torque_pulls_it_off():
    """Pressed into its stop, then driven the other way: the joint leaves it (the stop only
    pushes) and at_stop says so."""
    p = Plant()
    p.reset(State.planar(q=np.array([2.0, 0.0, 0.0]), dq=np.zeros(3)))
    for _ in range(100):
        info = p.step(Torques.sagittal(0.0, np.array([10.0, 0.0, 0.0])))
    assert 0 in info.at_stop
    info = p.step(Torques.sagittal(0.0, np.array([-10.0, 0.0, 0.0])))
    assert 0 not in info.at_stop and p.state.dq[0] < 0.0
    assert p.state.q[0] < p.robot.upper[0]


def test_a_run_that_reaches_no_stop_is_the_fast_path_exactly(table4):
    """Balanced-size torques that keep the arm inside its limits: the trajectory with stops
    on equals the one with stops off to 1e-12 (both take the unchanged fast path), in both
    plants."""
    plants = [Plant(joint_stops=s) for s in (True, False)]
    for p in plants:
        p.reset(State.planar(q0=0.05, q=table4, dq=np.zeros(3)))
        for k in range(300):  # the arm held near Table 4 by gravity and a PD, the wheel swung
            st = p.state
            tau = p.robot.generalized_gravity(st.reduced(p.robot.R)[0])[2:]
            tau += 20.0 * (table4 + 0.2 * math.sin(0.02 * k) - st.q) - 2.0 * st.dq
            info = p.step(Torques.sagittal(0.2 * math.sin(0.01 * k), tau))
            assert info.at_stop == ()
    np.testing.assert_allclose(plants[0].y, plants[1].y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(plants[0].v, plants[1].v, rtol=0, atol=1e-12)
    p3 = [_z1_plant(s) for s in (True, False)]
    for p in p3:
        q_ref = p.state.q
        for _ in range(200):  # the arm held by gravity and a PD, the wheels driving a turn
            st = p.state
            tau = p.robot.generalized_gravity(p.c)[3:] + 50.0 * (q_ref - st.q) - 5.0 * st.dq
            info = p.step(Torques.per_wheel(0.1, -0.1, tau))
            assert info.at_stop == ()
    np.testing.assert_allclose(p3[0].c, p3[1].c, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p3[0].nu, p3[1].nu, rtol=0, atol=1e-12)


def test_z1_joint_onto_its_stop_loses_energy_only_at_the_impact():
    """3D: the Z1's joint 2 (limits [0, 170] deg) 2 deg from its lower stop, turning into it
    at 2 rad/s, zero torque, gravity: the total energy is constant (to 1e-8 J a step) before
    the impact and while the joint is held, and drops at the impact."""
    r = load_robot3d("z1")
    q = 0.5 * (np.maximum(r.lower, -np.pi) + np.minimum(r.upper, np.pi))
    q[1] = math.radians(2.0)
    dq = np.zeros(r.n_arm)
    dq[1] = -2.0
    p = Plant3D(r, max_step_angle=None)
    p.reset(State(q0=r.static_equilibrium_pitch(q), q=q, dq=dq))
    e_prev = sum(p.energy())
    drops = []
    for _ in range(60):
        info = p.step(Torques.per_wheel(0.0, 0.0, np.zeros(r.n_arm)))
        e = sum(p.energy())
        drops.append((e_prev - e, 1 in info.at_stop))
        e_prev = e
    first = next(i for i, (_, at) in enumerate(drops) if at)
    assert all(abs(d) < 1e-8 for d, _ in drops[:first])
    assert drops[first][0] > 1e-3  # the impact takes energy
    held = [d for d, at in drops[first + 1 :] if at]
    assert held and all(abs(d) < 1e-8 for d in held)
    assert p.state.q[1] >= r.lower[1]


def test_hermite_root_finds_the_first_crossing():
    """The cubic through f = -1 at 0 and f = +1 at 1 with slopes 2 crosses 0 at 1/2; one that
    starts on the limit moving away and comes back crosses later than 0."""
    assert _hermite_root(-1.0, 1.0, 2.0, 2.0) == pytest.approx(0.5, abs=1e-12)
    s = _hermite_root(0.0, 1.0, -1.0, 4.0)  # f(s) = s^3 + s^2 - s: 0 at (sqrt(5) - 1) / 2
    assert s == pytest.approx((math.sqrt(5.0) - 1.0) / 2.0, abs=1e-12)
