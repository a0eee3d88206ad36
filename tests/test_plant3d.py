"""The exact 3D plant: it is today's planar plant when it does not turn; energy, power,
rolling, no-skid and heading hold for every mounted arm; torques, inputs, forces, payloads."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from spatial_helpers import ROBOTS, TABLE4, arm_posture, spatial_robot

from twmm_wbc import State
from twmm_wbc.control.command import Torques
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.plant.sagittal import Plant
from twmm_wbc.sim.plant.wrenches import ExternalWrench


def _pd(q0_eq, q0, dq0, q, dq, t):
    """A smooth balancing law (both plants get it from their own state): wheels on the pitch,
    the arm held about Table 4 with a slow sway."""
    tau_arm = 8.0 * (TABLE4 + 0.2 * np.sin(2.0 * t) - q) - 1.0 * dq
    return 40.0 * (q0 - q0_eq) + 6.0 * dq0, tau_arm


def test_equal_wheels_without_turning_is_the_planar_plant():
    """Paper robot, equal wheel torques, zero yaw rate: the 3D state equals the planar Plant's
    to 1e-9 over 2 s, and the wheels' normal forces sum to the planar motion's vertical
    balance m (g + a_com,z) (its longitudinal forces to m a_com,x)."""
    p2, p3 = Plant(), Plant3D(spatial_robot("paper"))
    q0_eq = p2.robot.static_equilibrium_pitch(TABLE4)
    p2.reset(State.planar(q0=q0_eq + 0.02, q=TABLE4, dq=np.zeros(3), dx=0.3))
    p3.reset(State(q0=q0_eq + 0.02, q=TABLE4, dq=np.zeros(3), v=0.3))
    planar = p2.robot
    data = planar.model.createData()
    worst, worst_force = 0.0, 0.0
    for k in range(2000):
        t = k * 1e-3
        s2, s3 = p2.state, p3.state
        tw, ta = _pd(q0_eq, s2.q0, s2.dq0, s2.q, s2.dq, t)
        tw3, ta3 = _pd(q0_eq, s3.q0, s3.dq0, s3.q, s3.dq, t)
        if k % 100 == 0:  # the planar motion's CoM acceleration, at this step's start
            a = planar.S @ p2.acceleration(Torques.sagittal(tw, ta))
            pin.centerOfMass(planar.model, data, planar.chart_to_q(p2.y), p2.v, a)
            m = planar.total_mass
        p2.step(Torques.sagittal(tw, ta))
        info = p3.step(Torques.per_wheel(0.5 * tw3, 0.5 * tw3, ta3))
        if k % 100 == 0:
            ct = info.contact
            weight = m * (planar.gravity + data.acom[0][2])
            worst_force = max(
                worst_force,
                abs(ct.N_r + ct.N_l - weight),
                abs(ct.F_r[0] + ct.F_l[0] - m * data.acom[0][0]),
                abs(ct.N_r - ct.N_l),
            )
        s2, s3 = p2.state, p3.state
        worst = max(
            worst,
            abs(s2.x - s3.x), abs(s2.theta_w - s3.theta_r), abs(s2.theta_w - s3.theta_l),
            abs(s2.q0 - s3.q0), np.abs(s2.q - s3.q).max(), abs(s2.dx - s3.v),
            abs(s2.dq0 - s3.dq0), np.abs(s2.dq - s3.dq).max(), abs(s3.y), abs(s3.psi),
            abs(s3.dpsi),
        )  # fmt: skip
    assert worst < 1e-9
    assert worst_force < 1e-9
    assert abs(p3.state.q0 - q0_eq) < 0.05  # it balanced: a real motion, not a fall


def _spin_start(r) -> State:
    """Spinning and pitching, the arm moving: a start that exercises every coupling."""
    n = r.n_arm
    return State(
        q0=0.05, q=arm_posture(r), dq=0.3 * np.cos(np.arange(n)), v=0.4, dpsi=1.5, dq0=0.3,
        theta_r=0.2, theta_l=-0.1, psi=0.3,
    )  # fmt: skip


#: The sub-step guard of the energy tests [rad]. With zero torques the robot falls and its limp
#: arm whips up to ~800 rad/s (the Kinova's light wrist); at the default 0.05 rad per sub-step
#: RK4 then drifts by up to 5.4e-5 (Kinova), 2.5e-6 (Z1), 1.0e-6 (Panda) of the energy in 10 s;
#: at 0.01 rad every arm stays below 1e-7.
FINE_STEP_ANGLE = 0.01


def _run_free(name: str, duration: float) -> None:
    r = spatial_robot(name)
    p = Plant3D(r, max_step_angle=FINE_STEP_ANGLE, joint_stops=False)  # the free arm
    p.reset(_spin_start(r))
    e0 = sum(p.energy())
    scale = max(abs(e0), 1.0)
    zero = np.zeros(r.n_arm)
    worst = 0.0
    for k in range(round(duration / p.dt)):
        p.step(Torques.per_wheel(0.0, 0.0, zero))
        if k % 50 == 0:
            worst = max(worst, abs(sum(p.energy()) - e0) / scale)
            assert p.no_skid_residual() < 1e-9 and p.rolling_residual() < 1e-9
            assert _heading_rate_error(p) < 1e-9
    assert worst < 1e-6, f"{name}: relative energy drift {worst:.2e}"
    assert abs(sum(p.energy()) - e0) / scale < 1e-6
    assert p.heading_residual() < 1e-9
    assert p.no_skid_residual() < 1e-9 and p.rolling_residual() < 1e-9


def _heading_rate_error(p: Plant3D) -> float:
    """|dpsi - R (dtheta_r - dtheta_l) / W| with every rate read from Pinocchio's kinematics:
    the root's yaw rate and each wheel's spin about the axle."""
    m, d, r = p.model, p.data, p.robot
    pin.forwardKinematics(m, d, p.q_pin(), p.v_pin())
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    axle = d.oMi[r.root_id].rotation[:, 1]
    spin = [pin.getVelocity(m, d, j, lwa).angular @ axle for j in r.wheel_ids]
    dpsi = pin.getVelocity(m, d, r.root_id, lwa).angular[2]
    return abs(dpsi - r.R * (spin[0] - spin[1]) / r.W)


@pytest.mark.parametrize("name", ROBOTS)
def test_free_motion_conserves_energy_and_constraints(name):
    """Zero torques, no damping, a spinning and pitching start: energy drift < 1e-6 relative,
    no-skid and rolling residuals < 1e-9, heading rate = R (dtheta_r - dtheta_l) / W (1 s;
    the 10 s version is marked slow)."""
    _run_free(name, 1.0)


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
def test_free_motion_conserves_energy_over_10s(name):
    _run_free(name, 10.0)


def _energy_rate(p: Plant3D, dnu: np.ndarray, eps: float = 1e-6) -> float:
    """dE/dt along the motion (c, nu, dnu), by central differences of Pinocchio's energy."""
    r = p.robot
    c, nu = p.c, p.nu
    dc = r.chart.rate(c, nu)

    def energy(cc, vv):
        q, v = r.chart.q(cc), r.chart.v(vv)
        return pin.computeKineticEnergy(p.model, p.data, q, v) + pin.computePotentialEnergy(
            p.model, p.data, q
        )

    return (energy(c + eps * dc, nu + eps * dnu) - energy(c - eps * dc, nu - eps * dnu)) / (2 * eps)


