"""The exact plant: energy, power balance, rolling, agreement with the reduced dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import PhysicalState, TwmmInputError
from twmm_wbc.sim import ExternalForce, Plant

RNG = np.random.default_rng(99)

#: both formulations of the plant must pass the physics checks
methods = pytest.mark.parametrize("method", ["rolling", "constrained"])


def table4_state(table4, q0=0.0):
    return PhysicalState(q0=q0, q=table4, dq=np.zeros(3))


@methods
def test_energy_conserved_free_fall_10s(table4, method):
    """Zero torque, q0 = 0.3 rad, arm free: |E - E0| / |E0| < 1e-4 over 10 s at dt = 1 ms."""
    p = Plant(dt=1e-3, method=method)
    p.reset(table4_state(table4, 0.3))
    e0 = sum(p.energy())
    worst_e, worst_roll = 0.0, 0.0
    for _ in range(10_000):
        p.step(0.0, np.zeros(3))
        worst_e = max(worst_e, abs(sum(p.energy()) - e0))
        worst_roll = max(worst_roll, p.rolling_residual())
    assert worst_e / abs(e0) < 1e-4
    assert worst_roll < 1e-9  # rolling without slip, x - R theta_w
    # it really fell and moved: the check is not on a robot at rest
    assert abs(p.state.q0) > 1.0


@methods
def test_rk4_converges_at_fourth_order(table4, method):
    """Halving the step cuts the energy error ~16x: the integrator, not the model, limits it."""
    errs = []
    for sub in (1, 2):
        p = Plant(dt=2e-3, substeps=sub, max_step_angle=None, method=method)
        p.reset(table4_state(table4, 0.3))
        e0 = sum(p.energy())
        for _ in range(500):
            p.step(0.0, np.zeros(3))
        errs.append(abs(sum(p.energy()) - e0))
    assert errs[0] / errs[1] > 10.0


def _energy_rate(p, tau_w, tau_arm, delta=1e-6):
    """dE/dt along the plant's own vector field, by a central difference of E (on the full
    model, whatever the plant integrates)."""
    y, v = p.y, p.v
    a = p.robot.S @ p.acceleration(tau_w, tau_arm)  # the full chart's acceleration
    es = []
    for s in (+delta, -delta):
        p.y, p.v = y + s * v, v + s * a
        es.append(sum(p.energy()))
    p.y, p.v = y, v
    return (es[0] - es[1]) / (2 * delta)


@methods
def test_power_balance_random_torques(table4, method):
    """dE/dt = tau_w (dtheta_w - dq0) + sum tau_i dq_i: the motor reacts on the body."""
    p = Plant(method=method)
    for trial in range(5):
        p.reset(PhysicalState(q0=RNG.uniform(-0.3, 0.3), q=table4, dq=RNG.normal(size=3),
                              dx=RNG.normal(), dq0=RNG.normal()))  # fmt: skip
        tau_w = RNG.uniform(-5, 5)
        tau_arm = RNG.uniform(-1.5, 1.5, 3)
        for k in range(300):
            if k % 50 == 0:
                power = p.motor_power(tau_w, tau_arm)
                rate = _energy_rate(p, tau_w, tau_arm)
                assert rate == pytest.approx(power, rel=1e-6, abs=1e-9), trial
            p.step(tau_w, tau_arm)
    # the reaction matters: without it (power tau_w dtheta_w) the balance fails
    assert abs(p.motor_power(1.0, np.zeros(3)) - p.state.dx / 0.2) > 1e-3


@methods
def test_energy_budget_over_a_run(table4, method):
    """E(T) - E(0) = integral of the motor power over a run with constant torques."""
    p = Plant(max_step_angle=None, method=method)
    p.reset(table4_state(table4, 0.05))
    tau_w, tau_arm = 0.8, np.array([0.5, -0.3, 0.1])
    e0 = sum(p.energy())
    work, prev = 0.0, p.motor_power(tau_w, tau_arm)
    for _ in range(2000):
        p.step(tau_w, tau_arm)
        now = p.motor_power(tau_w, tau_arm)
        work += 0.5 * (prev + now) * p.dt
        prev = now
    de = sum(p.energy()) - e0
    assert de == pytest.approx(work, rel=1e-4)


@methods
def test_constrained_aba_equals_reduced_dynamics(robot, table4, method):
    """The plant (either formulation) and S^T M S qdd = S^T (tau - h) agree."""
    p = Plant(robot, method=method)
    for _ in range(20):
        st = PhysicalState(
            theta_w=RNG.normal(), x=0.0, q0=RNG.uniform(-1, 1), q=RNG.uniform(-1.5, 1.5, 3),
            dx=RNG.normal(), dq0=RNG.normal(), dq=RNG.normal(size=3),
        )  # fmt: skip
        st.x = robot.R * st.theta_w
        p.reset(st)
        tau_w, tau_arm = RNG.uniform(-5, 5), RNG.uniform(-1, 1, 3)
        qr, vr = robot.reduced(st)
        rhs = robot.generalized_torque(tau_w, tau_arm) - robot.nonlinear_effects(qr, vr)
        expected = np.linalg.solve(robot.mass_matrix(qr), rhs)
        np.testing.assert_allclose(p.acceleration(tau_w, tau_arm), expected, atol=1e-9)


@methods
def test_static_equilibrium_pitch(robot, table4, method):
    """At the equilibrium pitch, with zero wheel torque and the arm held, ddq0 = 0."""
    q0 = robot.static_equilibrium_pitch(table4)
    assert 0.0 < q0 < 0.1  # the arm CoG is behind joint 1, so the robot leans forward a little
    p = Plant(robot, method=method)
    p.reset(table4_state(table4, q0))
    qr, _ = p.reduced_state()
    hold = robot.generalized_gravity(qr)[2:]  # arm torques that hold the posture
    acc = p.acceleration(0.0, hold)
    assert abs(acc[1]) < 1e-9
    np.testing.assert_allclose(acc, 0.0, atol=1e-9)
    # off equilibrium it does accelerate
    p.reset(table4_state(table4, q0 + 0.01))
    assert abs(p.acceleration(0.0, hold)[1]) > 1e-2


def test_torque_saturation_is_reported(table4):
    p = Plant()
    p.reset(table4_state(table4))
    info = p.step(25.0, [0.0, 7.0, -1.0])
    assert info.saturated and info.saturated_wheel
    assert info.tau_w == pytest.approx(10.0)
    np.testing.assert_array_equal(info.saturated_arm, [False, True, False])
    assert info.tau_arm[1] == pytest.approx(6.0)
    assert p.n_saturated == 1
    assert not p.step(1.0, [0.0, 0.0, 0.0]).saturated


def test_payload_adds_mass_at_the_end_effector(robot, table4):
    p = Plant(robot, payload=0.5)
    assert sum(i.mass for i in p.model.inertias) == pytest.approx(11.85)
    assert sum(i.mass for i in robot.model.inertias) == pytest.approx(11.35)  # untouched
    p.reset(table4_state(table4))
    p0 = Plant(robot)
    p0.reset(table4_state(table4))
    assert not np.allclose(p.acceleration(0, np.zeros(3)), p0.acceleration(0, np.zeros(3)))


@methods
def test_external_force_equals_generalized_force(robot, table4, method):
    """A horizontal push at the body CoM acts like J^T f on the reduced dynamics."""
    p = Plant(robot, method=method)
    st = table4_state(table4, 0.1)
    p.reset(st)
    base = p.acceleration(0.0, np.zeros(3))
    p.add_force(ExternalForce("body", (5.0, 0.0), start=0.0, duration=1.0))
    pushed = p.acceleration(0.0, np.zeros(3))
    qr, _ = robot.reduced(st)
    # the body CoM at (R theta_w + l0 sin q0, l0 cos q0): d x / d(theta_w, q0) = (R, l0 cos q0)
    gen = np.zeros(robot.n)
    gen[0] = 5.0 * robot.R
    gen[1] = 5.0 * 0.14 * np.cos(0.1)
    expected = base + np.linalg.solve(robot.mass_matrix(qr), gen)
    np.testing.assert_allclose(pushed, expected, atol=1e-9)
    # outside the window it is gone
    p.reset(st, t=2.0)
    np.testing.assert_allclose(p.acceleration(0.0, np.zeros(3)), base, atol=1e-12)


@pytest.mark.parametrize(
    "tau_w, tau_arm, match",
    [
        (0.0, [0.0, 0.0], "tau_arm"),
        (0.0, [[0.0, 0.0, 0.0]], "tau_arm"),
        (float("nan"), [0.0, 0.0, 0.0], "tau_w"),
        (0.0, [0.0, np.inf, 0.0], "tau_arm"),
        ("a", [0.0, 0.0, 0.0], "tau_w"),
    ],
)
def test_bad_torques_are_named(tau_w, tau_arm, match):
    p = Plant()
    p.reset()
    with pytest.raises(TwmmInputError, match=match):
        p.step(tau_w, tau_arm)


def test_bad_reset_and_options():
    p = Plant()
    with pytest.raises(TwmmInputError, match="roll"):
        p.reset(PhysicalState(x=1.0, theta_w=0.0))
    with pytest.raises(TwmmInputError, match="q4"):
        p.reset({"q4": 0.0})
    with pytest.raises(TwmmInputError, match="dt"):
        Plant(dt=0.0)
    with pytest.raises(TwmmInputError, match="substeps"):
        Plant(substeps=0)
    with pytest.raises(TwmmInputError, match="link"):
        p.add_force(ExternalForce("nolink", (1.0, 0.0), 0.0, 1.0))
    with pytest.raises(TwmmInputError, match="method"):
        Plant(method="fast")


def _random_rolling_state(robot):
    st = PhysicalState(
        theta_w=RNG.normal(), x=0.0, q0=RNG.uniform(-1, 1), q=RNG.uniform(-1.5, 1.5, 3),
        dx=RNG.normal(), dq0=RNG.normal() * 2, dq=RNG.normal(size=3) * 2,
    )  # fmt: skip
    st.x = robot.R * st.theta_w
    return st


def test_rolling_model_equals_constrained_plant(robot):
    """The rolling model (wheels' inertia as armature on x) and the constrained full model give
    the same accelerations, with friction, payload and external forces, one on a wheel rim."""
    forces = [
        ExternalForce("link3", (2.0, -3.0), 0.0, 1.0),
        ExternalForce("body", (-4.0, 1.0), 0.0, 1.0, point=(0.02, 0.1, 0.3)),
        ExternalForce("left_wheel", (3.0, 2.0), 0.0, 1.0, point=(0.0, 0.0, -0.2)),
    ]
    for opts in ({}, {"wheel_damping": 0.3, "arm_damping": 0.05}, {"payload": 0.4}):
        pr = Plant(robot, method="rolling", **opts)
        pc = Plant(robot, method="constrained", **opts)
        for _ in range(10):
            st = _random_rolling_state(robot)
            tau_w, tau_arm = RNG.uniform(-8, 8), RNG.uniform(-2, 2, 3)
            for p in (pr, pc):
                p.reset(st)
            np.testing.assert_allclose(pr.acceleration(tau_w, tau_arm),
                                       pc.acceleration(tau_w, tau_arm), atol=1e-9)  # fmt: skip
    # each force alone, so one wrong mapping cannot hide behind another
    for f in forces:
        pr, pc = Plant(robot, method="rolling"), Plant(robot, method="constrained")
        st = _random_rolling_state(robot)
        accs = []
        for p in (pr, pc):
            p.reset(st)
            free = p.acceleration(1.0, np.zeros(3))
            p.add_force(f)
            accs.append(p.acceleration(1.0, np.zeros(3)))
            assert np.abs(accs[-1] - free).max() > 1e-3, f.link  # the force does something
        np.testing.assert_allclose(accs[0], accs[1], atol=1e-9, err_msg=f.link)


def test_rolling_and_constrained_trajectories_agree(robot, table4):
    """Two simulated seconds under torques and a push: the two plants stay within 1e-9."""
    pr, pc = Plant(robot, method="rolling"), Plant(robot, method="constrained")
    st = table4_state(table4, 0.05)
    for p in (pr, pc):
        p.reset(st)
        p.add_force(ExternalForce("link2", (3.0, 0.0), 0.5, 0.2))
    for k in range(2000):
        tau_w = 2.0 * np.sin(3e-3 * k)
        tau_arm = np.array([0.3, -0.2, 0.1]) * np.cos(2e-3 * k)
        pr.step(tau_w, tau_arm)
        pc.step(tau_w, tau_arm)
    np.testing.assert_allclose(pr.y, pc.y, atol=1e-9)
    np.testing.assert_allclose(pr.v, pc.v, atol=1e-8)
    assert abs(pr.state.q0 - 0.05) > 0.01  # it moved


def test_rolling_model_rejects_an_off_axis_wheel(tmp_path):
    """A wheel whose CoM is off its axis is not a pure armature: the fast method says so."""
    from twmm_wbc import RobotDescriptionError, load_robot
    from twmm_wbc.model import default_urdf_path

    text = default_urdf_path().read_text()
    import re

    # move the left wheel's inertial origin 1 cm off the axle
    start = text.index('<link name="left_wheel"')
    link = text[start : text.index("</link>", start)]
    moved = re.sub(r'<origin xyz="[^"]*"', '<origin xyz="0.01 0 0"', link, count=1)
    assert moved != link
    path = tmp_path / "offaxis.urdf"
    path.write_text(text.replace(link, moved))
    robot = load_robot(path)
    with pytest.raises(RobotDescriptionError, match="constrained"):
        Plant(robot)
    Plant(robot, method="constrained")  # the reference formulation handles it
