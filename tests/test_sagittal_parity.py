"""The planar robot is the sagittal view of the 3D one, closed loop: the one controller on the 3D
paper robot and the 3D plant, driving straight (psi = 0, equal wheels), reproduces the same
controller driving the planar paper robot through its sagittal view on the planar plant, tick
for tick in pitch mode, with the backstepping balancer and with the PD and the LQR; and in
velocity mode the controller on the planar robot reproduces the planar controller of before the
one controller (its run pinned in ``tests/data/pinned_velocity_mode.json``).

This is the equivalence the one-stack work rests on. Velocity mode and ``coupling="model"`` are
not compared between the planar and the 3D robot, on purpose: there a 3D robot does what the
paper robot driven through its sagittal view does not (its velocity loop feeds back the point a
lever above the axle and follows a moving equilibrium with a feed-forward; its backstepping
integral starts where the exact pitch model asks no wheel acceleration, the paper's at zero).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from twmm_wbc import State, load_robot
from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.sim import Plant
from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.plant.sagittal_model import sagittal_model

TABLE4 = np.radians([-30.0, 88.0, 55.0])
DT = 1e-3


def _windowed_sine(amplitude: float, t: float, start: float, stop: float) -> tuple:
    """(value, rate, acceleration) of amplitude * sin(0.2 pi (t - start)) in [start, stop)."""
    if not start <= t < stop:
        return 0.0, 0.0, 0.0
    w = 2.0 * math.pi * 0.1
    s = w * (t - start)
    return amplitude * math.sin(s), amplitude * w * math.cos(s), -amplitude * w * w * math.sin(s)


def _exp1_fields(t: float, z0: float) -> dict:
    x, dx, ddx = _windowed_sine(0.048, t, 3.0, 8.0)  # exp1's CoG half-sine
    return dict(q0=0.0, dq0=0.0, ddq0=0.0, x_cog=x, dx_cog=dx, ddx_cog=ddx, z_cog=z0)


def _exp2_fields(t: float, z0: float) -> dict:
    q0, dq0, ddq0 = _windowed_sine(math.radians(6.0), t, 3.0, 18.0)  # exp2's pitch sine
    return dict(q0=q0, dq0=dq0, ddq0=ddq0)


CASES = {
    "exp1 (cog)": ("cog", _exp1_fields, 12.0, {}),
    "exp2 (hold)": ("hold", _exp2_fields, 8.0, {}),
    "exp1 (cog-qp, daqp)": ("cog-qp", _exp1_fields, 6.0, {"qp_backend": "daqp"}),
    # the baselines: the same registered parts, built from the planar robot and from the 3D
    # robot's sagittal view (the LQR linearised at the start posture by each)
    "exp2 (hold, pd)": ("hold", _exp2_fields, 8.0, {"balancer": "pd"}),
    "exp2 (hold, lqr)": ("hold", _exp2_fields, 8.0, {"balancer": "lqr"}),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_3d_stack_on_the_paper_robot_reproduces_the_planar_closed_loop(case):
    arm_task, fields, duration, extra = CASES[case]
    common = dict(arm_task=arm_task, arm_torque="dob", **extra)

    robot = sagittal_model(load_robot())
    plant = Plant(robot, dt=DT)
    start = State.planar(q=TABLE4, dq=np.zeros(3))
    plant.reset(start)
    ctrl = Controller(load_robot(), sagittal=True, estimator=None, **common)
    ctrl.reset(start)
    z0 = float(robot.arm_cog(*robot.reduced(start)).pos[1])

    robot3 = load_robot()
    plant3 = Plant3D(robot3, dt=DT, mu=None)
    start3 = State(q0=0.0, q=TABLE4, dq=np.zeros(3))
    plant3.reset(start3)
    ctrl3 = Controller(robot3, **common)
    ctrl3.reset(start3)

    n = round(duration / DT)
    planar = np.empty((n, 5))
    spatial = np.empty((n, 5))
    for k in range(n):
        f = fields(k * DT, z0)
        tau = ctrl.step(plant.state, Command(**f))
        plant.step(tau)
        tau3 = ctrl3.step(plant3.state, Command(**f))
        plant3.step(tau3)
        s, s3 = plant.state, plant3.state
        planar[k] = (s.x, s.q0, s.q[0], tau.tau_w, tau.tau_arm[1])
        spatial[k] = (s3.x, s3.q0, s3.q[0], tau3.tau_r + tau3.tau_l, tau3.tau_arm[1])
        assert s3.y == 0.0 and s3.psi == 0.0  # straight: the sagittal view
    assert not ctrl.fallen and not ctrl3.fallen
    assert np.ptp(planar[:, 0]) > 0.5  # the base moved: a comparison of motion, not of rest
    # x [m], q0 [rad], q1 [rad], tau_w [N m], tau2 [N m]: equal to rounding (1e-14 measured)
    np.testing.assert_allclose(spatial, planar, rtol=0.0, atol=1e-10)


PINNED_VELOCITY = json.loads(
    (Path(__file__).parent / "data" / "pinned_velocity_mode.json").read_text()
)


def _velocity_run(arm_task: str, estimator: str | None = None, payload: float = 0.0) -> np.ndarray:
    """6 s of velocity mode on the planar plant (0.3 m/s from 0.5 s, -0.2 m/s from 3 s; with
    the CoG task its x target moving at 0.01 cos t m/s in 1-4 s), no estimator (or
    ``estimator``, the plant's robot carrying ``payload`` [kg] at the end effector): rows (x,
    q0, q1, tau_w, tau2; with an estimator its payload_mass) every 250 ticks."""
    robot = sagittal_model(load_robot())
    q = np.radians([-30.0, 88.0, 55.0])
    plant = Plant(robot.with_payload(payload) if payload else robot)
    st = State.planar(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(3))
    plant.reset(st)
    ctrl = Controller(load_robot(), sagittal=True, estimator=estimator, arm_task=arm_task)
    ctrl.reset(st)
    rows = []
    for k in range(6000):
        t = k * 1e-3
        v = 0.0 if t < 0.5 else (0.3 if t < 3.0 else -0.2)
        cog = arm_task == "cog" and 1.0 < t < 4.0
        tau = ctrl.step(plant.state, Command(v=v, dx_cog=0.01 * math.cos(t) if cog else None))
        plant.step(tau)
        if k % 250 == 249:
            s = plant.state
            row = (s.x, s.q0, s.q[0], tau.tau_w, tau.tau_arm[1])
            rows.append((*row, ctrl.log()["payload_mass"]) if estimator else row)
    assert not ctrl.fallen
    return np.array(rows)


@pytest.mark.parametrize("arm_task", ["hold", "cog"])
def test_velocity_mode_on_the_planar_robot_is_the_planar_loop(arm_task):
    """Driven through its sagittal view, the paper robot's velocity mode is the planar
    controller's (the loop on the axle's position and speed, the equilibrium's lean filtered
    without a feed-forward): the run equals the one pinned from before, to rounding
    (1e-14 measured)."""
    got = _velocity_run(arm_task)
    want = np.array(PINNED_VELOCITY[arm_task])
    assert np.ptp(want[:, 0]) > 0.3  # the base drove: a comparison of motion
    np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-10)


PINNED_VELOCITY_ESTIMATOR = json.loads(
    (Path(__file__).parent / "data" / "pinned_velocity_estimator.json").read_text()
)


@pytest.mark.parametrize(("arm_task", "payload"), [("hold", 0.0), ("cog", 0.3)])
def test_velocity_mode_with_the_payload_estimator_is_the_planar_controllers(arm_task, payload):
    """With the default estimator ("auto": payload-rls, the one estimator on the controller's
    3D model with the paper robot's "tick" measurement, learning in velocity mode), velocity
    mode on the planar robot is the planar controller's run (pinned, its planar PayloadRLS):
    the held arm without a payload (the model kept: no estimate applied) and the CoG task with
    0.3 kg at the end effector (learnt, 0.302 kg at the end), to rounding (1.3e-14 and 2.1e-14
    measured)."""
    got = _velocity_run(arm_task, "auto", payload)
    want = np.array(PINNED_VELOCITY_ESTIMATOR[arm_task])
    assert abs(want[-1, 5] - payload) < 0.01
    np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-10)


#: exp1's CoG sine (faster, from 1 s) on a robot heavier than the controller's model in the
#: body, link 1 and the payload, lighter in link 2, with the inertial estimator on: 4 s
INERTIAL_SCENARIO = {
    "name": "model-errors-inertial-parity",
    "duration": 4.0,
    "initial": {"q0_deg": 0.0, "q_deg": [-30.0, 88.0, 55.0]},
    "commands": {
        "q0": {"kind": "constant", "value": 0.0, "unit": "deg"},
        "x_cog": {"kind": "sine", "amplitude": 0.048, "frequency": 0.5, "start": 1.0,
                  "stop": 4.0},
        "z_cog": {"kind": "hold"},
    },
    "controller": {"balancer": "backstepping", "arm_task": "cog", "estimator": "inertial-rls"},
    "plant": {"body_mass": 8.4, "link_masses": [1.25, 0.7, 0.29], "l0": 0.18, "payload": 0.3},
}  # fmt: skip
PINNED_INERTIAL = json.loads(
    (Path(__file__).parent / "data" / "pinned_inertial_rls.json").read_text(encoding="utf-8")
)


def test_the_inertial_estimator_on_the_planar_robot_is_the_planar_controllers():
    """The estimator "inertial-rls" on the paper robot driven through its sagittal view, the
    one estimator on the controller's 3D model with the paper robot's settings (the last
    tick's torques, no pitch-acceleration weighting, one first moment along each link but the
    last): with a model
    error, the run's metrics and the estimate it applied equal the planar controller's of
    before the one controller (pinned) to rounding (1.8e-11 relative, 5.4e-12 kg measured). The
    pinned run learnt from the controller's start; the estimator now leaves its first windows
    out by default (``learn_after``), so this run learns from the start as that one did."""
    from twmm_wbc.control.inertial_estimation import InertialRLSConfig
    from twmm_wbc.sim.run.experiments import run_scenario
    from twmm_wbc.sim.run.setup import scenario_config
    from twmm_wbc.sim.scenario.parse import parse_scenario

    sc = parse_scenario(INERTIAL_SCENARIO)
    config = dataclasses.replace(scenario_config(sc), inertial_rls=InertialRLSConfig(learn_after=0))
    res = run_scenario(sc, config=config)
    assert not res.log.fallen
    est = res.controller.estimator
    assert est.updates == PINNED_INERTIAL["updates"]
    assert max(abs(v) for v in PINNED_INERTIAL["applied"]) > 0.2  # it learnt the payload
    np.testing.assert_allclose(est.applied, PINNED_INERTIAL["applied"], rtol=0.0, atol=1e-10)
    for key, want in PINNED_INERTIAL["metrics"].items():
        assert res.metrics[key] == pytest.approx(want, rel=1e-8), key
