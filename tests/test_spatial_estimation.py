"""The payload estimator on a 3D robot (twmm_wbc.spatial_estimation) in the 3D controller: its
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

from twmm_wbc.config import ControllerConfig
from twmm_wbc.controller import Command, Controller
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.estimation import PayloadRLS, payload_regressor
from twmm_wbc.mount import mount_arm
from twmm_wbc.registry import ESTIMATORS
from twmm_wbc.sim.payloads import PayloadEvent
from twmm_wbc.sim.plant3d import Plant3D
from twmm_wbc.spatial_estimation import SpatialPayloadRLS
from twmm_wbc.state import State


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
    assert ESTIMATORS.robots_of("payload-rls") == ("planar", "spatial")

    @ESTIMATORS.register("planar-only-test")
    class PlanarOnly(PayloadRLS):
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
