"""The wheels' ground forces: static balance (with a lateral CoG offset), Newton-Euler of the
whole robot in a turn, and the inner wheel lifting (or slipping) in a fast turn."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from spatial_helpers import ROBOTS, TABLE4, arm_posture, spatial_robot

from twmm_wbc.control.command import Torques
from twmm_wbc.robot.state import State
from twmm_wbc.sim.plant.contact import LIFT_OFF, SLIP
from twmm_wbc.sim.plant.exact import Plant3D


def _static_state(r, q_arm):
    """The static-equilibrium pitch of this posture and the arm's holding torques."""
    q0 = r.static_equilibrium_pitch(q_arm)
    c = np.concatenate(([0.4, -0.2, 0.7, q0, 0.0, 0.0], q_arm))
    return q0, r.generalized_gravity(c)[3:]


@pytest.mark.parametrize("name", ROBOTS)
def test_static_balance_with_a_lateral_offset(name):
    """At the static-equilibrium pitch with the arm held by its gravity torques (the arm
    turned sideways, so its CoG is off the sagittal plane): nothing accelerates,
    N_r + N_l = m g and (N_l - N_r) W / 2 = m g y_c (y to the left), no traction."""
    r = spatial_robot(name)
    q_arm = arm_posture(r)
    if name != "paper":
        q_arm[0] = 1.2  # every preset's first joint turns about the vertical
    q0, tau_arm = _static_state(r, q_arm)
    p = Plant3D(r)
    p.reset(State(x=0.4, y=-0.2, psi=0.7, q0=q0, q=q_arm, dq=np.zeros(r.n_arm)))
    assert np.abs(p.acceleration(Torques.per_wheel(0.0, 0.0, tau_arm))).max() < 1e-9
    ct = p.contact_forces(Torques.per_wheel(0.0, 0.0, tau_arm))
    weight = r.total_mass * r.gravity
    y_c = r.total_com_vehicle(p.c)[1]
    if name != "paper":
        assert abs(y_c) > 0.01  # the check below has an offset to see
    assert ct.N_r + ct.N_l == pytest.approx(weight, abs=1e-9)
    assert (ct.N_l - ct.N_r) * r.W / 2 == pytest.approx(weight * y_c, abs=1e-9)
    assert np.abs(np.concatenate((ct.F_r, ct.F_l))).max() < 1e-9
    assert ct.status == "ok" and ct.residual < 1e-9


def _world_contact(r, c, ct):
    """The two ground forces and their points in the world frame."""
    cp, sp = math.cos(c[2]), math.sin(c[2])
    Rv = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
    axle = np.array([c[0], c[1], r.R])
    out = []
    for F, N, side in ((ct.F_r, ct.N_r, -1.0), (ct.F_l, ct.N_l, 1.0)):
        point = axle + Rv @ np.array([0.0, side * r.W / 2, -r.R])
        out.append((point, Rv @ np.array([F[0], F[1], N])))
    return out