@pytest.mark.parametrize("name", ROBOTS)
def test_power_balance(name):
    """With torques (and the wheels' viscous friction): dE/dt = the motors' power minus the
    friction's to 1e-6 relative, instantaneously along a run, and integrated over it."""
    r = spatial_robot(name)
    p = Plant3D(
        r, limit_torques=False, wheel_damping=0.05, arm_damping=0.02, joint_stops=False
    )  # no impacts: the power balance of the smooth motion
    p.reset(_spin_start(r))
    rng = np.random.default_rng(2)
    e0 = sum(p.energy())
    work = 0.0

    def power(tr, tl, ta):
        v = p.v_pin()
        return p.motor_power(Torques.per_wheel(tr, tl, ta)) - float(np.sum(p.dynamics.B * v * v))

    for k in range(150):  # each torque held two steps: Simpson's rule over them
        tr, tl = rng.uniform(-2, 2, 2)
        ta = rng.uniform(-1, 1, r.n_arm)
        p0 = power(tr, tl, ta)
        if k % 30 == 0:
            rate = _energy_rate(p, p.acceleration(Torques.per_wheel(tr, tl, ta)))
            assert rate == pytest.approx(p0, abs=1e-6 * max(1.0, abs(p0)))
        p.step(Torques.per_wheel(tr, tl, ta))
        p1 = power(tr, tl, ta)
        p.step(Torques.per_wheel(tr, tl, ta))
        work += (p0 + 4.0 * p1 + power(tr, tl, ta)) * p.dt / 3.0
    assert sum(p.energy()) - e0 == pytest.approx(work, abs=1e-6 * max(1.0, abs(e0)))


