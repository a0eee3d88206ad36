"""The payload estimator on a 3D robot (twmm_wbc.control.estimation) in the 3D controller: its
regressor against the model's payload torques, the registry's choice per robot kind, a
nominal run that leaves the model alone, the grasp and release of the issue's acceptance, and
the compiled tick equal to the general path while the estimate moves the model."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from test_compiled_tick import _user_controller

from twmm_wbc.control.config import ControllerConfig
from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.control.estimation import SpatialPayloadRLS, payload_regressor
from twmm_wbc.control.inertial_estimation import SpatialInertialRLS, inertial_regressor, joint_axis
from twmm_wbc.control.interfaces import EstimatorInput
from twmm_wbc.control.registry import ESTIMATORS
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.mount import mount_arm
from twmm_wbc.robot.state import State
from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.plant.payloads import PayloadEvent


def _start(robot, v: float) -> State:
    """At the robot's ready posture, its static equilibrium pitch, driving at v [m/s]."""
    q = robot.ready
    return State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm), v=v)


@pytest.mark.parametrize(("name", "mass", "axis"), [("z1", 0.5, 0), ("panda", 2.0, 2)])
def test_the_regressor_gives_the_payloads_gravity_torques(name, mass, axis):
    """Phi (m, 0) is the arm rows of RNEA with the payload less RNEA without it at rest, and
    the offset axis is the last link's: the Z1's ee frame sits on joint 6, whose link runs
    along x from joint 5; the Panda's flange frame is 0.21 m along z of joint 7."""
    robot = mount_arm(name)
    est = SpatialPayloadRLS()
    est.bind(robot)
    assert np.argmax(np.abs(est.axis)) == axis and math.isclose(np.linalg.norm(est.axis), 1.0)
    loaded = robot.copy()
    loaded.set_payload(mass)
    c = np.zeros(robot.nc)
    c[3], c[6:] = 0.05, robot.ready
    q, zero = robot.chart.q(c), np.zeros(robot.model.nv)
    y = (pin.rnea(loaded.model, loaded.data, q, zero, zero)
         - pin.rnea(robot.model, robot.data, q, zero, zero))[est._idx]  # fmt: skip
    phi = payload_regressor(robot.model, robot.data, q, robot.ee_frame, est.axis, est._idx,
                            robot.gravity, np.zeros((robot.n_arm, 2)))  # fmt: skip
    assert np.abs(y).max() > 0.5
    np.testing.assert_allclose(phi[:, 0] * mass, y, atol=1e-9)


def test_auto_builds_the_3d_estimator_on_the_controllers_own_robot():
    """ "auto" (the default) builds "payload-rls" for the spatial kind on a robot with an ee
    frame, bound to the controller's copy of the robot; None builds none and keeps the
    robot given; a name registered for planar robots only is refused naming the field."""
    robot = mount_arm("z1")
    ctrl = Controller(robot)
    assert type(ctrl.estimator) is SpatialPayloadRLS and ctrl.robot is not robot
    assert ctrl.parts()["estimator"] is ctrl.estimator and ctrl.compiled
    off = Controller(robot, estimator=None)
    assert off.estimator is None and off.robot is robot
    assert ESTIMATORS.robots_of("payload-rls") == ("spatial",)  # one, the paper robot's too
    assert ctrl.estimator.measurement == "window"

    @ESTIMATORS.register("planar-only-test")
    class PlanarOnly(SpatialPayloadRLS):
        pass

    try:
        # one config for every robot: the name is refused when it is built for a 3D robot
        assert ControllerConfig(estimator="planar-only-test").estimator == "planar-only-test"
        with pytest.raises(TwmmInputError, match="estimator: the estimator 'planar-only-test' "
                                                 "does not run on a spatial robot"):  # fmt: skip
            Controller(robot, estimator="planar-only-test")
    finally:
        ESTIMATORS.unregister("planar-only-test")


def test_without_a_payload_the_model_is_not_moved():
    """The Z1 without a payload, driving at 0.3 m/s and turning at 0.2 rad/s: the estimator
    updates (more often than it waits before applying) yet the model keeps no payload, and
    every torque equals the run without an estimator."""
    robot = mount_arm("z1")
    s0 = _start(robot, 0.3)
    ctrls = [Controller(robot, estimator=e) for e in ("auto", None)]
    plant = Plant3D(robot)
    plant.reset(s0)
    for ctrl in ctrls:
        ctrl.reset(s0)
    peak = 0.0
    cmd = Command(v=0.3, w=0.2)
    for _ in range(1500):
        a, b = (ctrl.step(plant.state, cmd) for ctrl in ctrls)
        assert (a.tau_r, a.tau_l) == (b.tau_r, b.tau_l)
        np.testing.assert_array_equal(a.tau_arm, b.tau_arm)
        peak = max(peak, abs(ctrls[0].estimator.estimate))
        plant.step(a)
    est, settings = ctrls[0].estimator, ctrls[0].config.payload_rls
    assert est.updates > settings.apply_after  # (updates that could have been applied)
    assert ctrls[0].robot.payload_mass == 0.0
    assert peak < settings.apply_mass


