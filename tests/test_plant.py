"""The plant: energy, power balance, equilibrium, payload, input checks, the formulation by name."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import State, TwmmInputError
from twmm_wbc.control.command import Torques
from twmm_wbc.errors import PlantError
from twmm_wbc.sim import ExternalForce, Plant
from twmm_wbc.sim.plant.sagittal import FORMULATIONS, METHODS
from twmm_wbc.sim.plant.sagittal_model import sagittal_model

RNG = np.random.default_rng(99)

#: both formulations of the plant must pass the physics checks
methods = pytest.mark.parametrize("method", ["rolling", "constrained"])


def table4_state(table4, q0=0.0):
    return State.planar(q0=q0, q=table4, dq=np.zeros(3))


@methods
def test_energy_conserved_free_fall_10s(table4, method):
    """Zero torque, q0 = 0.3 rad, arm free (no stops): |E - E0| / |E0| < 1e-4 over 10 s at
    dt = 1 ms."""
    p = Plant(dt=1e-3, method=method, joint_stops=False)
    p.reset(table4_state(table4, 0.3))
    e0 = sum(p.energy())
    worst_e, worst_roll = 0.0, 0.0
    for _ in range(10_000):
        p.step(Torques.sagittal(0.0, np.zeros(3)))
        worst_e = max(worst_e, abs(sum(p.energy()) - e0))
        worst_roll = max(worst_roll, p.rolling_residual())
    assert worst_e / abs(e0) < 1e-4
    assert worst_roll < 1e-9  # rolling without slip, x - R theta_w
    # it really fell and moved: the check is not on a robot at rest
    assert abs(p.state.q0) > 1.0


def _energy_rate(p, tau_w, tau_arm, delta=1e-6):
    """dE/dt along the plant's own vector field, by a central difference of E (on the full
    model, whatever the plant integrates)."""
    y, v = p.y, p.v
    a = p.robot.S @ p.acceleration(
        Torques.sagittal(tau_w, tau_arm)
    )  # the full chart's acceleration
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
        p.reset(State.planar(q0=RNG.uniform(-0.3, 0.3), q=table4, dq=RNG.normal(size=3),
                              dx=RNG.normal(), dq0=RNG.normal()))  # fmt: skip
        tau_w = RNG.uniform(-5, 5)
        tau_arm = RNG.uniform(-1.5, 1.5, 3)
        for k in range(300):
            if k % 50 == 0:
                power = p.motor_power(Torques.sagittal(tau_w, tau_arm))
                rate = _energy_rate(p, tau_w, tau_arm)
                assert rate == pytest.approx(power, rel=1e-6, abs=1e-9), trial
            p.step(Torques.sagittal(tau_w, tau_arm))
    # the reaction matters: without it (power tau_w dtheta_w) the balance fails
    assert abs(p.motor_power(Torques.sagittal(1.0, np.zeros(3))) - p.state.dx / 0.2) > 1e-3


@methods
def test_energy_budget_over_a_run(table4, method):
    """E(T) - E(0) = integral of the motor power over a run with constant torques (no stops:
    they would take energy at each impact)."""
    p = Plant(max_step_angle=None, method=method, joint_stops=False)
    p.reset(table4_state(table4, 0.05))
    tau_w, tau_arm = 0.8, np.array([0.5, -0.3, 0.1])
    e0 = sum(p.energy())
    work, prev = 0.0, p.motor_power(Torques.sagittal(tau_w, tau_arm))
    for _ in range(2000):
        p.step(Torques.sagittal(tau_w, tau_arm))
        now = p.motor_power(Torques.sagittal(tau_w, tau_arm))
        work += 0.5 * (prev + now) * p.dt
        prev = now
    de = sum(p.energy()) - e0
    assert de == pytest.approx(work, rel=1e-4)


@methods
def test_static_equilibrium_pitch(robot, table4, method):
    """At the equilibrium pitch, with zero wheel torque and the arm held, ddq0 = 0."""
    q0 = robot.static_equilibrium_pitch(table4)
    assert 0.0 < q0 < 0.1  # the arm CoG is behind joint 1, so the robot leans forward a little
    p = Plant(robot, method=method)
    p.reset(table4_state(table4, q0))
    qr, _ = p.reduced_state()
    hold = robot.generalized_gravity(qr)[2:]  # arm torques that hold the posture
    acc = p.acceleration(Torques.sagittal(0.0, hold))
    assert abs(acc[1]) < 1e-9
    np.testing.assert_allclose(acc, 0.0, atol=1e-9)
    # off equilibrium it does accelerate
    p.reset(table4_state(table4, q0 + 0.01))
    assert abs(p.acceleration(Torques.sagittal(0.0, hold))[1]) > 1e-2


def test_payload_adds_mass_at_the_end_effector(robot, table4):
    p = Plant(robot, payload=0.5)
    assert sum(i.mass for i in p.model.inertias) == pytest.approx(11.85)
    assert sum(i.mass for i in robot.model.inertias) == pytest.approx(11.35)  # untouched
    p.reset(table4_state(table4))
    p0 = Plant(robot)
    p0.reset(table4_state(table4))
    assert not np.allclose(
        p.acceleration(Torques.sagittal(0, np.zeros(3))),
        p0.acceleration(Torques.sagittal(0, np.zeros(3))),
    )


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
        p.step(Torques.sagittal(tau_w, tau_arm))


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("y", 0.05, "state.y = 0.05 (must be 0)"),
        ("psi", 0.1, "state.psi = 0.1 (must be 0)"),
        ("dpsi", -0.2, "state.dpsi = -0.2 (must be 0)"),
        ("theta_l", 0.5, "state.theta_l = 0.5 (must equal theta_r = 0.0)"),
    ],
)
def test_reset_refuses_a_state_off_the_sagittal_plane(table4, field, value, message):
    """The sagittal plant takes the State driving straight; a field that leaves the x-z plane
    is named (and the plant keeps its state)."""
    p = Plant()
    p.reset(table4_state(table4, 0.01))
    before = p.state.planar_dict()
    st = table4_state(table4)
    setattr(st, field, value)
    with pytest.raises(TwmmInputError) as err:
        p.reset(st)
    assert str(err.value).startswith(message + ": the sagittal plant drives straight")
    assert p.state.planar_dict() == before


def test_the_plants_state_is_a_state_driving_straight(table4):
    p = Plant()
    p.reset(table4_state(table4, 0.05))
    for _ in range(20):
        p.step(Torques.sagittal(0.3, np.array([0.1, -0.1, 0.05])))
    st = p.state
    assert type(st) is State and (st.y, st.psi, st.dpsi) == (0.0, 0.0, 0.0)
    assert st.theta_r == st.theta_l == st.theta_w and st.dx == st.v != 0.0
    assert list(st.planar_dict()) == st.planar_names()
    p.reset(st)  # its own state is one it takes back
    assert p.state.planar_dict() == st.planar_dict()


def test_bad_reset_and_options():
    p = Plant()
    with pytest.raises(TwmmInputError, match="roll"):
        p.reset(State.planar(x=1.0, theta_w=0.0, q=np.zeros(3), dq=np.zeros(3)))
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


def test_formulations_by_name():
    """method= names a formulation class; each builds and reports its own name back."""
    assert METHODS == ("rolling", "constrained") == tuple(FORMULATIONS)
    for name, cls in FORMULATIONS.items():
        p = Plant(method=name)
        assert p.method == name and type(p._dynamics) is cls


@methods
def test_chart_round_trip_and_state(table4, method):
    """y / v in the full chart survive the formulation's coordinates, whatever they are."""
    p = Plant(method=method)
    st = State.planar(theta_w=0.7, x=0.0, q0=0.2, q=table4, dx=0.3, dq0=-0.4, dq=[0.1, 0.2, 0.3])
    st.x = p.robot.R * st.theta_w
    p.reset(st)
    qr, vr = p.robot.reduced(st)
    np.testing.assert_allclose(p.y, p.robot.S @ qr, atol=1e-15)
    np.testing.assert_allclose(p.v, p.robot.S @ vr, atol=1e-15)
    got = p.state
    for name in ("x", "theta_w", "q0", "dx", "dq0"):
        assert getattr(got, name) == pytest.approx(getattr(st, name), abs=1e-15), name
    np.testing.assert_allclose(got.q, st.q, atol=0)
    np.testing.assert_allclose(got.dq, st.dq, atol=0)
    y, v = p.y, p.v
    p.y, p.v = y, v  # assigning the chart it reports changes nothing
    np.testing.assert_array_equal(p.y, y)
    np.testing.assert_array_equal(p.v, v)
    assert p.rolling_residual() < 1e-15


