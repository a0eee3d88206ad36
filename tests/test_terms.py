"""The controller's one terms object of a tick (``Terms``) is Robot's arm CoG and reduced
dynamics, and its sagittal view (``Terms.sagittal``) is what the parts on the sagittal view
get, its arrays the Terms' own."""

from __future__ import annotations

import numpy as np
import pytest
from control3d_helpers import robot_and_posture
from spatial_helpers import random_state, spatial_robot

from twmm_wbc import Command, Controller, State
from twmm_wbc.compiled.tick import Slot, slot_name
from twmm_wbc.robot.presets import preset_names
from twmm_wbc.robot.terms import SagittalTerms, Terms, joint_columns_filled
from twmm_wbc.sim.plant.exact import Plant3D


@pytest.mark.parametrize("name", ["paper", *preset_names()])
def test_terms_equal_the_robots_queries(name):
    robot = spatial_robot(name)
    terms = Terms(robot)
    rng = np.random.default_rng(7)
    for _ in range(5):
        c, nu = random_state(robot, rng)
        terms.update(c, nu, True, ee=True)
        want = robot.arm_cog(c, nu)
        for key in ("pos", "vel", "J", "dJdq"):
            np.testing.assert_allclose(getattr(terms.cog, key), getattr(want, key), atol=1e-12)
        ee = robot.ee(c, nu)
        np.testing.assert_allclose(terms.ee_pos, ee.pose.translation, atol=1e-12)
        np.testing.assert_allclose(terms.ee_rot, ee.pose.rotation, atol=1e-12)
        np.testing.assert_allclose(terms.ee_J, ee.J, atol=1e-12)
        np.testing.assert_allclose(terms.ee_dJdq, ee.dJdq, atol=1e-12)
        M, h = robot.dynamics(c, nu)
        np.testing.assert_allclose(terms.M, M, atol=1e-12)
        np.testing.assert_allclose(terms.h, h, atol=1e-12)


@pytest.mark.parametrize("name", ["paper", *preset_names()])
def test_the_end_effector_jacobian_read_from_the_coms_pass_is_pinocchios(name):
    """The tick reads the end effector's Jacobian from the joint Jacobians that
    jacobianSubtreeCenterOfMass leaves (getFrameJacobian), not computed again: on every
    shipped robot it equals computeFrameJacobian's on fresh data, and so does the placement
    it reads (the acceleration: test_terms_equal_the_robots_queries); a frame outside the
    arm's subtree and support (a wheel's) is computed, and equal too."""
    import pinocchio as pin

    robot = spatial_robot(name)
    m = robot.model
    assert joint_columns_filled(m, robot.ee_frame, robot.arm_ids[0])
    wheel = next(f for f in range(m.nframes) if "wheel" in m.frames[f].name.lower()
                 and m.frames[f].parentJoint > 0)  # fmt: skip
    assert not joint_columns_filled(m, wheel, robot.arm_ids[0])
    on_wheel = robot.copy()
    on_wheel.ee_frame = wheel
    rng = np.random.default_rng(3)
    lwa = pin.LOCAL_WORLD_ALIGNED
    for r in (robot, on_wheel):
        terms = Terms(r)
        for _ in range(5):
            c, nu = random_state(r, rng)
            terms.pinocchio_terms(c, nu, False, ee=True)
            oR, op, Jw, _ = (np.array(a) for a in terms.ee_pinocchio())
            d = m.createData()
            want = pin.computeFrameJacobian(m, d, r.chart.q(c, np.zeros(m.nq)), r.ee_frame, lwa)
            np.testing.assert_allclose(Jw, want, rtol=0, atol=1e-12)
            np.testing.assert_array_equal(oR, d.oMf[r.ee_frame].rotation)
            np.testing.assert_array_equal(op, d.oMf[r.ee_frame].translation)


