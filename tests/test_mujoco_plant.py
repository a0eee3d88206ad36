"""The MuJoCo plant against the exact plant: the same robot, torques and state (docs/mujoco.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("mujoco")

from control3d_helpers import exp1_like, exp2_like
from spatial_helpers import arm_posture, spatial_robot

from twmm_wbc.control.command import Torques
from twmm_wbc.errors import PlantError, TwmmInputError
from twmm_wbc.robot.state import State
from twmm_wbc.sim.plant.contact import SLIP
from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.plant.mujoco_model import MujocoOptions
from twmm_wbc.sim.plant.mujoco_plant import MujocoPlant
from twmm_wbc.sim.plant.wrenches import ExternalWrench
from twmm_wbc.sim.run.engine_compare import record_exact, replay, speed_step
from twmm_wbc.sim.run.policy import run_policy

#: The agreement the tolerance study of docs/mujoco.md supports at the default settings
#: (timestep 5e-4 s, solref 2 ms), over 0.5 s of replayed closed-loop torques: angles [rad],
#: the axle's position [m], rates [rad/s, m/s], normal forces [N] once the soft contact has
#: settled to the first torques (SETTLE steps; the study's worst: 3.7e-4 rad, 3.5e-5 m,
#: 2.6e-3, 0.02 N).
ANGLE_TOL, POSITION_TOL, RATE_TOL, FORCE_TOL = 1e-3, 1e-3, 1e-2, 0.1
#: Steps of 1 ms after which the normal forces compare (the contact's 2 ms time constant:
#: 0.7 N off at the first step, 0.014 N at the fifth, on the Z1).
SETTLE = 5
#: The ice of the slip test: a floor below the 0.03 that the 3D speed reference's 0.3 m/s^2
#: needs, and a run [s] long enough for a 1 m/s step at that acceleration (docs/mujoco.md).
ICE_MU, ICE_RUN = 0.025, 7.0
#: The velocity loop's learnt lean on terrain [1/s] (``[controller] k_lean``): its model is the
#: flat floor's, and the lean a ramp needs it otherwise finds through a position lag.
TERRAIN_K_LEAN = 1.0


def _balanced(name: str, **rates) -> tuple:
    robot = spatial_robot(name)
    q = arm_posture(robot)
    q0 = robot.static_equilibrium_pitch(q)
    return robot, State(q0=q0, q=q, dq=np.zeros(robot.n_arm), **rates)


def test_reset_puts_the_state_in_the_exact_plants_chart():
    robot, _ = _balanced("z1")
    q = arm_posture(robot) + 0.1
    s = State(x=1.5, y=-0.7, psi=2.9, q0=0.12, theta_r=4.0, theta_l=-3.0, q=q, v=0.4,
                     dpsi=-0.6, dq0=0.3, dq=np.linspace(-0.5, 0.5, robot.n_arm))  # fmt: skip
    plant = MujocoPlant(robot, mu=1.0)
    plant.reset(s)
    out = plant.state
    assert np.allclose(out.chart(), s.chart(), atol=1e-12)
    assert np.allclose(out.rates(), s.rates(), atol=1e-12)
    assert np.allclose(plant.wheel_rates(), s.wheel_rates(robot.R, robot.W), atol=1e-12)
    assert plant.rolling_residual() < 1e-12 and plant.no_skid_residual() < 1e-12  # it rolls
    assert np.allclose(plant.c, s.chart(), atol=1e-12) and np.allclose(plant.nu, s.rates())
    assert plant.state_dict()["dtheta_r"] == pytest.approx(s.wheel_rates(robot.R, robot.W)[0])


@pytest.mark.parametrize("name", ["paper", "z1"])
def test_standing_still_the_wheels_carry_the_weight(name):
    robot, s0 = _balanced(name)
    plant = MujocoPlant(robot, mu=1.0)
    plant.reset(s0)
    hold = robot.generalized_gravity(s0.chart())[3:]
    contact = plant.contact_forces(Torques.per_wheel(0.0, 0.0, hold))
    weight = robot.total_mass * robot.gravity
    assert contact.status == "ok"
    assert contact.N_r + contact.N_l == pytest.approx(weight, rel=1e-6)
    assert contact.N_r == pytest.approx(contact.N_l, rel=1e-3)


@pytest.mark.parametrize("name", ["paper", "z1"])
def test_open_loop_replay_agrees_with_the_exact_plant(name):
    """The exact plant's closed-loop torques (0.5 s driving 0.3 m/s and turning 0.2 rad/s
    from 1 deg off balance) replayed open loop on MuJoCo with a floor that grips."""
    run = record_exact(spatial_robot(name))
    plant = MujocoPlant(run.robot, mu=5.0)
    got = replay(plant, run, settle=SETTLE)
    assert got.angles < ANGLE_TOL and got.position < POSITION_TOL
    assert got.rates < RATE_TOL and got.forces < FORCE_TOL
    assert run.states[-1].psi > 0.09  # it did turn (0.5 s at 0.2 rad/s): the test is not idle
    assert plant.rolling_residual() < 1e-3


def test_the_cylinder_wheel_agrees_worse_than_the_sphere():
    """The reason for the default wheel shape: a cylinder's rim edges are not the exact
    plant's point contact in the wheel's plane (the study's figures: 0.2 rad vs 1e-4)."""
    run = record_exact(spatial_robot("paper"), steps=300)
    shapes = ("sphere", "cylinder")
    angles = [replay(MujocoPlant(run.robot, mu=5.0, options=MujocoOptions(wheel_shape=s)),
                     run).angles for s in shapes]  # fmt: skip
    assert angles[0] < ANGLE_TOL < angles[1], angles


def test_a_push_moves_both_engines_alike():
    robot, s0 = _balanced("paper")
    push = ExternalWrench("body", (20.0, 0.0, 0.0), start=0.05, duration=0.1, point=(0, 0, 0.3))
    plants = [Plant3D(robot, mu=None), MujocoPlant(robot, mu=5.0)]
    hold = robot.generalized_gravity(s0.chart())[3:]
    for plant in plants:
        plant.add_force(push)
        plant.reset(s0)
        for _ in range(150):
            plant.step(Torques.per_wheel(0.0, 0.0, hold))
    exact, mj = (p.state for p in plants)
    assert abs(exact.v) > 0.1 and abs(exact.q0 - s0.q0) > 0.05  # the push moved it
    assert abs(mj.v - exact.v) < RATE_TOL and abs(mj.q0 - exact.q0) < ANGLE_TOL
    with pytest.raises(TwmmInputError, match=r"force\.link"):
        plants[1].add_force(ExternalWrench("nope", (1.0, 0.0, 0.0), 0.0, 1.0))


def test_the_arm_stops_at_its_limits():
    """The Z1 with 30 N m on every joint for 0.5 s: within 1 deg of its limits (MuJoCo's
    soft limit, as stiff as the contact); without the stops it spins through them until
    MuJoCo finds the simulation unstable, which is a PlantError, not a silent reset."""
    robot, s0 = _balanced("z1")
    plant = MujocoPlant(robot, mu=1.0)
    plant.reset(s0)
    for _ in range(500):
        info = plant.step(Torques.per_wheel(0.0, 0.0, np.full(robot.n_arm, 30.0)))
    q = plant.state.q
    assert info.at_stop and all(q[i] >= robot.upper[i] for i in info.at_stop)
    assert np.all(q <= robot.upper + math.radians(1.0))
    assert np.all(q >= robot.lower - math.radians(1.0))
    assert np.max(q - robot.upper) > -math.radians(1.0)  # pushed against a stop
    free = MujocoPlant(robot, mu=1.0, joint_stops=False)
    free.reset(s0)
    beyond = 0.0
    with pytest.raises(PlantError, match="unstable"):
        for _ in range(500):
            free.step(Torques.per_wheel(0.0, 0.0, np.full(robot.n_arm, 30.0)))
            beyond = max(beyond, float(np.max(free.state.q - robot.upper)))
    assert beyond > 1.0
    assert np.all(np.isfinite(free.state.chart()))  # the state before the bad step


def test_bad_input_names_the_field(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where MuJoCo would write MUJOCO_LOG.TXT
    robot, s0 = _balanced("paper")
    with pytest.raises(TwmmInputError, match="dt"):
        MujocoPlant(robot, dt=7e-4)
    with pytest.raises(TwmmInputError, match="wheel_shape"):
        MujocoPlant(robot, options=MujocoOptions(wheel_shape="torus"))
    plant = MujocoPlant(robot)
    with pytest.raises(TwmmInputError, match=r"state.q\[1\]"):
        plant.reset(State(q=np.array([0.0, 9.0, 0.0]), dq=np.zeros(3)))
    with pytest.raises(TwmmInputError, match="tau_arm"):
        plant.step(Torques.per_wheel(0.0, 0.0, np.zeros(2)))
    plant.reset(s0)
    bad = MujocoPlant(robot, limit_torques=False)
    bad.reset(s0)
    before = bad.state
    with pytest.raises(PlantError, match=r"unstable.*huge value in CTRL"):
        bad.step(Torques.per_wheel(1e300, -1e300, np.zeros(3)))
    assert np.array_equal(bad.state.chart(), before.chart())  # the state is kept
    assert list(tmp_path.iterdir()) == []  # MuJoCo's warning is the error, not a log file


def test_torques_are_clipped_at_the_limits():
    robot, s0 = _balanced("paper")
    plant = MujocoPlant(robot)
    plant.reset(s0)
    info = plant.step(Torques.per_wheel(50.0, -50.0, np.array([100.0, 0.0, 0.0])))
    assert (info.tau_r, info.tau_l) == (robot.wheel_effort[0], -robot.wheel_effort[1])
    assert info.saturated and info.saturated_wheels == (True, True)
    assert info.tau_arm[0] == robot.arm_effort[0] and list(info.saturated_arm) == [1, 0, 0]


def test_on_ice_a_hard_torque_spins_the_wheels_and_the_runner_goes_on():
    """mu = 0.05: 2 N m on each wheel needs 10 N of traction where 0.05 N = 2.8 N is all
    there is; the wheels spin ahead of the base, the plant says slip, and the run goes on.
    On mu = 1 the same torques roll."""
    robot, s0 = _balanced("paper")
    hold = robot.generalized_gravity(s0.chart())[3:]

    def policy(t, state):
        return 2.0, 2.0, hold

    ice = MujocoPlant(robot, mu=0.05)
    log = run_policy(ice, policy, s0, 0.05, fall_limit=math.pi)
    assert log.status == "balanced" and log.t_end == pytest.approx(0.05)
    assert log.event["status"] == SLIP
    assert robot.R * ice.wheel_rates().mean() - ice.state.v > 0.1  # spinning ahead
    assert ice.rolling_residual() > 0.1
    grip = MujocoPlant(robot, mu=1.0)
    run_policy(grip, policy, s0, 0.05, fall_limit=math.pi)
    assert grip.rolling_residual() < 1e-3 and grip.contact_event is None


@pytest.mark.slow
def test_on_ice_the_controller_slips_and_recovers():
    """The figure of docs/mujoco.md: the speed reference of a 3D robot accelerates at up to
    0.3 m/s^2 (``STATION_KEEPING.max_accel``), which needs a floor of mu ~0.03; on mu = 0.025
    the paper's robot slips for about 3 s under a 1 m/s speed step (its wheels up to 0.85 m/s
    ahead of the base), keeps its balance and gets going (a 7 s run: the step takes 3.5 s
    at that acceleration); on mu = 1 the same command does not slip."""
    robot = spatial_robot("paper")
    plant = MujocoPlant(robot, mu=ICE_MU)
    ice = speed_step(plant, 1.0, 0.5, ICE_RUN)
    assert not ice["fallen"] and plant.contact_event is not None
    assert ice["slip"].max() > 0.1 and np.max(ice["rim"] - ice["v"]) > 0.1
    assert ice["slip"][-200:].max() < 0.01  # rolling again at the end
    assert ice["v"][-1] > 0.9  # and it got going
    dry = speed_step(MujocoPlant(robot, mu=1.0), 1.0, 0.5, ICE_RUN)
    assert not dry["fallen"] and dry["slip"].max() < 0.01


@pytest.mark.slow
@pytest.mark.parametrize("experiment", [exp1_like, exp2_like])
def test_the_controller_holds_on_mujoco_as_on_the_exact_plant(experiment):
    """exp1 / exp2 (shortened) on the Z1: the same pitch tracking and CoG figures within
    10 % (the full runs' table is docs/mujoco.md's)."""
    robot = spatial_robot("z1")
    exact = experiment("z1", duration=4.0)
    mj = experiment("z1", duration=4.0, plant=MujocoPlant(robot, mu=1.0))
    assert not exact.fallen and not mj.fallen
    for run in (exact, mj):
        run.pitch_err = np.max(np.abs(run.q0 - run.log["q0_cmd"]))
    assert mj.pitch_err == pytest.approx(exact.pitch_err, rel=0.1)
    assert np.max(np.abs(mj.q0 - exact.q0)) < math.radians(0.1)
    assert np.min(mj.N_r) > 0.9 * mj.N_static


def _drive(robot: str, plant: dict, duration: float):
    """The Z1 (or ``robot``) driven at 0.3 m/s (ramped up over 1 s) on MuJoCo over the
    ``plant`` table's terrain, the velocity loop learning the lean the terrain needs
    (:data:`TERRAIN_K_LEAN`); the contact points' largest slip on the ramp's part of the run
    (x > 1 m) is kept in ``metrics["ramp_slip"]``."""
    from twmm_wbc.sim.run.control_policy import ControlPolicy3D
    from twmm_wbc.sim.run.plant3d_setup import build_plant, initial_state
    from twmm_wbc.sim.scenario.parse import parse_scenario

    sc = parse_scenario({
        "robot": robot, "duration": duration,
        "initial": {"q0_deg": "equilibrium", "q_deg": [0.0, 85.0, -82.5, 0.0, 0.0, 0.0]},
        "controller": {"arm_task": "cog", "k_lean": TERRAIN_K_LEAN},
        "commands": {"v": {"kind": "ramp", "start": 0.0, "stop": 1.0, "from": 0.0, "to": 0.3},
                     "x_cog": "hold", "z_cog": "hold"},
        "plant": {"engine": "mujoco", "mu": 1.0} | plant})  # fmt: skip
    mj = build_plant(sc)
    policy = ControlPolicy3D(sc.control, mj.robot, sc.dt, sc.fall_limit)
    slip = [0.0]

    def watched(t, state):
        if state.x > 1.0:
            slip[0] = max(slip[0], mj.rolling_residual())
        return policy(t, state)

    log = run_policy(mj, watched, initial_state(sc), sc.duration, fall_limit=sc.fall_limit)
    return log, mj, slip[0]


@pytest.mark.slow
def test_the_z1_drives_up_a_5_deg_ramp_and_over_a_1_cm_bump():
    """docs/mujoco.md's terrain acceptance: up a 5 deg ramp (from x = 0.5 m) at 0.3 m/s the
    Z1 stays up and climbs (0.7 m along x in 6 s; 0.95 m measured: it slows to ~0.1 m/s at
    the kink while it leans into the slope, and speeds up again), rolling (the slip at the
    contact point on the ramp, found along the contact normal, stays below the plant's slip
    speed; straight below the axle it would read ~v sin 5 deg = 0.026 m/s), leaning into the
    slope (its pitch more than 5 deg ahead of the flat floor's equilibrium; 8.8 deg
    measured); over a 1 cm box it stays up, the wheels slip at its edge and hop (a
    lift-off)."""
    log, ramp, slip = _drive("z1", {"slope_deg": 5.0, "slope_x": 0.5}, 6.0)
    c = log.columns
    assert not log.fallen and c["x"][-1] > 1.2 and slip < ramp.slip_speed
    assert np.mean(c["q0"][c["x"] > 1.0]) > c["q0"][0] + math.radians(5.0)
    log, bump, _ = _drive("z1", {"bumps": [{"height": 0.01, "x": 0.5, "length": 0.2}]}, 5.0)
    c = log.columns
    assert not log.fallen and c["x"][-1] > 1.0
    assert bump.contact_event is not None and bump.contact_event.t > 1.0  # at the bump
    assert min(np.min(c["N_r"]), np.min(c["N_l"])) == 0.0  # a wheel in the air


def test_a_start_on_a_bump_or_on_the_ramp_is_refused_naming_it():
    """reset() starts the robot at the axle height R, so its wheels must stand on the flat
    floor: on (or within R of) a bump or past the ramp's start is an input error."""
    from twmm_wbc.sim.plant.terrain import Bump

    robot, s0 = _balanced("paper")
    plant = MujocoPlant(robot, bumps=[Bump(0.01, 0.05, 0.1)], slope_deg=5.0, slope_x=2.0)
    with pytest.raises(TwmmInputError, match=r"reset: a wheel at x = 0 m stands on or against "
                       r"bumps\[0\] \(x 0.05 .. 0.15 m\)"):  # fmt: skip
        plant.reset(s0)
    s0.x = 2.5
    with pytest.raises(TwmmInputError, match=r"reset: a wheel at x = 2.5 m is on the ramp"):
        plant.reset(s0)
    s0.x = -0.5
    plant.reset(s0)
    assert plant.state.x == pytest.approx(-0.5, abs=1e-9)
    with pytest.raises(TwmmInputError, match=r"bumps\[0\]: expected height \[m\], x \[m\]"):
        MujocoPlant(robot, bumps=[{"height": 0.01}])
