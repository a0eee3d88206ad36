"""One run record for every plant: run.json has the same keys on the sagittal plant and a 3D
one (a figure a plant cannot have is null), and a sweep row is made by one function."""

from __future__ import annotations

import dataclasses
import math

import pytest

from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.run.record import OPEN_LOOP, RECORD_KEYS, run_numbers, run_record
from twmm_wbc.sim.run.setup import PLANTS
from twmm_wbc.sim.scenario.parse import load_scenario, parse_scenario
from twmm_wbc.sim.sweep.run_point import ESTIMATE_COLUMNS, metric_columns, run_point
from twmm_wbc.sim.sweep.spec import Point

SHORT = 0.2


def _run(name: str):
    sc = dataclasses.replace(load_scenario(name), duration=SHORT)
    return sc, run_scenario(sc)


@pytest.mark.parametrize("name", ["exp1", "exp1-z1"])
def test_every_run_has_the_same_keys(name):
    sc, res = _run(name)
    rec = run_record(sc, res)
    assert tuple(rec) == RECORD_KEYS
    assert rec["kind"] == sc.kind and rec["robot"] == sc.robot and rec["engine"] == sc.engine
    assert rec["policy"] == PLANTS[sc.kind].controller_name
    assert rec["fall_limit_deg"] == 30.0 and rec["fallen"] is False
    assert rec["columns"] == res.columns and set(rec["units"]) == set(res.columns)
    # the controller is timed on every plant, its guard's dropouts counted
    assert rec["controller_first_ticks"] == 100 and rec["controller_first_ticks_ms"] > 0
    assert 0 < rec["mean_controller_step_us"] < 1e5
    assert rec["sensor_fault_count"] == 0 and rec["sensor_faults"] == []


def test_a_figure_the_plant_cannot_have_is_none():
    sc, res = _run("exp1")
    rec = run_record(sc, res)
    assert rec["mu"] is rec["wheel"] is rec["contact_event"] is None
    assert rec["policy"] == "sagittal whole-body controller"


def test_an_open_loop_schedule_has_no_controller_figures():
    data = {"robot": "z1", "duration": SHORT, "commands": {"tau_r": 0.0, "tau_l": 0.0}}
    sc = parse_scenario(data, "coast")
    rec = run_record(sc, run_scenario(sc))
    assert tuple(rec) == RECORD_KEYS and rec["policy"] == OPEN_LOOP and rec["controller"] is None
    none = ("mean_controller_step_us", "controller_first_ticks", "controller_first_ticks_ms",
            "sensor_fault_count", "sensor_faults")  # fmt: skip
    assert all(rec[k] is None for k in none)


def test_the_3d_runs_guard_dropouts_are_in_the_record_as_a_planar_runs():
    sc = load_scenario("exp1-z1")
    sensors = {"q0": {"dropouts": [[0.1, 0.002]]}}
    sc = parse_scenario(sc.source | {"duration": SHORT, "sensors": sensors}, "glitch")
    res = run_scenario(sc)
    rec = run_record(sc, res)
    assert rec["sensor_fault_count"] == res.metrics["control"]["sensor_fault_count"] > 0
    assert rec["sensor_faults"] == res.metrics["control"]["sensor_faults"]


@pytest.mark.parametrize("name", ["exp1", "exp1-z1"])
def test_one_row_function_for_every_plant(name):
    data = load_scenario(name).source | {"duration": SHORT}
    row = run_point(Point(index=0, seed=0, params={}, scenario=data))
    runs, floats = metric_columns(data)
    assert row["status"] == "balanced", row.get("error")
    assert all(k in row for k, _ in runs) and all(k in row for k in floats)
    assert set(ESTIMATE_COLUMNS) <= set(floats)
    assert math.isfinite(row["mean_controller_step_us"])  # measured on every plant
    assert math.isfinite(row["est.payload_mass"]) and math.isnan(row["est.link7_dm"])
    numbers = run_numbers(run_scenario(parse_scenario(data)))
    assert {k: row[k] for k in floats if math.isfinite(row[k])} == pytest.approx(
        {k: numbers[k] for k in floats if k in numbers and math.isfinite(row[k])}
    )
