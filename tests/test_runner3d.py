"""The 3D runner: a policy drives Plant3D; slip, lift-off and falls end the run (no NaN)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import assert_matches_recorded_log

from twmm_wbc.sim.plant.contact import LIFT_OFF, SLIP
from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.run.policy import CONTACT_CODES, log_columns3d, run_policy
from twmm_wbc.sim.scenario.parse import parse_scenario


def _z1(**over) -> dict:
    doc = {"robot": "z1", "duration": 1.0, "initial": {"q0_deg": "equilibrium", "v": 0.5},
           "plant": {"mu": 0.8}}  # fmt: skip
    doc.update(over)
    return doc


def _finite(cols: dict) -> bool:
    return all(np.all(np.isfinite(v)) for v in cols.values())


def test_a_straight_coast_carries_the_weight_and_runs_its_duration(tmp_path):
    res = run_scenario(parse_scenario(_z1()), trajectory=tmp_path / "t.csv")
    log, cols = res.log, res.log.columns
    assert log.status == "balanced" and log.t_end == pytest.approx(1.0) and log.wheel is None
    assert list(cols) == log_columns3d(6) and log.rows == 1001
    weight = res.robot.total_mass * res.robot.gravity
    assert np.allclose(cols["N_r"] + cols["N_l"], weight, rtol=1e-6)
    assert np.allclose(cols["x"][-1], 0.5, atol=1e-6) and np.allclose(cols["y"], 0.0, atol=1e-9)
    assert np.all(cols["contact"] == 0) and _finite(cols)
    assert res.metrics["base_travel_m"] == pytest.approx(0.5, abs=1e-6)
    assert res.metrics["path_length_m"] == pytest.approx(0.5, abs=1e-6)  # straight: the same
    header = (tmp_path / "t.csv").read_text().splitlines()[0].split(",")
    assert header == log_columns3d(6)


def test_base_travel_is_the_displacement_along_the_start_heading_path_length_the_path():
    """Coasting at 0.5 m/s headed 90 deg and then 180 deg: base_travel_m is the displacement
    along the start heading (+0.5 m, the planar meaning), whichever way the world's x is;
    a coast backwards is negative; path_length_m is the distance driven either way."""
    for psi_deg, v in ((90.0, 0.5), (180.0, -0.5)):
        init = {"q0_deg": "equilibrium", "v": v, "psi_deg": psi_deg}
        m = run_scenario(parse_scenario(_z1(initial=init))).metrics
        assert m["base_travel_m"] == pytest.approx(math.copysign(0.5, v), abs=1e-6)
        assert m["path_length_m"] == pytest.approx(0.5, abs=1e-6)


def test_a_low_mu_turn_ends_in_slip_with_time_and_wheel():
    doc = _z1(plant={"mu": 0.05}, commands={
        "tau_r": {"kind": "step", "time": 0.4, "after": 3.0},
        "tau_l": {"kind": "step", "time": 0.4, "after": -3.0}})  # fmt: skip
    res = run_scenario(parse_scenario(doc))
    log = res.log
    assert log.status == SLIP and log.wheel in ("right", "left")
    assert log.t_end == pytest.approx(0.4)
    assert log.event == {"status": SLIP, "t": pytest.approx(0.4), "wheel": log.wheel}
    assert log.columns["contact"][-1] == CONTACT_CODES[SLIP] and _finite(log.columns)
    side = "r" if log.wheel == "right" else "l"
    traction = math.hypot(log.columns[f"Fx_{side}"][-1], log.columns[f"Fy_{side}"][-1])
    assert traction > 0.05 * log.columns[f"N_{side}"][-1]  # what slip means
    assert math.hypot(log.columns[f"Fx_{side}"][-2], log.columns[f"Fy_{side}"][-2]) <= (
        0.05 * log.columns[f"N_{side}"][-2])  # fmt: skip


def test_a_fast_turn_lifts_the_inner_wheel():
    pulse = {"kind": "sine", "amplitude": 4.0, "frequency": 1.0, "start": 0.2, "stop": 0.7}
    doc = _z1(plant={}, initial={"q0_deg": "equilibrium", "v": 4.0},
              commands={"tau_r": pulse, "tau_l": 0.0})  # fmt: skip
    log = run_scenario(parse_scenario(doc)).log
    assert log.status == LIFT_OFF and log.wheel == "left"  # a left turn unloads the left wheel
    assert 0.2 < log.t_end < 0.7
    assert log.columns["N_l"][-1] <= 0.0 < log.columns["N_l"][-2] and _finite(log.columns)
    assert log.columns["dpsi"][-1] > 0.0  # turning left


def test_a_fall_ends_the_run():
    doc = _z1(initial={"q0_deg": 5.0}, plant={}, duration=5.0)
    log = run_scenario(parse_scenario(doc)).log
    assert log.status == "fallen" and log.t_end < 5.0
    assert abs(log.columns["q0"][-1]) > math.radians(30.0) >= abs(log.columns["q0"][-2])


def test_a_policy_plugs_in():
    """Any (t, state) -> torques callable drives the run (the 3D controller's hook)."""
    from twmm_wbc.sim.run.plant3d_setup import build_plant, initial_state

    sc = parse_scenario(_z1(duration=0.2))
    plant = build_plant(sc)
    seen = []

    def policy(t, state):
        seen.append((t, state.v))
        hold = plant.robot.generalized_gravity(state.chart())[3:]
        return 1.0, 1.0, hold

    log = run_policy(plant, policy, initial_state(sc), sc.duration)
    assert len(seen) == 201 and seen[0] == (0.0, 0.5)
    assert np.all(log.columns["tau_r"] == 1.0) and log.columns["v"][-1] > 0.5  # it sped up


def test_a_3d_run_measures_through_its_sensors_and_reports_the_guard():
    """The Z1 at 0.5 m/s with its pitch dropped for 100 ms and its pitch rate frozen for
    100 ms ([sensors]): the guard bridges both (run.json's control metrics list them), the
    run goes on balanced."""
    sc = parse_scenario(_z1(
        duration=1.4, initial={"q0_deg": "equilibrium", "v": 0.5}, commands={"v": 0.5},
        sensors={"q0": {"dropouts": [[0.3, 0.1]]}, "dq0": {"frozen": [[0.8, 0.1]]}},
    ))  # fmt: skip
    res = run_scenario(sc)
    faults = res.metrics["control"]["sensor_faults"]
    assert res.log.status == "balanced" and res.metrics["control"]["sensor_fault_count"] == 2
    assert [(f["fields"], f["kind"]) for f in faults] == [("q0", "non-finite"), ("dq0", "stale")]
    assert faults[0]["t"] == pytest.approx(0.3) and faults[0]["duration"] == pytest.approx(0.1)
    q0 = res.log.columns["q0"]
    assert math.degrees(np.max(np.abs(q0 - q0[0]))) < 3.0


# ---------------------------------------------------------------- the planar tables in 3D
def _z1_held(duration: float = 0.8, **over) -> dict:
    doc = {"robot": "z1", "duration": duration, "commands": {"v": 0.0},
           "initial": {"q0_deg": "equilibrium", "q_deg": [0, 85.0, -82.5, 0, 0, 0]}}  # fmt: skip
    doc.update(over)
    return doc


@pytest.fixture(scope="module")
def nominal_z1():
    return run_scenario(parse_scenario(_z1_held()))


def test_a_push_on_the_z1_moves_it_only_while_and_after_it_acts(nominal_z1):
    push = [{"link": "body", "force": [30.0, 0.0, 0.0], "start": 0.3, "duration": 0.1}]
    res = run_scenario(parse_scenario(_z1_held(disturbances=push)))
    a, b = nominal_z1.log.columns, res.log.columns
    before = a["t"] < 0.3
    assert np.array_equal(a["x"][before], b["x"][before])  # nothing before the push
    k = int(np.argmin(np.abs(a["t"] - 0.4)))  # the push's end: the base is pushed forward
    assert b["v"][k] > a["v"][k] + 0.01
    assert res.log.status == "balanced"


def test_an_end_effector_push_sideways_turns_the_z1(nominal_z1):
    push = [{"link": "ee", "force": [0.0, 20.0, 0.0], "start": 0.2, "duration": 0.1}]
    res = run_scenario(parse_scenario(_z1_held(disturbances=push)))
    assert np.max(np.abs(res.log.columns["dpsi"])) > 10 * np.max(
        np.abs(nominal_z1.log.columns["dpsi"]) + 1e-9
    )


def test_model_errors_change_the_controller_not_the_plant(nominal_z1):
    from twmm_wbc.sim.run.plant3d_setup import build_plant, controller_robot
    from twmm_wbc.sim.scenario.robots import load_robot3d, nominal_masses

    masses = [1.3 * m for m in nominal_masses(load_robot3d("z1"))["link_masses"]]
    sc = parse_scenario(_z1_held(model_errors={"link_masses": masses}))
    plant = build_plant(sc)
    believed = controller_robot(sc, plant)
    assert plant.robot.arm_mass == pytest.approx(nominal_z1.robot.arm_mass)
    assert believed.arm_mass == pytest.approx(1.3 * nominal_z1.robot.arm_mass)
    res = run_scenario(sc)
    # the controller's lean is wrong: it drifts where the nominal run stands
    drift = abs(res.metrics["base_travel_m"]) - abs(nominal_z1.metrics["base_travel_m"])
    assert drift > 0.005


def test_plant_masses_build_another_robot_than_the_controller_believes(nominal_z1):
    from twmm_wbc.sim.run.plant3d_setup import build_plant, controller_robot

    sc = parse_scenario(_z1_held(plant={"body_mass": 10.0}))
    plant = build_plant(sc)
    assert plant.robot.body_mass == 10.0
    assert controller_robot(sc, plant).body_mass == pytest.approx(nominal_z1.robot.body_mass)
    res = run_scenario(sc)
    assert not np.array_equal(res.log.columns["x"], nominal_z1.log.columns["x"])


def test_a_payload_picked_up_weighs_on_the_z1_from_its_start(nominal_z1):
    sc = parse_scenario(_z1_held(plant={"payloads": [{"mass": 0.5, "start": 0.4}]}))
    res = run_scenario(sc)
    a, b = nominal_z1.log.columns, res.log.columns
    early, late = a["t"] < 0.4, a["t"] > 0.45
    assert np.array_equal(a["q0"][early], b["q0"][early])
    weight = 0.5 * res.robot.gravity  # the plant's robot carries it: the normal forces grow
    n_a, n_b = (c["N_r"][late] + c["N_l"][late] for c in (a, b))
    assert np.median(n_b - n_a) == pytest.approx(weight, rel=0.2)


def test_the_z1_turning_its_gripper_logs_the_recorded_rows():
    """z1-turn-gripper's first 1.5 s (its first end-effector window from 0.5 s; recorded with
    the runner of 0.2.0, whose policy built the controller's log dict every tick): every
    value in its column and tick, the controller's and the end-effector columns included."""
    import dataclasses

    from twmm_wbc.sim.scenario.parse import load_scenario

    sc = dataclasses.replace(load_scenario("z1-turn-gripper"), duration=1.5)
    log = run_scenario(sc).log
    assert log.rows == 1501 and log.status == "balanced"
    assert_matches_recorded_log(log.columns, "runner3d_z1_turn_gripper_log")


def test_link_com_scales_move_the_plants_centres_of_mass_only():
    from twmm_wbc.errors import TwmmInputError
    from twmm_wbc.sim.scenario.robots import load_robot3d, with_masses

    r = load_robot3d("z1")
    scales = [1.0, 1.2, 0.8, 1.0, 1.0, 1.1]
    built = with_masses(r, {"link_com_scales": scales})
    for j, s in zip(r.arm_ids, scales, strict=True):
        a, b = r.model.inertias[j], built.model.inertias[j]
        assert b.mass == a.mass
        np.testing.assert_allclose(b.lever, s * a.lever, rtol=1e-15)
        np.testing.assert_allclose(b.inertia, a.inertia, rtol=1e-15)
        assert built.ff_model.inertias[built.ff_model.getJointId(r.model.names[j])] == b
    with pytest.raises(TwmmInputError, match="link_com_scales"):
        with_masses(r, {"link_com_scales": [1.0] * 5})
    with pytest.raises(TwmmInputError, match="joint2"):
        with_masses(r, {"link_com_scales": [1.0, -1.0, 1.0, 1.0, 1.0, 1.0]})


def _exp1_z1(duration: float, **over) -> dict:
    doc = {"robot": "z1", "duration": duration, "controller": {"arm_task": "cog"},
           "initial": {"q0_deg": "equilibrium", "q_deg": [0, 85.0, -82.5, 0, 0, 0]},
           "commands": {"q0": "equilibrium", "z_cog": "hold",
                        "x_cog": {"kind": "sine", "amplitude": 0.048, "frequency": 0.1,
                                  "start": 1.0, "stop": 6.0, "about": "start"}}}  # fmt: skip
    doc.update(over)
    return doc


def test_the_true_cog_metric_is_the_plants_cog_not_the_controllers_belief():
    """The 3D runs' cog_x_err_rms_after3_mm (issue 25's metric) is the plant's arm CoG against
    the command: on the nominal Z1 (the model is the plant) the RMS of the logged belief's
    error; with CoMs the controller does not know of, far from it (the belief is held)."""
    from twmm_wbc.sim.run.metrics import LATE

    nominal = run_scenario(parse_scenario(_exp1_z1(4.0)), keep_rows=None)
    cols = nominal.log.columns
    late = cols["t"] >= LATE
    belief = 1e3 * np.sqrt(np.mean((cols["x_cog"] - cols["x_cog_cmd"])[late] ** 2))
    got = nominal.metrics["control"]["cog_x_err_rms_after3_mm"]
    assert got == pytest.approx(belief, rel=1e-9)
    built = _exp1_z1(4.0, plant={"link_com_scales": [1.0, 1.2, 1.2, 1.2, 1.0, 1.2]},
                     controller={"arm_task": "cog", "estimator": "none"})  # fmt: skip
    res = run_scenario(parse_scenario(built), keep_rows=None)
    c = res.log.columns
    believed = 1e3 * np.sqrt(np.mean((c["x_cog"] - c["x_cog_cmd"])[c["t"] >= LATE] ** 2))
    true = res.metrics["control"]["cog_x_err_rms_after3_mm"]
    assert believed < 1.0 < 5.0 < true
