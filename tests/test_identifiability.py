"""The arm's mass against the body's is not seen by any torque (``with_arm_mass``): two
robots with the same dynamics in every state and different arm CoGs, on every shipped robot."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from spatial_helpers import random_state, spatial_robot

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.identifiability import split_point, with_arm_mass
from twmm_wbc.robot.presets import preset_names

ROBOTS = ["paper", *preset_names()]
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("factor", [0.95, 1.1])
def test_moving_mass_between_body_and_arm_leaves_every_torque_as_it_was(name, factor):
    """Inverse dynamics of the model and of its free-flyer twin (the contact forces') equal in
    random states (every joint: base, pitch, wheels, arm), the arm's mass changed."""
    robot = spatial_robot(name)
    other = with_arm_mass(robot, factor * robot.arm_mass)
    assert other.arm_mass == pytest.approx(factor * robot.arm_mass, rel=1e-12)
    assert other.total_mass == pytest.approx(robot.total_mass, rel=1e-12)
    assert other.body_mass == pytest.approx(robot.body_mass - (factor - 1) * robot.arm_mass)
    rng = np.random.default_rng(3)
    for model, twin in ((robot.model, other.model), (robot.ff_model, other.ff_model)):
        data, data2 = model.createData(), twin.createData()
        for _ in range(10):
            q = pin.integrate(model, pin.neutral(model), rng.normal(size=model.nv))
            v, a = rng.normal(size=model.nv), rng.normal(size=model.nv)
            np.testing.assert_allclose(pin.rnea(twin, data2, q, v, a),
                                       pin.rnea(model, data, q, v, a), atol=1e-10)  # fmt: skip


@pytest.mark.parametrize("name", ROBOTS)
def test_the_arm_cog_moves_towards_joint_1_by_the_mass_moved(name):
    """c' = (M c + d p) / (M + d), p on joint 1's axis: the arm CoG a CoG task holds depends
    on the split that no torque sees (docs/inertial-estimation.md)."""
    robot = spatial_robot(name)
    j1 = robot.arm_ids[0]
    point = split_point(robot)
    m = robot.model
    data = m.createData()
    at = []  # on joint 1's axis: the same point in the world as joint 1 turns
    for angle in (0.0, 0.3, -1.2):
        q = pin.neutral(m)
        q[m.joints[j1].idx_q] = angle
        pin.forwardKinematics(m, data, q)
        at.append(data.oMi[j1].act(point))
    np.testing.assert_allclose(at[1:], [at[0], at[0]], atol=1e-14)
    d = 0.1 * robot.arm_mass
    other = with_arm_mass(robot, robot.arm_mass + d)
    rng = np.random.default_rng(4)
    moved = []
    for _ in range(5):
        c, nu = random_state(robot, rng)
        c[:3] = 0.0  # the vehicle frame is the world's, lifted by the wheel radius
        data = robot.model.createData()
        pin.forwardKinematics(robot.model, data, robot.q_pin(c))
        p = data.oMi[robot.arm_ids[0]].act(point) - np.array([0.0, 0.0, robot.R])
        cog = robot.arm_cog(c, nu).pos
        want = (robot.arm_mass * cog + d * p) / (robot.arm_mass + d)
        np.testing.assert_allclose(other.arm_cog(c, nu).pos, want, atol=1e-12)
        moved.append(np.linalg.norm(want - cog))
    assert max(moved) > 1e-3  # the split moves the arm CoG by millimetres


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"arm_mass": math.nan}, "arm_mass: must be a finite mass > 0 kg"),
        ({"arm_mass": -1.0}, "arm_mass: must be a finite mass > 0 kg"),
        ({"arm_mass": 0.01}, "arm_mass: .* link 1 .* must stay > 0"),
        ({"arm_mass": 1e3}, "arm_mass: .* the body .* must stay > 0"),
        ({"payload": 0.2}, "robot: set the arm's mass before putting a payload on it"),
    ],
)
def test_bad_input_is_refused_by_name(change, match):
    robot = spatial_robot("z1").copy()
    if "payload" in change:
        robot.set_payload(change["payload"])
    with pytest.raises(TwmmInputError, match=match):
        with_arm_mass(robot, change.get("arm_mass", robot.arm_mass))


def test_a_controller_told_all_the_torques_tell_leaves_the_arm_cog_off():
    """On a plant of the Z1 model-errors study whose arm is 13 % lighter than the shipped one
    (exact pitch, no estimator): the controller told the plant holds the true arm CoG within
    0.2 mm after 3 s; told the plant at the shipped arm mass (the same torques in every
    state), it is off by the arm CoG's lever times the split (bench/arm_mass_bound.py)."""
    import copy

    from twmm_wbc.sim.run.experiments import run_scenario
    from twmm_wbc.sim.run.plant3d_setup import built_robot
    from twmm_wbc.sim.scenario.parse import parse_scenario
    from twmm_wbc.sim.scenario.robots import load_robot3d
    from twmm_wbc.sim.sweep.spec import expand, load_spec

    spec = load_spec(EXAMPLES / "sweeps" / "model-errors-z1.toml")
    point = next(p for p in expand(spec) if p.index == 49)  # sample 49: exact pitch sensor
    data = copy.deepcopy(point.scenario)
    data["controller"]["estimator"] = "none"
    sc = parse_scenario(data)
    assert not sc.sensors
    payload = sum(e.mass for e in sc.payloads)
    built = built_robot(sc)
    shipped = load_robot3d("z1").arm_mass
    split = abs(built.arm_mass - shipped) / (built.arm_mass + payload)
    assert split > 0.1
    errors = []
    for told in (built, with_arm_mass(built, shipped)):
        told = told.copy()
        told.set_payload(payload)
        res = run_scenario(sc, controller_robot=told, keep_rows=0)
        assert res.log.status == "balanced"
        errors.append(res.metrics["control"]["cog_x_err_rms_after3_mm"])
    assert errors[0] < 0.2
    assert 0.10 < errors[1] / 1e3 / split < 0.18  # the lever [m]: 143 mm in the study