@pytest.mark.parametrize("name", ROBOTS)
def test_newton_euler_of_the_whole_robot_in_a_turn(name):
    """Driving and turning with the arm moving: the ground forces sum to m a_com - m g and
    their moment about the CoM is dL_G/dt (Pinocchio's centroidal dynamics of the same
    motion), to 1e-6; the rows two contacts cannot change hold (residual)."""
    r = spatial_robot(name)
    p = Plant3D(r, limit_torques=False)
    q_arm = arm_posture(r)
    q0, tau_hold = _static_state(r, q_arm)
    p.reset(State(q0=q0, q=q_arm, dq=0.2 * np.ones(r.n_arm), v=1.0, dpsi=0.8, psi=0.4))
    rng = np.random.default_rng(8)
    data = r.model.createData()
    checked = 0
    for k in range(200):
        tr, tl = 0.2 * r.wheel_effort * rng.uniform(-1, 1, 2)
        ta = tau_hold + rng.uniform(-0.5, 0.5, r.n_arm)
        if k % 40 == 0:
            dnu = p.acceleration(Torques.per_wheel(tr, tl, ta))
            ct = p.contact_forces(Torques.per_wheel(tr, tl, ta))
            q, v, a = p.q_pin(), p.v_pin(), r.chart.v(dnu)
            dh = pin.computeCentroidalMomentumTimeVariation(r.model, data, q, v, a)
            com = data.com[0].copy()
            forces = _world_contact(r, p.c, ct)
            total = sum(F for _, F in forces)
            weight = np.array([0.0, 0.0, -r.total_mass * r.gravity])
            assert total == pytest.approx(dh.linear - weight, abs=1e-6)
            assert total == pytest.approx(ct.ground_force(p.c[2]), abs=1e-12)
            moment = sum(np.cross(x - com, F) for x, F in forces)
            assert moment == pytest.approx(dh.angular, abs=1e-6)
            assert ct.residual < 1e-9
            # the stated rule for what statics leaves open: lateral force in proportion to N
            assert ct.F_r[1] * ct.N_l == pytest.approx(ct.F_l[1] * ct.N_r, abs=1e-9)
            checked += 1
        p.step(Torques.per_wheel(tr, tl, ta))
    assert checked == 5 and abs(p.state.dpsi) > 0.1


def _fast_turn(mu):
    """The paper robot at 3 m/s, balanced, turning left with opposite wheel torques (no net
    pitch torque) until the contact fails."""
    r = spatial_robot("paper")
    p = Plant3D(r, mu=mu)
    q0, tau_hold = _static_state(r, TABLE4)
    p.reset(State(q0=q0, q=TABLE4, dq=np.zeros(3), v=3.0))
    history = []
    for _ in range(1000):
        info = p.step(Torques.per_wheel(5.0, -5.0, tau_hold))
        history.append(info.contact)
        if p.contact_event is not None:
            break
    return r, p, history


def test_fast_turn_lifts_the_inner_wheel():
    """Turning left, the left (inner) wheel lifts: reported as lift-off with the time of the
    first step whose N_l <= 0, while the centripetal acceleration reaches what tips a rigid
    body over its outer wheel, g (W/2) / h (h the CoM height; within 15 %: wheel gyroscopics
    and the yaw acceleration shift it). The plant keeps a finite state."""
    r, p, history = _fast_turn(None)
    ev = p.contact_event
    assert ev is not None and ev.status == LIFT_OFF and ev.wheel == "left"
    last, before = history[-1], history[-2]
    assert last.N_l <= 0.0 < before.N_l and last.status == LIFT_OFF
    assert ev.t == pytest.approx(last.t) and 0.05 < ev.t < 0.5
    s = p.state
    h = r.total_com(p.c)[2]
    tip = r.gravity * (r.W / 2) / h
    assert s.v * s.dpsi == pytest.approx(tip, rel=0.15)
    assert np.all(np.isfinite(p.c)) and np.all(np.isfinite(p.nu))
    p.step(Torques.per_wheel(5.0, -5.0, np.zeros(3)))  # no exception: the caller decides to stop
    assert p.contact_event is ev


def test_friction_limit_reports_slip_first():
    """With mu = 0.5 the inner wheel needs more than mu N before anything lifts: slip, at
    the first step whose |F| / N exceeds mu."""
    _, p_lift, _ = _fast_turn(None)
    _, p, history = _fast_turn(0.5)
    ev = p.contact_event
    assert ev.status == SLIP and ev.t < p_lift.contact_event.t
    last, before = history[-1], history[-2]
    side = "F_l" if ev.wheel == "left" else "F_r"
    normal = "N_l" if ev.wheel == "left" else "N_r"
    ratio = [math.hypot(*getattr(c, side)) / getattr(c, normal) for c in (before, last)]
    assert ratio[0] <= 0.5 < ratio[1]