@pytest.mark.parametrize("name", ["paper", "z1", "panda"])
def test_the_planar_chain_terms_equal_the_robots_queries(name):
    """The terms backend chosen once at build: the paper robot's arm (the pitch and three
    joints about y, in series) is a planar chain, whose CoG terms come from the Jacobian alone
    (no centerOfMass), equal to Robot.arm_cog to rounding at random states (turned,
    moving); the Z1 and the Panda are not (their terms are centerOfMass's)."""
    robot = spatial_robot(name)
    terms = Terms(robot)
    assert terms.planar_chain is (name == "paper")
    rng = np.random.default_rng(11)
    for _ in range(5):
        c, nu = random_state(robot, rng)
        terms.update(c, nu, False)
        want = robot.arm_cog(c, nu)
        assert np.abs(want.dJdq).max() > 1e-3  # (the drift is not trivially zero)
        for key in ("pos", "vel", "J", "dJdq"):
            np.testing.assert_allclose(getattr(terms.cog, key), getattr(want, key), atol=1e-12)


#: the Terms' kept arrays of its sagittal view -> where the view holds them
_SAGITTAL_ARRAYS = {
    "sag_pos": ("cog", "pos"),
    "sag_vel": ("cog", "vel"),
    "sag_J": ("cog", "J"),
    "sag_dJdq": ("cog", "dJdq"),
    "sag_qr": (None, "qr"),
    "sag_vr": (None, "vr"),
}


def _sagittal_array(sag: SagittalTerms, where: tuple[str | None, str]) -> np.ndarray:
    owner, attr = where
    return getattr(sag if owner is None else getattr(sag, owner), attr)


def _recorded(ctrl: Controller) -> list:
    """The terms each call of the controller's pitch model, balancer reset and arm task
    reset gets, recorded (the parts' own methods still run)."""
    got: list = []
    pitch_model, balancer = ctrl.pitch_model, ctrl.balancer
    compute, reset = pitch_model.compute, balancer.reset

    def record_compute(terms, *args):
        got.append(terms)
        compute(terms, *args)

    def record_reset(terms, *args):
        got.append(terms)
        reset(terms, *args)

    pitch_model.compute = record_compute
    balancer.reset = record_reset
    return got


@pytest.mark.parametrize(
    ("name", "options", "compiled"),
    [
        ("paper", {}, True),
        ("z1", {"arm_task": "hold"}, True),
        ("z1", {"balancer": "pd"}, False),
        ("paper", {"coupling": "model", "arm_task": "hold"}, False),
    ],
)
def test_the_sagittal_view_is_the_terms_own(name, options, compiled):
    """``ctrl.parts()["terms"].sagittal`` is the object the pitch model and the balancer get
    (identity, at reset and every tick of the general path), its arrays are the Terms' kept
    ``sag_*`` arrays (in a compiled controller, views of its buffer at their slots), and
    after a tick its CoG is the x, z rows of the Terms' 3D CoG with the arm's mass and its
    reduced state the measurement's."""
    robot, q = robot_and_posture(name)
    ctrl = Controller(robot, **options)
    assert ctrl.compiled is compiled
    terms = ctrl.parts()["terms"]
    assert type(terms) is Terms
    sag = terms.sagittal
    assert isinstance(sag, SagittalTerms)
    for key, where in _SAGITTAL_ARRAYS.items():
        a = _sagittal_array(sag, where)
        assert a is terms.kept_array(key)
        if compiled:
            buf = ctrl._buf
            s = Slot[slot_name("terms", key)]
            assert np.shares_memory(a, buf.f[buf.lay[2 * s] : buf.lay[2 * s + 1]])
    got = _recorded(ctrl)
    meas = State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm), v=0.1)
    plant = Plant3D(robot)
    plant.reset(meas)
    ctrl.reset(meas)
    for _ in range(5):
        meas = plant.state
        plant.step(ctrl.step(meas, Command(v=0.1)))
    assert len(got) == (2 if compiled else 7)  # the balancer's reset, the pitch model's calls
    assert all(t is sag for t in got)
    np.testing.assert_array_equal(sag.cog.pos, terms.cog.pos[[0, 2]])
    np.testing.assert_array_equal(sag.cog.J, terms.cog.J[[0, 2]])
    assert sag.cog.mass == terms.cog.mass == robot.arm_mass
    c, nu = meas.chart(), meas.rates()  # qr: the mean wheel angle, q0, arm; vr: their rates
    np.testing.assert_array_equal(sag.qr, [0.5 * (c[4] + c[5]), *c[3:4], *c[6:]])
    np.testing.assert_array_equal(sag.vr, [nu[0] / robot.R, *nu[2:]])
    assert np.abs(sag.vr).max() > 0.0  # (moving)
