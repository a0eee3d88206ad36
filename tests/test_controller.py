"""The whole-body controller's interface: configuration, commands, fall detection, log."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc import State, TwmmError, TwmmInputError, load_robot
from twmm_wbc.control.controller import Command, Controller, ControllerConfig
from twmm_wbc.control.velocity import VelocityGains


@pytest.fixture
def ctrl(robot, table4):
    c = Controller(load_robot(), sagittal=True)
    c.reset(State.planar(q=table4, dq=np.zeros(3)))
    return c


def test_step_returns_finite_torques_within_limits(ctrl, table4):
    tau = ctrl.step(State.planar(q0=0.02, q=table4, dq=np.zeros(3)), Command())
    assert np.isfinite(tau.tau_w) and np.all(np.isfinite(tau.tau_arm))
    assert abs(tau.tau_w) <= 10.0
    assert tau.tau_w == pytest.approx(tau.tau_r + tau.tau_l)
    log = ctrl.log()
    for key in ("z1", "sigma", "V2", "ddqw_ref", "gamma", "beta", "eta", "x_cog", "q0_cmd"):
        assert key in log
    assert log["z1"] == pytest.approx(0.02)


def test_leaning_forward_drives_the_wheels_forward(ctrl, table4):
    ctrl.step(State.planar(q0=0.05, q=table4, dq=np.zeros(3)))
    assert ctrl.log()["ddqw_ref"] > 0.0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"dt": 0.0}, "dt"),
        ({"arm_kp": -1.0}, "arm_kp"),
        ({"cutoff_joint": float("nan")}, "cutoff_joint"),
        ({"fall_limit": 0.0}, "fall_limit"),
        ({"arm_task": "dance"}, "arm_task"),
        ({"balancer": "mpc"}, "balancer"),
        ({"coupling": "exact"}, "coupling"),
        ({"wheel_nominal": "guess"}, "wheel_nominal"),
    ],
)
def test_bad_config_is_named(kwargs, match):
    with pytest.raises(TwmmInputError, match=match):
        ControllerConfig(**kwargs)


def test_unknown_option_lists_allowed(robot):
    with pytest.raises(TwmmInputError, match="allowed"):
        Controller(load_robot(), sagittal=True, gain=3.0)


def test_bad_velocity_gain_named():
    with pytest.raises(TwmmInputError, match="kv"):
        VelocityGains(kv=0.0)


def test_bad_command_is_named(ctrl, table4):
    st = State.planar(q=table4, dq=np.zeros(3))
    with pytest.raises(TwmmInputError, match=r"command\.q0"):
        ctrl.step(st, Command(q0=float("nan")))
    with pytest.raises(TwmmInputError, match=r"command\.v"):
        ctrl.step(st, Command(v=float("inf")))
    with pytest.raises(TwmmInputError, match=r"command\.q_arm"):
        ctrl.step(st, Command(q_arm=np.zeros(2)))


def test_fall_detection_zero_torque_and_latched(ctrl, table4):
    # a fall is continuous: from 29.5 deg to 31 deg (a jump from 0 would be a bad sample)
    ctrl.reset(State.planar(q0=math.radians(29.5), q=table4, dq=np.zeros(3)))
    tau = ctrl.step(State.planar(q0=math.radians(31.0), q=table4, dq=np.zeros(3)))
    assert ctrl.fallen
    assert tau.tau_w == 0.0 and np.all(tau.tau_arm == 0.0)
    tau = ctrl.step(State.planar(q0=0.0, q=table4, dq=np.zeros(3)))
    assert ctrl.fallen and tau.tau_w == 0.0  # stays fallen until reset


def test_model_coupling_option(robot, table4):
    c = Controller(load_robot(), sagittal=True, coupling="model")
    c.reset(State.planar(q=table4, dq=np.zeros(3)))
    c.step(State.planar(q0=0.01, q=table4, dq=np.zeros(3)))
    assert c.log()["beta"] == pytest.approx(c.beta_true, rel=1e-3)


@pytest.mark.parametrize("arm_task", ["hold", "cog"])
def test_the_tick_is_its_parts_composed(robot, table4, arm_task):
    """step() equals the parts called by hand in the documented order (arm task, pitch
    reference, pitch model, balancer, wheel DOB, joint DOB): the controller adds nothing."""
    from twmm_wbc.sim import Plant

    # the parts of the paper's tick; the payload estimator (on by default) is off here:
    # test_estimation.py covers it
    ctrl = Controller(load_robot(), sagittal=True, arm_task=arm_task, estimator=None)
    parts = Controller(
        load_robot(), sagittal=True, arm_task=arm_task, estimator=None
    )  # stepped by hand
    plant = Plant(robot)
    st = State.planar(q0=0.03, q=table4, dq=np.zeros(3))
    plant.reset(st)
    ctrl.reset(st)
    parts.reset(st)
    pm, ref = np.zeros(3), np.zeros(3)
    for k in range(400):
        meas = plant.state
        cmd = Command(q0=0.01 * math.sin(0.01 * k))
        a = ctrl.step(meas, cmd)
        qr, vr = robot.reduced(meas)
        terms = robot.terms(qr, vr)
        if arm_task == "hold":  # a task on the sagittal view: the planar terms
            ddq_arm = parts.arm_task.accelerations(terms, qr, vr, cmd)[1:].copy()
        else:  # the CoG task (x, z rows of the 3D arm CoG) on the 3D model's terms
            c3, nu3 = meas.chart(), meas.rates()
            parts.arm_task.set_command(cmd)
            cog3 = parts.robot.arm_cog(c3, nu3)
            ddq_arm = parts.arm_task.step(cog3, c3[3:], nu3[2:])[1:].copy()
        ref[:] = (cmd.q0, 0.0, 0.0)
        parts.pitch_model.compute(terms, meas.q0, ddq_arm, pm)
        ddqw = parts.balancer.wheel_acceleration(meas.q0, meas.dq0, ref, pm)
        dth = meas.dx / robot.R
        tau_r, tau_l = parts.wheel_dob.clipped_torques(robot.R * ddqw, 0.0, dth, dth,
                                                       0.5 * robot.wheel_effort)  # fmt: skip
        tau_arm = parts.joint_dob.torques(meas.dq, ddq_arm, np.zeros(3), np.empty(3))
        assert a.tau_w == pytest.approx(tau_r + tau_l, abs=1e-12)
        np.testing.assert_allclose(a.tau_arm, tau_arm, atol=1e-12)
        plant.step(a)
    assert abs(ctrl.log()["sigma"]) > 0 and abs(plant.state.q0 - 0.03) > 1e-3  # it did work


def test_step_before_reset_is_refused(robot, table4):
    c = Controller(load_robot(), sagittal=True)
    with pytest.raises(TwmmError, match=r"reset\(measurement\) first"):
        c.step(State.planar(q=table4, dq=np.zeros(3)), Command())


def test_parts_are_built_at_construction(robot):
    """Collaborators exist before reset; a bad QP backend fails at construction."""
    c = Controller(load_robot(), sagittal=True, arm_task="cog-qp", qp_backend="daqp")
    assert c.arm_task.name == "cog-qp" and c.balancer.name == "backstepping"
    assert c.pitch_model.name == "vdip" and c.joint_dob is not None
    with pytest.raises(TwmmInputError, match=r"gurobi.*installed"):
        Controller(load_robot(), sagittal=True, arm_task="cog-qp", qp_backend="gurobi")


@pytest.mark.parametrize(
    "field, value", [("balancer", "mpc"), ("arm_task", "juggle"), ("coupling", "guess")]
)
def test_unknown_part_names_the_field_and_the_registered(robot, field, value):
    from twmm_wbc.control.registry import ARM_TASKS, BALANCERS, PITCH_MODELS

    registry = {"balancer": BALANCERS, "arm_task": ARM_TASKS, "coupling": PITCH_MODELS}[field]
    with pytest.raises(TwmmInputError) as err:
        Controller(load_robot(), sagittal=True, **{field: value})
    msg = str(err.value)
    assert msg.startswith(f"{field}: {value!r}") and all(n in msg for n in registry.names())


@pytest.mark.parametrize(
    "arm_task, cmd, field",
    [
        ("hold", Command(v=0.1, q0=0.0), "command.q0"),
        ("hold", Command(v=0.1, ddq0=1.0), "command.ddq0"),
        ("hold", Command(x_cog=0.01), "command.x_cog"),
        ("hold", Command(dz_cog=0.0), "command.dz_cog"),
        ("cog", Command(q_arm=np.zeros(3)), "command.q_arm"),
        ("hold", Command(w=0.3), "command.w"),
        ("cog", Command(w=-0.1), "command.w"),
        # the paper's arm cannot move its CoG sideways: the CoG task has the x, z rows
        ("cog", Command(y_cog=0.01), "command.y_cog"),
        ("cog", Command(ddy_cog=0.0), "command.ddy_cog"),
    ],
)
def test_command_fields_the_mode_ignores_are_refused(robot, table4, arm_task, cmd, field):
    c = Controller(load_robot(), sagittal=True, arm_task=arm_task)
    c.reset(State.planar(q=table4, dq=np.zeros(3)))
    with pytest.raises(TwmmInputError, match=field.replace(".", r"\.")):
        c.step(State.planar(q=table4, dq=np.zeros(3)), cmd)
    c.step(State.planar(q=table4, dq=np.zeros(3)), Command(w=0.0))  # w = 0 is accepted


def test_parts_can_be_passed_as_objects(robot, table4):
    from twmm_wbc.control.baselines import PDBalancer, PDGains

    pd = PDBalancer(PDGains(kp=150.0, kd=15.0))
    c = Controller(load_robot(), sagittal=True, balancer=pd)
    assert c.balancer is pd and c.config.part_names()["balancer"] == "pd"
    c.reset(State.planar(q=table4, dq=np.zeros(3)))
    c.step(State.planar(q0=0.01, q=table4, dq=np.zeros(3)))
    assert c.log()["z1"] == pytest.approx(0.01) and c.log()["V2"] == 0.0


def test_a_measurement_of_the_wrong_size_is_named(ctrl, table4):
    with pytest.raises(TwmmInputError, match=r"measurement\.q: the robot has 3 arm joints, got 2"):
        ctrl.step(State.planar(q=np.zeros(2), dq=np.zeros(2)))
    bad = State.planar(q=table4, dq=np.zeros(3))
    bad.dq = np.zeros(5)  # a state assembled by hand, past the constructor's check
    with pytest.raises(TwmmInputError, match=r"measurement\.dq: expected 3 values, got 5"):
        ctrl.step(bad)


def test_the_inertial_estimator_is_the_one_estimator_on_the_controllers_model(robot, table4):
    """The estimator "inertial-rls" on the planar robot is the one estimator, bound to the
    controller's 3D model, with the paper robot's settings (the last tick's torques, no
    pitch-acceleration weighting, one first moment along each link but the last); on a 3D
    robot the same name
    builds it with the 3D robot's."""
    c = Controller(load_robot(), sagittal=True, estimator="inertial-rls")
    assert type(c.estimator).__name__ == "SpatialInertialRLS" and c.estimator._robot is c.robot
    est = c.estimator
    assert (est.measurement, est._weigh_pitch_accel, est.first_moments) == (
        "tick", False, "along-links")  # fmt: skip
    meas = State.planar(q=table4, dq=np.zeros(3))
    c.reset(meas)
    c.step(meas)
    assert c.log()["inertial_converged"] == 0.0 and c.log()["payload_mass"] == 0.0
    c3 = Controller(c.robot, estimator="inertial-rls")
    assert type(c3.estimator).__name__ == "SpatialInertialRLS" and c3.planar_robot is None
    est3 = c3.estimator
    assert (est3.measurement, est3._weigh_pitch_accel, est3.first_moments) == (
        "window", True, "across-axes")  # fmt: skip