def test_options_and_forces_reach_the_integrator_and_formulation(table4):
    """substeps / max_step_angle / forces are the Plant's attributes as before, and act."""
    p = Plant(substeps=3, max_step_angle=None)
    assert p.substeps == 3 and p.max_step_angle is None and p.last_substeps == 0
    p.reset(table4_state(table4))
    p.step(Torques.sagittal(0.0, np.zeros(3)))
    assert p.last_substeps == 3
    p.substeps = 5
    p.step(Torques.sagittal(0.0, np.zeros(3)))
    assert p.last_substeps == 5
    push = ExternalForce("body", (5.0, 0.0), start=0.0, duration=1.0)
    free = p.acceleration(Torques.sagittal(0.0, np.zeros(3)))
    p.add_force(push)
    assert p.forces == [push]
    assert np.abs(p.acceleration(Torques.sagittal(0.0, np.zeros(3))) - free).max() > 1e-3
    p.forces = []
    np.testing.assert_array_equal(p.acceleration(Torques.sagittal(0.0, np.zeros(3))), free)


@methods
def test_an_overflowing_torque_raises_and_keeps_the_state(table4, method):
    """Unlimited 1e308 N m overflows the dynamics: PlantError (a TwmmInputError) naming the
    torque and its value, and the plant stays where it was (never a NaN state)."""
    p = Plant(limit_torques=False, method=method)
    p.reset(table4_state(table4))
    before = p.state.planar_dict()
    with pytest.raises(PlantError, match=r"not finite.*tau_w = 1e\+308 N m") as err:
        p.step(Torques.sagittal(1e308, np.zeros(3)))
    assert isinstance(err.value, TwmmInputError)
    assert p.state.planar_dict() == before and p.t == 0.0
    p.step(Torques.sagittal(0.0, np.zeros(3)))  # and it goes on from there
    assert p.t == pytest.approx(1e-3) and np.isfinite(list(p.state.planar_dict().values())).all()