#: grasp and release times [s], the run's length [s]
T_GRASP, T_RELEASE, T_END = 1.0, 4.0, 7.0


def _settling(t: np.ndarray, signal: np.ndarray, start: float, stop: float, target: float,
              tol: float) -> float:  # fmt: skip
    """The time after ``start`` [s] from which ``signal`` stays within ``tol`` of ``target``
    until ``stop``."""
    window = (t >= start) & (t < stop)
    out = window & (np.abs(signal - target) > tol)
    return float(t[out].max() + (t[1] - t[0]) - start) if out.any() else 0.0


@pytest.mark.slow
@pytest.mark.parametrize(("name", "mass"), [("z1", 0.5), ("panda", 2.0)])
def test_a_grasp_and_a_release_while_driving_are_learnt(name, mass):
    """Issue 21 item 2: driving at 0.3 m/s with the CoG task holding, the arm picks up the
    payload at 1 s and lets it go at 4 s. The mass the model carries is within 5 % of the
    payload in <= 1.5 s after the grasp (measured: Z1 0.32 s, Panda 1.16 s, the 2 kg/s rate
    limit) and within 5 % of it of zero in <= 1.5 s after the release (0.28 s, 1.02 s); the
    true arm CoG (the plant's, payload included) is within 3 mm RMS of the command from 2 s
    after each (measured: 0.09 / 0.05 mm, 0.58 / 0.30 mm; without the estimator the Z1's is
    21 mm while it carries)."""
    robot = mount_arm(name)
    plant = Plant3D(robot.copy(), payloads=[PayloadEvent(mass, start=T_GRASP, stop=T_RELEASE)])
    ctrl = Controller(robot)
    s0 = _start(robot, 0.3)
    plant.reset(s0)
    ctrl.reset(s0)
    cmd = Command(v=0.3)
    n = round(T_END / ctrl.dt)
    t = np.arange(n) * ctrl.dt
    applied, err = np.zeros(n), np.full(n, np.nan)
    for k in range(n):
        tau = ctrl.step(plant.state, cmd)
        plant.step(tau)
        applied[k] = ctrl.robot.payload_mass
        if k % 10 == 0:
            log = ctrl.log()
            want = np.array([log["x_cog_cmd"], log["y_cog_cmd"], log["z_cog_cmd"]])
            held = ~np.isnan(want)
            err[k] = np.linalg.norm((plant.robot.arm_cog(plant.c, plant.nu).pos - want)[held])
    assert not ctrl.fallen and ctrl.status == "ok"
    tol = 0.05 * mass
    assert np.abs(applied[t < T_GRASP]).max() == 0.0
    assert _settling(t, applied, T_GRASP, T_RELEASE, mass, tol) <= 1.5
    assert _settling(t, applied, T_RELEASE, T_END, 0.0, tol) <= 1.5
    for start, stop in ((T_GRASP + 2.0, T_RELEASE), (T_RELEASE + 2.0, T_END)):
        window = (t >= start) & (t < stop) & ~np.isnan(err)
        assert math.sqrt(np.mean(err[window] ** 2)) < 3e-3


def test_the_compiled_tick_equals_the_general_path_while_the_estimate_moves_the_model():
    """The Z1 picks up 0.5 kg at 0.1 s, driving: the compiled tick and the general path
    (a user's subclass of the balancer) give the same torques to the last bit, and their
    estimators the same applied masses, while the estimate changes the model."""
    robot = mount_arm("z1")
    compiled = Controller(robot)
    general = _user_controller("balancer")(robot)
    assert compiled.compiled and not general.compiled
    plant = Plant3D(robot.copy(), payloads=[PayloadEvent(0.5, start=0.1)])
    s0 = _start(robot, 0.3)
    plant.reset(s0)
    compiled.reset(s0)
    general.reset(s0)
    cmd = Command(v=0.3)
    for _ in range(600):
        a = compiled.step(plant.state, cmd)
        b = general.step(plant.state, cmd)
        assert (a.tau_w, a.tau_r, a.tau_l) == (b.tau_w, b.tau_r, b.tau_l)
        np.testing.assert_array_equal(a.tau_arm, b.tau_arm)
        assert compiled.robot.payload_mass == general.robot.payload_mass
        plant.step(a)
    assert compiled.robot.payload_mass > 0.3  # the estimate did move the model
    assert robot.payload_mass == 0.0  # (the robot given is not the controller's)


