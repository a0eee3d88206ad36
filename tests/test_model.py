"""The Pinocchio model: masses, CoG, CoG Jacobian and drift, reduced dynamics, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc import (
    PhysicalState,
    RobotDescriptionError,
    RobotParams,
    TwmmInputError,
    load_robot,
    make_urdf,
    robot_from_params,
)

RNG = np.random.default_rng(1234)


def random_state(robot, scale=1.0):
    qr = RNG.uniform(-1.0, 1.0, robot.n) * scale
    vr = RNG.normal(size=robot.n) * scale
    return qr, vr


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
    # the arm CoG in the vehicle frame: 15 mm behind joint 1 at q0 = 0 (DESIGN.md section 3)
    cog = robot.arm_cog(np.concatenate(([0.0, 0.0], table4)), np.zeros(5))
    assert cog.mass == pytest.approx(2.15)
    assert cog.pos[0] == pytest.approx(-0.0150, abs=5e-5)


def test_cog_jacobian_matches_finite_differences(robot):
    eps = 1e-6
    for _ in range(20):
        qr, vr = random_state(robot)
        cog = robot.arm_cog(qr, vr)
        J_fd = np.zeros((2, robot.n - 1))
        for k in range(1, robot.n):
            dq = np.zeros(robot.n)
            dq[k] = eps
            J_fd[:, k - 1] = (robot.arm_cog(qr + dq, vr).pos - robot.arm_cog(qr - dq, vr).pos) / (
                2 * eps
            )
        np.testing.assert_allclose(cog.J, J_fd, atol=1e-6)
        # the wheel angle does not move the CoG in the vehicle frame
        dq = np.zeros(robot.n)
        dq[0] = 0.1
        np.testing.assert_allclose(robot.arm_cog(qr + dq, vr).pos, cog.pos, atol=1e-14)
        np.testing.assert_allclose(cog.vel, cog.J @ vr[1:], atol=1e-12)


def test_cog_drift_matches_finite_differences_of_jacobian(robot):
    eps = 1e-6
    for _ in range(20):
        qr, vr = random_state(robot)
        cog = robot.arm_cog(qr, vr)
        Jp = robot.arm_cog(qr + eps * vr, vr).J
        Jm = robot.arm_cog(qr - eps * vr, vr).J
        Jdot = (Jp - Jm) / (2 * eps)
        np.testing.assert_allclose(cog.dJdq, Jdot @ vr[1:], atol=1e-6)


def test_reduced_dynamics_properties(robot):
    eps = 1e-6
    for _ in range(10):
        qr, vr = random_state(robot)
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
    qr, vr = random_state(robot)
    t = robot.terms(qr, vr)
    np.testing.assert_allclose(t.M, robot.mass_matrix(qr), atol=1e-14)
    np.testing.assert_allclose(t.h, robot.nonlinear_effects(qr, vr), atol=1e-12)
    np.testing.assert_allclose(t.cog.J, robot.arm_cog(qr, vr).J, atol=1e-14)
    assert t.vdip.q_d == pytest.approx(robot.vdip(qr, vr).q_d)


def test_physical_state_round_trip(robot, table4):
    st = PhysicalState(x=0.4, theta_w=2.0, q0=0.1, q=table4, dx=0.2, dq0=-0.3, dq=[1, 2, 3])
    qr, vr = robot.reduced(st)
    back = PhysicalState.from_reduced(qr, vr, robot.R)
    assert back.as_dict() == pytest.approx(st.as_dict())
    assert list(st.as_dict()) == [
        "x", "theta_w", "q0", "q1", "q2", "q3", "dx", "dq0", "dq1", "dq2", "dq3",
    ]  # fmt: skip
    with pytest.raises(TwmmInputError, match="allowed"):
        PhysicalState.from_dict({"q4": 1.0}, 3, robot.R)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"q0": float("nan")}, "q0"),
        ({"q": [0.0, 1.0]}, "dq"),
        ({"dq": [0.0, float("inf"), 0.0]}, "dq"),
        ({"q": [[0.0, 1.0, 2.0]]}, "q"),
    ],
)
def test_bad_state_is_named(kwargs, match):
    with pytest.raises(TwmmInputError, match=match):
        PhysicalState(**kwargs)


def test_reduced_coordinates_checked(robot):
    with pytest.raises(TwmmInputError, match="qr"):
        robot.check_reduced(np.zeros(4))
    with pytest.raises(TwmmInputError, match="vr"):
        robot.check_reduced(np.zeros(5), [0, 0, np.nan, 0, 0])


def test_missing_urdf(tmp_path):
    with pytest.raises(RobotDescriptionError, match="no such file"):
        load_robot(tmp_path / "nope.urdf")


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda s: s.replace("<robot", "<robt", 1), "XML|<robot>"),
        (lambda s: s[: len(s) // 2], "XML"),
        (lambda s: s.replace('link name="body"', 'link name="torso"').replace(
            'link="body"', 'link="torso"'), "body"),
        (lambda s: s.replace("right_wheel_joint", "rear_wheel_joint"), "right_wheel_joint"),
        (lambda s: s.replace('<axis xyz="0 1 0"/>\n    <limit lower', '<axis xyz="1 0 0"/>\n'
                             '    <limit lower', 1), "about \\+y"),
        (lambda s: s.replace('<parent link="link1"/>', '<parent link="body"/>'), "one arm joint"),
        (lambda s: s.replace('<cylinder radius="0.2"', '<box size="0.1 0.1 0.1"', 4)
         .replace('length="0.04"/>', "/>"), "cylinder"),
    ],
)  # fmt: skip
def test_malformed_urdf_is_named(tmp_path, mutate, match):
    path = tmp_path / "bad.urdf"
    path.write_text(mutate(make_urdf()))
    with pytest.raises(RobotDescriptionError, match=match):
        load_robot(path)


def test_other_arm_lengths_are_read_from_the_urdf():
    r = robot_from_params(RobotParams.with_arm(7))
    assert r.n_arm == 7
    assert r.arm_mass == pytest.approx(2.15)
    assert r.mass_matrix(np.zeros(9)).shape == (9, 9)
    r2 = robot_from_params(RobotParams(l0=0.09))
    assert r2.l0 == pytest.approx(0.09)
    assert r2.body_com_height == pytest.approx(0.09)


@pytest.mark.parametrize(
    "mutate",
    [
        lambda s: s.replace('<child link="left_wheel"/>', "", 1),
        lambda s: s.replace('<cylinder radius="0.2"', '<cylinder radius="abc"'),
        lambda s: s.replace('<origin xyz="0 0.43 0"', '<origin xyz="0 left 0"', 1),
    ],
)
def test_malformed_elements_raise_description_error(tmp_path, mutate):
    path = tmp_path / "bad.urdf"
    text = mutate(make_urdf())
    assert text != make_urdf()
    path.write_text(text)
    with pytest.raises(RobotDescriptionError, match="urdf"):
        load_robot(path)


def test_cog_hessian_matches_finite_differences_of_jacobian(robot):
    eps = 1e-6
    for _ in range(20):
        qr, vr = random_state(robot)
        H = robot.arm_cog(qr, vr).H
        assert H.shape == (4, 4, 2)
        for k in range(1, robot.n):
            dq = np.zeros(robot.n)
            dq[k] = eps
            dJ = (robot.arm_cog(qr + dq, vr).J - robot.arm_cog(qr - dq, vr).J) / (2 * eps)
            np.testing.assert_allclose(H[:, k - 1, :], dJ.T, atol=1e-6)
        np.testing.assert_allclose(H, H.transpose(1, 0, 2), atol=1e-14)


def test_seven_dof_hessian(tmp_path):
    r = robot_from_params(RobotParams.with_arm(7))
    qr = RNG.uniform(-1, 1, r.n)
    eps = 1e-6
    H = r.arm_cog(qr, np.zeros(r.n)).H
    dq = np.zeros(r.n)
    dq[5] = eps
    dJ = (r.arm_cog(qr + dq, np.zeros(r.n)).J - r.arm_cog(qr - dq, np.zeros(r.n)).J) / (2 * eps)
    np.testing.assert_allclose(H[:, 4, :], dJ.T, atol=1e-6)


def test_cog_drift_equals_pinocchio_subtree_acceleration(robot):
    """The drift from the planar Hessian equals Pinocchio's subtree CoM acceleration at
    zero joint acceleration (a second, independent route: no finite differences)."""
    import pinocchio as pin

    m = robot.model
    d = m.createData()
    j1 = robot.arm_ids[0]
    for _ in range(20):
        qr, vr = random_state(robot, 2.0)
        q, v = robot.q_pin(qr), robot.S @ vr
        pin.centerOfMass(m, d, q, v, np.zeros(m.nv), True)
        acc = d.oMi[j1].rotation @ d.acom[j1]  # subtree quantities are in the joint frame
        np.testing.assert_allclose(robot.arm_cog(qr, vr).dJdq, acc[[0, 2]], atol=1e-10)


def test_terms_in_place_and_cog_only(robot):
    """terms(out=) refills the same buffers; the controller's CoG-only refresh leaves M, h."""
    qr, vr = random_state(robot)
    out = robot.new_terms()
    same = robot.terms(qr, vr, out=out)
    assert same is out
    fresh = robot.terms(qr, vr)
    np.testing.assert_array_equal(out.M, fresh.M)
    np.testing.assert_array_equal(out.cog.J, fresh.cog.J)
    qr2, vr2 = random_state(robot)
    robot._terms_into(qr2, vr2, out, dynamics=False)
    np.testing.assert_array_equal(out.M, fresh.M)  # untouched
    np.testing.assert_allclose(out.cog.pos, robot.arm_cog(qr2, vr2).pos, atol=1e-15)
    # the public entry points check shapes before the compiled kernels see the arrays
    with pytest.raises(TwmmInputError, match="qr"):
        robot.terms(qr[:3], vr)
    with pytest.raises(TwmmInputError, match="vr"):
        robot.arm_cog(qr, [0.0, 1.0])