def test_runaway_rates_hit_the_substep_cap(table4):
    """An arm at 1e5 rad/s (set by hand) would need ~2000 sub-steps: the step raises instead,
    naming the joint and its rate, and leaves the state as it was."""
    p = Plant(limit_torques=False)
    assert p.max_substeps == 1000
    p.reset(table4_state(table4))
    v = p.v
    v[p.robot.idx_arm[1]] = 1e5
    p.v = v
    before = p.state.planar_dict()
    with pytest.raises(PlantError, match=r"joint 'joint2' turns at 1e\+05 rad/s.*"
                       r"max_substeps = 1000"):  # fmt: skip
        p.step(Torques.sagittal(0.0, np.zeros(3)))
    assert p.state.planar_dict() == before and p.t == 0.0
    p.max_substeps = 5
    assert p._rk4.max_substeps == 5
    with pytest.raises(TwmmInputError, match="max_substeps"):
        Plant(max_substeps=0)


def test_a_step_to_unphysical_rates_raises_on_that_step(table4):
    """1e6 N m unlimited would spin joint 3 to ~1e9 rad/s in one step: that step raises (not
    the next), naming the rate and the bound, and keeps the state and time."""
    p = Plant(limit_torques=False)
    p.reset(table4_state(table4))
    before = p.state.planar_dict()
    with pytest.raises(PlantError, match=r"t = 0 s: joint 'joint3' turns at [\d.e+]+ rad/s after "
                       r"this 0\.001 s step, beyond the 1e\+03 rad/s"):  # fmt: skip
        p.step(Torques.sagittal(1e6, np.zeros(3)))
    assert p.state.planar_dict() == before and p.t == 0.0
    p.step(Torques.sagittal(0.0, np.zeros(3)))  # the plant goes on from there
    assert p.t == pytest.approx(1e-3)


def test_a_push_to_unphysical_speed_raises(table4):
    """A 1e6 N push unlimited (today it runs the robot to 16 km/s): the step on which the
    wheels' rolling dx / R passes the bound raises and keeps the state it started from; the
    steps before it ran."""
    p = Plant(limit_torques=False)
    p.reset(table4_state(table4))
    p.add_force(ExternalForce("body", (1e6, 0.0), start=0.0, duration=1.0))
    with pytest.raises(PlantError, match=r"joint 'base_x' rolls its wheels at [\d.e+]+ rad/s"):
        for _ in range(1000):
            before, t = p.state.planar_dict(), p.t
            p.step(Torques.sagittal(0.0, np.zeros(3)))
    assert p.state.planar_dict() == before and p.t == t
    assert 0.01 < t < 0.1 and abs(p.state.dx) < 5e3  # stopped well before 16 km/s