def test_external_wrench_power():
    """A force and torque on a link: dE/dt = the wrench's power (sign and lever arm checked)."""
    r = spatial_robot("panda")
    p = Plant3D(r)
    p.reset(_spin_start(r))
    p.add_force(ExternalWrench("panda_link5", (3.0, -2.0, 5.0), 0.0, 1.0, (0.05, 0.0, 0.1),
                               torque=(0.5, 0.2, -0.3)))  # fmt: skip
    rate = _energy_rate(p, p.acceleration(Torques.per_wheel(0.0, 0.0, np.zeros(r.n_arm))))
    assert rate == pytest.approx(p.external_power(), abs=1e-7)
    assert abs(p.external_power()) > 0.1
    with pytest.raises(TwmmInputError, match="unknown link 'nope'"):
        p.add_force(ExternalWrench("nope", (1, 0, 0), 0.0, 1.0))


def test_wheel_torques_saturate_per_wheel():
    p = Plant3D(spatial_robot("paper"))
    p.reset(State(q=TABLE4, dq=np.zeros(3)))
    info = p.step(Torques.per_wheel(100.0, -2.0, np.array([0.0, 50.0, 0.0])))
    assert (info.tau_r, info.tau_l) == (5.0, -2.0)
    assert info.saturated_wheels == (True, False)
    assert list(info.saturated_arm) == [False, True, False]
    assert info.tau_arm[1] == 6.0
    assert p.n_saturated == 1


def test_differential_torque_turns_left():
    """tau_r > tau_l turns left (psi grows) and the right wheel spins faster; no net pitch
    torque."""
    p = Plant3D(spatial_robot("paper"))
    p.reset(State(q=TABLE4, dq=np.zeros(3)))
    for _ in range(100):
        p.step(Torques.per_wheel(1.0, -1.0, np.zeros(3)))
    s = p.state_dict()
    assert s["psi"] > 0.0 and s["dpsi"] > 0.0
    assert s["dtheta_r"] > s["dtheta_l"]
    assert s["dx"] == pytest.approx(p.state.v * np.cos(s["psi"]))


def test_bad_inputs_name_the_field():
    p = Plant3D(spatial_robot("paper"))
    p.reset()
    with pytest.raises(TwmmInputError, match="tau_arm: expected 3 values"):
        p.step(Torques.per_wheel(0.0, 0.0, np.zeros(2)))
    with pytest.raises(TwmmInputError, match="tau_l: must be finite"):
        p.step(Torques.per_wheel(0.0, float("nan"), np.zeros(3)))
    with pytest.raises(TwmmInputError, match="unknown state name"):
        p.reset({"x": 0.0, "theta_w": 1.0})
    with pytest.raises(TwmmInputError, match="mu: must be > 0"):
        Plant3D(spatial_robot("paper"), mu=0.0)
    with pytest.raises(TwmmInputError, match=r"state\.q: the robot has 3 arm joints"):
        p.reset(State(q=np.zeros(2), dq=np.zeros(2)))


def test_payload_adds_mass_and_keeps_energy():
    r = spatial_robot("z1")
    p = Plant3D(r, payload=1.5)
    assert p.robot is not r and p.robot.total_mass == pytest.approx(r.total_mass + 1.5)
    assert r.payload_mass == 0.0
    p.reset(_spin_start(r))
    e0 = sum(p.energy())
    for _ in range(300):
        p.step(Torques.per_wheel(0.0, 0.0, np.zeros(r.n_arm)))
    assert abs(sum(p.energy()) - e0) < 1e-6 * abs(e0)


