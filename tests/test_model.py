"""The Pinocchio model: masses, CoG, CoG Jacobian and drift, reduced dynamics, bad input."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from helpers import assert_copy_has_its_own_limits, random_state

from twmm_wbc import RobotParams, State, TwmmInputError, make_urdf
from twmm_wbc.sim.plant.sagittal_model import PlanarRobot

RNG = np.random.default_rng(1234)


def test_structure(robot):
    assert robot.n_arm == 3
    assert robot.arm_joint_names == ["joint1", "joint2", "joint3"]
    assert robot.R == pytest.approx(0.20)
    assert robot.tread == pytest.approx(0.86)
    assert robot.l0 == pytest.approx(0.14)
    assert robot.wheel_effort == pytest.approx(10.0)
    np.testing.assert_allclose(robot.arm_effort, [10, 6, 2])
    np.testing.assert_allclose(np.degrees(robot.upper), [120, 150, 150])
    np.testing.assert_allclose(robot.velocity_limit, 2 * math.pi)


def test_the_pitch_joint_is_pitch_id_and_root_id_says_it_is_deprecated(robot):
    """The planar root_id was the pitch joint (a Robot's root_id is its planar root):
    pitch_id names it, root_id still gives it with a DeprecationWarning."""
    assert robot.model.names[robot.pitch_id] == "pitch"
    assert robot.model.names[robot.base_id] == "base_x"
    with pytest.warns(DeprecationWarning, match=r"PlanarRobot\.root_id is the pitch joint: use "
                      r"PlanarRobot\.pitch_id"):  # fmt: skip
        assert robot.root_id == robot.pitch_id


def test_total_mass_and_com_by_hand(robot, table4):
    assert robot.total_mass == pytest.approx(11.35, abs=1e-12)
    q0 = 0.2
    qr = np.concatenate(([0.3, q0], table4))
    # Hand computation: the body CoM at l0 on the body axis, each link's CoM at mid-length,
    # the wheels on the axle (x = R theta_w).
    x_axle = 0.2 * 0.3
    masses = [2.0, 7.2, 1.06, 0.84, 0.25]
    pts = [np.array([x_axle, 0.0]), np.array([x_axle + 0.14 * math.sin(q0), 0.14 * math.cos(q0)])]
    angle, joint = q0, pts[1].copy()
    for qi, li in zip(table4, (0.20, 0.20, 0.14), strict=True):
        angle += qi
        d = np.array([math.sin(angle), math.cos(angle)])
        pts.append(joint + 0.5 * li * d)
        joint = joint + li * d
    com = sum(m * p for m, p in zip(masses, pts, strict=True)) / sum(masses)
    got = robot.total_com(qr)
    np.testing.assert_allclose([got[0], got[2]], com, atol=1e-12)
    assert abs(got[1]) < 1e-12
    # the arm CoG in the vehicle frame: 15 mm behind joint 1 at q0 = 0
    # (twmm_wbc/robot/data/README.md)
    cog = robot.arm_cog(np.concatenate(([0.0, 0.0], table4)), np.zeros(5))
    assert cog.mass == pytest.approx(2.15)
    assert cog.pos[0] == pytest.approx(-0.0150, abs=5e-5)


def test_reduced_dynamics_properties(robot):
    eps = 1e-6
    for _ in range(10):
        qr, vr = random_state(RNG, robot)
        M = robot.mass_matrix(qr)
        np.testing.assert_allclose(M, M.T, atol=1e-14)
        assert np.all(np.linalg.eigvalsh(M) > 0)
        C = robot.coriolis_matrix(qr, vr)
        Mdot = (robot.mass_matrix(qr + eps * vr) - robot.mass_matrix(qr - eps * vr)) / (2 * eps)
        N = Mdot - 2 * C
        np.testing.assert_allclose(N, -N.T, atol=1e-7)
        h = robot.nonlinear_effects(qr, vr)
        np.testing.assert_allclose(h, C @ vr + robot.generalized_gravity(qr), atol=1e-10)
        # the wheels' rotational inertia is in M: M[0, 0] = (sum of masses) R^2 + 2 I_axle
        assert robot.mass_matrix(qr)[0, 0] == pytest.approx(11.35 * 0.04 + 2 * 0.02)


def test_terms_agree_with_single_quantities(robot):
    qr, vr = random_state(RNG, robot)
    t = robot.terms(qr, vr)
    np.testing.assert_allclose(t.M, robot.mass_matrix(qr), atol=1e-14)
    np.testing.assert_allclose(t.h, robot.nonlinear_effects(qr, vr), atol=1e-12)
    np.testing.assert_allclose(t.cog.J, robot.arm_cog(qr, vr).J, atol=1e-14)
    assert t.vdip.q_d == pytest.approx(robot.vdip(qr, vr).q_d)


def test_physical_state_round_trip(robot, table4):
    st = State.planar(x=0.4, theta_w=2.0, q0=0.1, q=table4, dx=0.2, dq0=-0.3, dq=[1, 2, 3])
    qr, vr = robot.reduced(st)
    back = State.from_reduced(qr, vr, robot.R)
    assert back.planar_dict() == pytest.approx(st.planar_dict())
    assert list(st.planar_dict()) == [
        "x", "theta_w", "q0", "q1", "q2", "q3", "dx", "dq0", "dq1", "dq2", "dq3",
    ]  # fmt: skip
    with pytest.raises(TwmmInputError, match="allowed"):
        State.from_planar_dict({"q4": 1.0}, 3, robot.R)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"q0": float("nan")}, "q0"),
        ({"q": [0.0, 1.0], "dq": [0.0, 0.0, 0.0]}, "dq"),
        ({"dq": [0.0, float("inf"), 0.0]}, "dq"),
        ({"q": [[0.0, 1.0, 2.0]]}, "q"),
    ],
)
def test_bad_state_is_named(kwargs, match):
    with pytest.raises(TwmmInputError, match=match):
        State.planar(**kwargs)


def test_reduced_coordinates_checked(robot):
    with pytest.raises(TwmmInputError, match="qr"):
        robot.check_reduced(np.zeros(4))
    with pytest.raises(TwmmInputError, match="vr"):
        robot.check_reduced(np.zeros(5), [0, 0, np.nan, 0, 0])


def test_other_arm_lengths_are_read_from_the_urdf():
    r = PlanarRobot.from_params(RobotParams.with_arm(7))
    assert r.n_arm == 7
    assert r.arm_mass == pytest.approx(2.15)
    assert r.mass_matrix(np.zeros(9)).shape == (9, 9)
    r2 = PlanarRobot.from_params(RobotParams(l0=0.09))
    assert r2.l0 == pytest.approx(0.09)
    assert r2.body_com_height == pytest.approx(0.09)


def test_terms_in_place_and_cog_only(robot):
    """terms(out=) refills the same buffers; the controller's CoG-only refresh leaves M, h."""
    qr, vr = random_state(RNG, robot)
    out = robot.new_terms()
    same = robot.terms(qr, vr, out=out)
    assert same is out
    fresh = robot.terms(qr, vr)
    np.testing.assert_array_equal(out.M, fresh.M)
    np.testing.assert_array_equal(out.cog.J, fresh.cog.J)
    qr2, vr2 = random_state(RNG, robot)
    robot._terms_into(qr2, vr2, out, dynamics=False)
    np.testing.assert_array_equal(out.M, fresh.M)  # untouched
    np.testing.assert_allclose(out.cog.pos, robot.arm_cog(qr2, vr2).pos, atol=1e-15)
    # the public entry points check shapes before the compiled kernels see the arrays
    with pytest.raises(TwmmInputError, match="qr"):
        robot.terms(qr[:3], vr)
    with pytest.raises(TwmmInputError, match="vr"):
        robot.arm_cog(qr, [0.0, 1.0])


def test_robot_from_params_needs_no_file():
    r = PlanarRobot.from_params(RobotParams())
    assert r.urdf_path is None
    assert r.urdf_text == make_urdf(RobotParams())
    assert r.total_mass == pytest.approx(11.35, abs=1e-12)


def test_payload_adds_its_mass_to_the_arm(robot, table4):
    heavy = robot.with_payload(0.5)
    assert heavy.total_mass == pytest.approx(robot.total_mass + 0.5, abs=1e-12)
    assert heavy.arm_mass == pytest.approx(robot.arm_mass + 0.5, abs=1e-12)
    assert (heavy.wheel_mass, heavy.body_mass) == (robot.wheel_mass, robot.body_mass)
    assert robot.total_mass == pytest.approx(11.35, abs=1e-12)  # the original is unchanged
    qr, vr = np.concatenate(([0.0, 0.0], table4)), np.zeros(robot.n)
    assert heavy.arm_cog(qr, vr).mass == heavy.arm_mass
    # the point mass sits at the arm's tip: the CoG moves from where it was towards the tip
    tip = heavy.model.frames[heavy.ee_frame]
    q = heavy.q_pin(qr)
    pin.framesForwardKinematics(heavy.model, heavy.data, q)
    ee = heavy.data.oMf[heavy.model.getFrameId(tip.name)].translation[[0, 2]]
    before, after = robot.arm_cog(qr, vr).pos, heavy.arm_cog(qr, vr).pos
    expected = (robot.arm_mass * before + 0.5 * ee) / heavy.arm_mass
    np.testing.assert_allclose(after, expected, atol=1e-12)


def test_dynamics_name_the_expected_length(robot):
    """A reduced vector of the wrong length is refused, saying how long it must be."""
    with pytest.raises(TwmmInputError, match=r"qr: expected 5 values, got .*\(3,\)"):
        robot.mass_matrix(np.zeros(3))
    with pytest.raises(TwmmInputError, match=r"vr: expected 5 values"):
        robot.nonlinear_effects(np.zeros(5), np.zeros(4))
    with pytest.raises(TwmmInputError, match=r"qr: expected 5 values"):
        robot.generalized_gravity(np.zeros(6))


def test_arm_cog_position_is_arm_cog_pos_bit_for_bit(robot):
    rng = np.random.default_rng(20)
    loaded = robot.copy()
    loaded.set_payload(0.4)  # (a plant's robot carries its payload)
    for r in (robot, loaded):
        for _ in range(50):
            qr, vr = random_state(rng, r, scale=2.0)
            x, z = r.arm_cog_position(qr)
            pos = r.arm_cog(qr, vr).pos
            assert (x, z) == (float(pos[0]), float(pos[1]))
    assert loaded.arm_cog_position(qr) != robot.arm_cog_position(qr)  # the payload counts


def test_arm_cog_positions_are_arm_cog_position_bit_for_bit(robot):
    """A block of rows (a run's log) gives each row's arm_cog_position, for a block of none,
    one and many rows, and for a second robot's data (its own live view of the CoM)."""
    rng = np.random.default_rng(21)
    loaded = robot.copy()
    loaded.set_payload(0.4)
    for r in (robot, loaded):
        rows = np.array([random_state(rng, r, scale=2.0)[0] for _ in range(40)])
        for block in (rows[:0], rows[:1], rows):
            xs, zs = r.arm_cog_positions(block)
            assert list(zip(xs, zs, strict=True)) == [r.arm_cog_position(q) for q in block]


def test_a_copys_joint_limits_are_its_own(robot):
    assert_copy_has_its_own_limits(robot)