def test_payload_events_change_the_model_and_keep_the_state():
    import numpy as np

    from twmm_wbc.robot.loading import load_robot
    from twmm_wbc.robot.state import State
    from twmm_wbc.sim.plant.sagittal import PayloadEvent, Plant

    robot = sagittal_model(load_robot())
    plant = Plant(robot, payloads=[PayloadEvent(0.5, (0.0, 0.0, 0.02), start=0.05, stop=0.1)],
                  limit_torques=False)  # fmt: skip
    assert plant.robot is not robot
    plant.reset(State.planar(q0=0.05, q=np.radians([-30.0, 88.0, 55.0]), dq=np.zeros(3)))
    energies = []
    for _ in range(150):
        plant.step(Torques.sagittal(0.0, np.zeros(3)))
        energies.append((plant.t, sum(plant.energy())))
    t = np.array([e[0] for e in energies])
    e = np.array([e[1] for e in energies])
    for lo, hi in ((0.0, 0.05), (0.051, 0.1), (0.101, 0.15)):  # conserved between events
        w = (t > lo) & (t <= hi)
        assert np.ptp(e[w]) < 1e-6 * max(1.0, abs(e[w]).max())
    assert plant.robot.payload_mass == 0.0  # released
    # the event changes the model, not the state
    y0, v0 = plant.y, plant.v
    plant._apply_payloads(0.07)
    assert plant.robot.payload_mass == 0.5
    np.testing.assert_array_equal(plant.y, y0)
    np.testing.assert_array_equal(plant.v, v0)
    assert robot.payload_mass == 0.0 and robot.arm_mass == sagittal_model(load_robot()).arm_mass


def test_a_payload_carried_throughout_and_an_event_add_up():
    """``payload`` and ``payloads`` together: the model carries both (the event on top of the
    constant load, which stays after the release), and ``robot.payload_mass`` says so (the
    log's ``payload_true``); the caller's robot is left as it was."""
    import numpy as np
    import pinocchio as pin

    from twmm_wbc.robot.loading import load_robot
    from twmm_wbc.robot.state import State
    from twmm_wbc.sim.plant.sagittal import PayloadEvent, Plant

    robot = sagittal_model(load_robot())
    bare = pin.computeTotalMass(robot.model)
    plant = Plant(robot, payload=0.3, payloads=[PayloadEvent(0.2, start=0.0015, stop=0.0035)])
    plant.reset(State.planar(q=np.radians([-30.0, 88.0, 55.0]), dq=np.zeros(3)))
    carried = [plant.robot.payload_mass]
    for _ in range(5):
        plant.step(Torques.sagittal(0.0, np.zeros(3)))
        carried.append(plant.robot.payload_mass)
    assert carried == pytest.approx([0.3, 0.3, 0.3, 0.5, 0.5, 0.3])
    assert pin.computeTotalMass(plant.robot.model) == pytest.approx(bare + 0.3, abs=1e-12)
    assert robot.payload_mass == 0.0 and pin.computeTotalMass(robot.model) == bare


def test_reset_refuses_a_posture_outside_the_limits_and_a_non_finite_state(table4):
    """With stops, a posture beyond a joint's limit is refused naming the field, the value,
    the limits and the joint; a non-finite state is refused however it was built
    (State.trusted skips the constructor's checks). Without stops the posture is
    accepted; the plant's state is unchanged by a refused reset."""
    p = Plant()
    p.reset(table4_state(table4))
    before = p.state.planar_dict()
    q = table4.copy()
    q[1] = 3.2
    with pytest.raises(TwmmInputError, match=r"state\.q\[1\] = 3\.2 rad is outside the joint "
                       r"limits \[-2\.61799, 2\.61799\] rad of joint 2 \('joint2'\)"):  # fmt: skip
        p.reset(table4_state(q))
    bad = State.trusted_planar(0.0, 0.0, float("nan"), table4.copy(), 0.0, 0.0, np.zeros(3))
    with pytest.raises(TwmmInputError, match=r"state\.q0 = nan: must be a finite number"):
        p.reset(bad)
    dq = np.array([0.0, np.inf, 0.0])
    bad = State.trusted_planar(0.0, 0.0, 0.0, table4.copy(), 0.0, 0.0, dq)
    with pytest.raises(TwmmInputError, match=r"state\.dq\[1\] = inf"):
        p.reset(bad)
    assert p.state.planar_dict() == before
    r = p.robot
    on = np.array([r.upper[0], r.lower[1], r.upper[2]])
    p.reset(table4_state(on))  # on the limits is within them
    assert p.step(Torques.sagittal(0.0, np.zeros(3))).at_stop != ()
    free = Plant(joint_stops=False)
    free.reset(table4_state(np.radians([500.0, 500.0, 500.0])))
    assert free.state.q[0] == pytest.approx(np.radians(500.0))