def test_the_robot_3d_doc_example_runs():
    """docs/robot-3d.md's example, as written there: a held Panda on its base."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "docs" / "robot-3d.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 2  # the plant's example, then the controller's
    scope: dict = {}
    exec(compile(blocks[0], "docs/robot-3d.md", "exec"), scope)
    assert scope["info"].contact.status == "ok"
    assert scope["info"].contact.N_r + scope["info"].contact.N_l > 0.0
    # the controller's: 2 s of driving and turning left, balanced, the margin logged
    scope = {}
    exec(compile(blocks[1], "docs/robot-3d.md", "exec"), scope)
    assert scope["plant"].state.dpsi > 0.25 and abs(scope["plant"].state.q0) < 0.2
    assert 0.0 < scope["ctrl"].log()["margin"] <= 1.0


def test_payload_events_change_the_model_at_their_times():
    """A load picked up at 0.05 s and released at 0.1 s (the planar plant's PayloadEvent):
    the mass is on the plant's own copy only while it is carried."""
    from twmm_wbc.sim.plant.payloads import PayloadEvent

    r = spatial_robot("paper")
    p = Plant3D(r, payloads=[PayloadEvent(0.5, (0.0, 0.0, 0.02), start=0.05, stop=0.1)])
    p.reset(State(q=TABLE4, dq=np.zeros(3)))
    masses = []
    for _ in range(150):
        p.step(Torques.per_wheel(0.0, 0.0, np.zeros(3)))
        masses.append(p.robot.total_mass)
    assert masses[10] == pytest.approx(r.total_mass)
    assert masses[70] == pytest.approx(r.total_mass + 0.5)
    assert masses[-1] == pytest.approx(r.total_mass)
    assert r.total_mass == spatial_robot("paper").total_mass and r.payload_mass == 0.0


def test_a_step_that_cannot_be_integrated_keeps_the_state():
    from twmm_wbc.errors import PlantError

    p = Plant3D(spatial_robot("paper"), limit_torques=False, max_substeps=5)
    p.reset(State(q=TABLE4, dq=np.array([0.0, 0.0, 1e3])))  # needs 20 sub-steps
    c, nu, t = p.c, p.nu, p.t
    with pytest.raises(PlantError, match=r"dq3 turns at 1e\+03 rad/s.*max_substeps = 5"):
        p.step(Torques.per_wheel(0.0, 0.0, np.zeros(3)))
    assert np.array_equal(p.c, c) and np.array_equal(p.nu, nu) and p.t == t


def test_a_step_to_unphysical_rates_raises_on_that_step():
    """1e6 N m unlimited on the wheels: the step whose result turns faster than the sub-step
    rule can integrate (today's pitch of -1e5 deg, yaw rate 1e12 rad/s) raises on that step,
    names the rate, and keeps the state and time; a normal step then runs."""
    from twmm_wbc.errors import PlantError

    p = Plant3D(spatial_robot("paper"), limit_torques=False)
    p.reset(State(q=TABLE4, dq=np.zeros(3)))
    c, nu = p.c, p.nu
    with pytest.raises(PlantError, match=r"t = 0 s .*: (dpsi|dq0|dq\d) turns at [\d.e+]+ rad/s "
                       r"after this 0\.001 s step, beyond the 1e\+03 rad/s"):  # fmt: skip
        p.step(Torques.per_wheel(1e6, -1e6, np.zeros(3)))
    assert np.array_equal(p.c, c) and np.array_equal(p.nu, nu) and p.t == 0.0
    p.step(Torques.per_wheel(0.0, 0.0, np.zeros(3)))
    assert p.t == pytest.approx(1e-3)


def test_reset_from_world_velocities():
    p = Plant3D(spatial_robot("paper"))
    psi = 0.6
    p.reset({"psi": psi, "dx": 2.0 * np.cos(psi), "dy": 2.0 * np.sin(psi), "q1": 0.1})
    assert p.state.v == pytest.approx(2.0)
    assert p.state_dict()["dy"] == pytest.approx(2.0 * np.sin(psi))
    with pytest.raises(TwmmInputError, match="skid sideways"):
        p.reset({"psi": psi, "dx": 1.0, "dy": 0.0})
    with pytest.raises(TwmmInputError, match="not both"):
        p.reset({"v": 1.0, "dx": 1.0})


def test_reset_refuses_a_posture_outside_the_limits_and_a_non_finite_state():
    """With stops, a posture beyond a joint's limit is refused naming the field and the
    joint; a non-finite state built with State.trusted is refused too; without stops
    the posture is accepted."""
    r = spatial_robot("z1")
    p = Plant3D(r)
    q = 0.5 * (r.lower + r.upper)
    q[1] = np.radians(200.0)
    with pytest.raises(TwmmInputError, match=r"state\.q\[1\] = 3\.49066 rad is outside the "
                       r"joint limits \[0, 2\.96706\] rad of joint 2 \('joint2'\)"):  # fmt: skip
        p.reset(State(q=q, dq=np.zeros(r.n_arm)))
    c = np.zeros(r.nc)
    nu = np.zeros(r.n)
    nu[1] = np.nan
    with pytest.raises(TwmmInputError, match=r"state\.dpsi = nan: must be a finite number"):
        p.reset(State.trusted(c, nu))
    Plant3D(r, joint_stops=False).reset(State(q=q, dq=np.zeros(r.n_arm)))
