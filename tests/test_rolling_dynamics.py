"""The rolling model: equal to the constrained reference, its hot path, its limits."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import State
from twmm_wbc.control.command import Torques
from twmm_wbc.sim import ExternalForce, Plant
from twmm_wbc.sim.plant.rolling_dynamics import RollingDynamics, rolling_model
from twmm_wbc.sim.plant.sagittal_model import sagittal_model

RNG = np.random.default_rng(99)


def table4_state(table4, q0=0.0):
    return State.planar(q0=q0, q=table4, dq=np.zeros(3))


def _random_rolling_state(robot):
    st = State.planar(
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
            tau = Torques.sagittal(tau_w, tau_arm)
            np.testing.assert_allclose(pr.acceleration(tau), pc.acceleration(tau), atol=1e-9)
    # each force alone, so one wrong mapping cannot hide behind another
    for f in forces:
        pr, pc = Plant(robot, method="rolling"), Plant(robot, method="constrained")
        st = _random_rolling_state(robot)
        accs = []
        for p in (pr, pc):
            p.reset(st)
            free = p.acceleration(Torques.sagittal(1.0, np.zeros(3)))
            p.add_force(f)
            accs.append(p.acceleration(Torques.sagittal(1.0, np.zeros(3))))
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
        pr.step(Torques.sagittal(tau_w, tau_arm))
        pc.step(Torques.sagittal(tau_w, tau_arm))
    np.testing.assert_allclose(pr.y, pc.y, atol=1e-9)
    np.testing.assert_allclose(pr.v, pc.v, atol=1e-8)
    assert abs(pr.state.q0 - 0.05) > 0.01  # it moved


def test_rolling_model_rejects_an_off_axis_wheel(tmp_path):
    """A wheel whose CoM is off its axis is not a pure armature: the fast method says so."""
    from twmm_wbc import RobotDescriptionError, load_robot
    from twmm_wbc.robot.description import default_urdf_path

    text = default_urdf_path().read_text()
    import re

    # move the left wheel's inertial origin 1 cm off the axle
    start = text.index('<link name="left_wheel"')
    link = text[start : text.index("</link>", start)]
    moved = re.sub(r'<origin xyz="[^"]*"', '<origin xyz="0.01 0 0"', link, count=1)
    assert moved != link
    path = tmp_path / "offaxis.urdf"
    path.write_text(text.replace(link, moved))
    robot = sagittal_model(load_robot(path))
    with pytest.raises(RobotDescriptionError, match="constrained"):
        Plant(robot)
    Plant(robot, method="constrained")  # the reference formulation handles it


def test_free_acceleration_is_acceleration_without_forces(robot):
    """The hot path's ABA gives the very numbers of acceleration() when no force is set."""
    dyn = RollingDynamics(robot, arm_damping=0.1, wheel_damping=0.2)
    for _ in range(5):
        y, v, tau = RNG.normal(size=dyn.nv), RNG.normal(size=dyn.nv), RNG.normal(size=dyn.nv)
        slow = np.array(dyn.acceleration(y, v, tau.copy(), 0.0))
        np.testing.assert_array_equal(dyn.free_acceleration(y, v, tau, 0.0), slow)


def test_rolling_model_keeps_the_mass_and_moves_the_wheel_inertia(robot):
    """The wheels' mass stays in the model; their axial inertia is the armature of x."""
    red = rolling_model(robot)
    m = robot.model
    assert sum(i.mass for i in red.inertias) == pytest.approx(sum(i.mass for i in m.inertias))
    ix = red.joints[red.getJointId("base_x")].idx_v
    axial = sum(m.inertias[j].inertia[1, 1] for j in robot.wheel_ids)
    assert red.armature[ix] == pytest.approx(m.armature[robot.idx_x] + axial / robot.R**2)
    assert red.nv == m.nv - len(robot.wheel_ids)