# ---------------------------------------------------------------- the inertial estimator (3D)
def _z1_postures(robot, k: int = 4, seed: int = 3) -> list[np.ndarray]:
    """``k`` charts of the robot: pitch within +-0.15 rad, the arm within half its limits."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(k):
        c = np.zeros(robot.nc)
        c[3] = rng.uniform(-0.15, 0.15)
        c[6:] = 0.5 * rng.uniform(robot.lower, robot.upper)
        out.append(c)
    return out


def _inertial(name: str):
    """A 3D preset bound to a SpatialInertialRLS (its robot, the estimator)."""
    from twmm_wbc.sim.scenario.robots import load_robot3d

    r = load_robot3d(name)
    est = SpatialInertialRLS()
    est.bind(r)
    return r, est


@pytest.mark.parametrize("name", ["z1", "panda"])
def test_inertial_regressor_is_the_gravity_of_the_written_model(name):
    """Phi theta is the change of the pitch and arm rows of S^T g that writing theta (link
    masses and first moments, payload, body moment) into the 3D model makes."""
    r, est = _inertial(name)
    theta = np.random.default_rng(1).normal(size=est.n_par) * 0.01
    theta[r.n_arm] = 0.4  # a payload
    est._write(theta)
    nominal = est._base
    assert r.arm_mass == pytest.approx(nominal.arm_mass + theta[: r.n_arm + 1].sum())
    for c in _z1_postures(r):
        phi = np.zeros((1 + r.n_arm, est.n_par))
        inertial_regressor(nominal, nominal.q_pin(c), est.axis, None, phi, est._rows, est._moments)
        change = r.generalized_gravity(c)[2:] - nominal.generalized_gravity(c)[2:]
        assert np.max(np.abs(change)) > 0.1
        np.testing.assert_allclose(change, phi @ theta, atol=1e-12)


def test_a_first_moment_along_a_joint_axis_is_unseen_by_that_joint():
    """docs/inertial-estimation.md: a first moment along joint k's own axis changes no gravity
    torque of joint k (so the estimator's link moments are the two across it, and the one
    along it is link k-1's), while joint k's parent sees it once the chain leaves the plane."""
    r, est = _inertial("z1")
    m, k = r.model, 2  # link 3 (joint 3 about its y)
    j = r.arm_ids[k]
    axis = joint_axis(m, j)
    np.testing.assert_allclose(np.abs(axis), [0.0, 1.0, 0.0], atol=1e-12)
    for e, _name in [(v, n) for (i, v), n in zip(est._moments, est._moment_names, strict=True)
                     if i == k]:  # fmt: skip
        assert abs(e @ axis) < 1e-12
    nominal = r.copy()
    inert = m.inertias[j]
    m.inertias[j] = pin.Inertia(inert.mass, inert.lever + 0.05 * axis, inert.inertia)
    seen = 0.0
    for c in _z1_postures(r):
        c[6] = 0.7  # joint 1 turned: joint 2's axis no longer the pitch's
        d = r.generalized_gravity(c)[2:] - nominal.generalized_gravity(c)[2:]
        assert abs(d[1 + k]) < 1e-12  # joint 3's own row: nothing
        seen = max(seen, abs(d[1 + k - 1]), abs(d[1]))
    assert seen > 1e-3  # joint 2's or joint 1's row sees it


def test_inertial_rls_builds_for_the_3d_controller_and_logs_its_variances():
    from twmm_wbc.sim.scenario.robots import load_robot3d

    assert "spatial" in ESTIMATORS.robots_of("inertial-rls")
    r = load_robot3d("z1")
    ctrl = Controller(r, arm_task="cog", estimator="inertial-rls")
    assert type(ctrl.estimator) is SpatialInertialRLS
    ctrl.reset(_start(r, 0.0))
    log = ctrl.estimator.log()
    for name in ("link1_dm", "payload_mass", "body_dsx", "link2_dsx", "link6_dsz"):
        assert log[name] == 0.0 and log[name + "_var"] > 0.0
    assert "link2_dsy" not in log  # along joint 2's axis: link 1's (docs/inertial-estimation.md)


def _static_signals(true, c: np.ndarray, n: int) -> EstimatorInput:
    """The torques that hold ``true`` at rest at chart ``c``: the arm's and the wheels' (whose
    reaction holds the pitch)."""
    g = true.generalized_gravity(c)
    sig = EstimatorInput(np.zeros(n), np.zeros(n), n)
    sig.tau_arm[:] = g[3:]
    sig.tau_w = -g[2]
    return sig


def _z1_true(r):
    """The Z1 as built: link masses x 0.85-1.15, CoMs x 0.85-1.2, a 0.3 kg payload."""
    from twmm_wbc.sim.scenario.robots import with_masses

    factors = (1.1, 0.85, 1.15, 0.9, 1.1, 0.9)
    masses = [r.model.inertias[j].mass * f for j, f in zip(r.arm_ids, factors, strict=True)]
    true = with_masses(r, {"link_masses": masses,
                           "link_com_scales": [1.0, 1.2, 0.85, 1.1, 1.0, 1.15]})  # fmt: skip
    true.set_payload(0.3)
    return true


def test_inertial_rls_learns_a_3d_arm_at_rest_and_the_cog_error_drops():
    """At rest at four postures (joint 1 turned in each), the estimate reproduces the arm's
    gravity torques of a Z1 built otherwise (masses, CoMs, payload), at an unseen posture too,
    and the arm CoG the model holds moves to within a third of its nominal error."""
    r, est = _inertial("z1")
    nominal = r.copy()
    true = _z1_true(r)
    charts = _z1_postures(r, 4, seed=5)
    state = State(q0=charts[0][3], q=charts[0][6:].copy(), dq=np.zeros(6))
    est.reset(None, state)
    nu, period = np.zeros(r.n), est.config.period
    for k in range(160 * period):
        c = charts[(k // (10 * period)) % 4]
        est.update(c, nu, _static_signals(true, c, r.n_arm))
    assert est.rejected == 0 and est.updates > 100
    est._write(est.theta)
    unseen = _z1_postures(r, 1, seed=11)[0]
    for c in [*charts, unseen]:
        np.testing.assert_allclose(r.generalized_gravity(c)[3:], true.generalized_gravity(c)[3:],
                                   atol=5e-3)  # fmt: skip
    z = np.zeros(r.n)
    err = max(abs(r.arm_cog(c, z).pos[0] - true.arm_cog(c, z).pos[0]) for c in charts)
    err0 = max(abs(nominal.arm_cog(c, z).pos[0] - true.arm_cog(c, z).pos[0]) for c in charts)
    assert err < 0.3 * err0


def test_inertial_rls_3d_never_applies_a_nan():
    r, est = _inertial("z1")
    true = _z1_true(r)
    c = _z1_postures(r, 1)[0]
    est.reset(None, State(q0=c[3], q=c[6:].copy(), dq=np.zeros(6)))
    nu, sig = np.zeros(r.n), _static_signals(true, c, r.n_arm)
    for _ in range(1000):
        est.update(c, nu, sig)
    good = est.applied.copy()
    inertias = [r.model.inertias[j].copy() for j in range(r.model.njoints)]
    for bad in ("tau_w", "tau_arm"):
        if bad == "tau_w":
            sig.tau_w = np.nan
        else:
            sig.tau_w, sig.tau_arm[2] = 0.0, np.inf
        for _ in range(200):
            assert not est.update(c, nu, sig)
    assert not any(est.update(c, np.full(r.n, np.nan), sig) for _ in range(200))
    np.testing.assert_array_equal(est.applied, good)
    for j, inert in enumerate(inertias):
        assert r.model.inertias[j] == inert
    assert est.rejected > 0 and np.isfinite(list(est.log().values())).all()


#: samples of examples/sweeps/model-errors-z1.toml (exact pitch sensor) whose robot the payload
#: estimator leaves over 3 mm of CoG x RMS after 3 s (measured: docs/inertial-estimation.md)
Z1_STUDY_SAMPLES = (16, 35)  # 10.7 -> 1.9 mm and 4.2 -> 0.2 mm


@pytest.mark.slow
@pytest.mark.parametrize("sample", Z1_STUDY_SAMPLES)
def test_the_z1_study_runs_that_the_payload_estimator_leaves_over_3_mm(sample):
    """issue 25: points of the shipped Z1 study (masses, CoMs, an unknown payload): with
    ``payload-rls`` the true CoG x RMS after 3 s is over 3 mm, with ``inertial-rls`` under."""
    from twmm_wbc.sim.run.experiments import run_scenario
    from twmm_wbc.sim.scenario.parse import parse_scenario
    from twmm_wbc.sim.sweep.spec import expand, load_spec

    spec = load_spec(Path(__file__).parents[1] / "examples" / "sweeps" / "model-errors-z1.toml")
    points = list(expand(spec))
    half = len(points) // 2  # the estimator axis: payload-rls, then inertial-rls
    rms = {}
    for point in (points[sample], points[half + sample]):
        assert point.params["sensors"] == {}
        res = run_scenario(parse_scenario(point.scenario, "z1-study"))
        assert res.log.status == "balanced"
        rms[point.params["controller.estimator"]] = res.metrics["control"][
            "cog_x_err_rms_after3_mm"
        ]
    assert rms["inertial-rls"] < 3.0 < rms["payload-rls"]