def test_the_planar_robot_is_driven_on_its_3d_model(robot, table4):
    """Given the planar robot, the controller drives its 3D model (the same URDF, its payload
    carried over) and reads the planar State, the 3D state driving straight, as it is."""
    loaded = robot.with_payload(0.4)  # (in the model's inertias)
    loaded.set_payload(0.1, (0.0, 0.0, 0.02))  # (as a payload, removable)
    with pytest.warns(DeprecationWarning, match=r"Controller\(robot, sagittal=True\)"):
        c = Controller(loaded, estimator=None)  # (the deprecated shorthand)
    assert c.sagittal and c.planar_robot is loaded
    assert c.robot.n_arm == 3 and c.robot.arm_mass == pytest.approx(loaded.arm_mass, abs=1e-12)
    assert loaded.arm_mass == pytest.approx(robot.arm_mass + 0.5, abs=1e-12)
    qr = np.array([0.0, 0.01, *table4])
    c3 = np.array([0.0, 0.0, 0.0, 0.01, 0.0, 0.0, *table4])
    cog, cog3 = loaded.arm_cog(qr, np.zeros(5)), c.robot.arm_cog(c3, np.zeros(6))
    np.testing.assert_allclose(cog3.pos[[0, 2]], cog.pos, rtol=0.0, atol=1e-12)
    c.robot.set_payload(0.0)  # the set_payload one comes off, the with_payload one stays
    assert c.robot.arm_mass == pytest.approx(robot.arm_mass + 0.4, abs=1e-12)
    meas = State.planar(x=0.2, theta_w=0.2 / robot.R, q0=0.01, q=table4, dx=0.3, dq0=0.1,
                         dq=np.array([0.1, 0.2, 0.3]))  # fmt: skip
    assert (meas.x, meas.y, meas.psi, meas.theta_r, meas.theta_l, meas.v, meas.dpsi) == (
        0.2, 0.0, 0.0, 0.2 / robot.R, 0.2 / robot.R, 0.3, 0.0)  # fmt: skip
    c.reset(meas)
    tau = c.step(meas, Command(q0=0.0))
    assert tau.tau_r == tau.tau_l and tau.tau_w == tau.tau_r + tau.tau_l != 0.0
