"""One sweep point of a 3D base: its row carries the 3D metrics and contact statuses."""

from __future__ import annotations

import math

import pytest

from twmm_wbc.sim.sweep.run_point import (
    ESTIMATE_COLUMNS_3D,
    FLOAT_METRICS_3D,
    metric_columns,
    run_point,
)
from twmm_wbc.sim.sweep.spec import parse_spec

BASE = {"robot": "z1", "duration": 0.5, "commands": {"v": 0.0},
        "initial": {"q0_deg": "equilibrium", "q_deg": [0.0, 85.0, -82.5, 0.0, 0.0, 0.0]},
        "disturbances": [{"link": "body", "force": [30.0, 0.0, 0.0], "start": 0.1,
                          "duration": 0.1}]}  # fmt: skip


def _spec(tmp_path, axes: str):
    from twmm_wbc.sim.scenario.parse import decode_scenario
    from twmm_wbc.sim.sweep.tomlwrite import dumps

    (tmp_path / "base.toml").write_text(dumps(BASE, "a held Z1, pushed"))
    text = f'name = "z1"\nbase = "base.toml"\n{axes}'
    return parse_spec(decode_scenario(text.encode(), "spec"), tmp_path)


def test_a_3d_sweep_has_the_3d_columns(tmp_path):
    spec = _spec(tmp_path, '[[axes]]\npath = "disturbances[0].force[0]"\nvalues = [30.0]\n')
    runs, floats = metric_columns(spec.base)
    assert ("contact_event", "str") in runs and floats == FLOAT_METRICS_3D + ESTIMATE_COLUMNS_3D
    assert "cog_x_err_rms_after3_mm" in floats  # the true CoG x (issue 25's metric)
    planar_runs, planar_floats = metric_columns({"duration": 1.0})
    assert "contact_event" not in dict(planar_runs) and "pitch_err_max_all_deg" in planar_floats


def test_a_pushed_z1_point_survives_and_a_hard_push_lifts_a_wheel(tmp_path):
    from twmm_wbc.sim.sweep.spec import expand

    push = '[[axes]]\npath = "disturbances[0].force[0]"\nvalues = [30.0, 400.0]\n'
    mass = '[[axes]]\npath = "model_errors.body_mass"\nvalues = [1.1]\nrelative = true\n'
    spec = _spec(tmp_path, push + mass)

    soft, hard = (run_point(p) for p in expand(spec))
    assert soft["model_errors.body_mass"] == pytest.approx(1.1 * 8.47247481)  # the Z1's body
    assert soft["status"] == "balanced" and soft["contact_event"] is None, soft.get("error")
    assert math.isfinite(soft["q0_max_abs_deg"]) and soft["base_travel_m"] > 0.0
    # the default estimator's final values (payload-rls: no link masses)
    assert math.isfinite(soft["est.payload_mass"]) and math.isnan(soft["est.link1_dm"])
    assert hard["status"] in ("fallen", "lift-off", "slip")
    if hard["status"] != "fallen":  # a contact event ends the exact plant's run
        assert hard["contact_event"] == hard["status"] and hard["contact_wheel"] in (
            "right",
            "left",
        )
        assert 0.1 <= hard["contact_event_t"] <= hard["t_end"] + 1e-9


def test_an_axis_the_3d_robot_cannot_take_is_refused_before_the_sweep(tmp_path):
    from twmm_wbc.sim.scenario.ranges import ScenarioError

    with pytest.raises(
        ScenarioError,
        match=r"point 0 .*scenario\.model_errors\.l0: this "
        r"robot's model cannot change l0",
    ):
        _spec(tmp_path, '[[axes]]\npath = "model_errors.l0"\nvalues = [0.2]\n')
    with pytest.raises(ScenarioError, match=r"sweep\.axes\[0\]\.relative: .*model_errors\.l0"):
        _spec(tmp_path, '[[axes]]\npath = "model_errors.l0"\nvalues = [1.1]\nrelative = true\n')
    with pytest.raises(ScenarioError, match=r"force: expected \[fx, fy, fz\]"):
        _spec(tmp_path, '[[axes]]\npath = "disturbances[0].force"\nvalues = [[1.0, 2.0]]\n')


def test_a_planar_row_carries_the_cog_rms_after_3_s():
    """issue 25's metric is a sweep column: the run's own value, finite once the run passes 3 s."""
    from twmm_wbc.sim.run.experiments import run_scenario
    from twmm_wbc.sim.scenario.parse import parse_scenario
    from twmm_wbc.sim.sweep.spec import Point

    assert "cog_x_err_rms_after3_mm" in metric_columns({"duration": 1.0})[1]
    scenario = {"duration": 3.5, "plant": {"payload": 0.2}}
    row = run_point(Point(index=0, seed=0, params={}, scenario=scenario))
    want = run_scenario(parse_scenario(scenario)).metrics["cog_x_err_rms_after3_mm"]
    assert math.isfinite(want) and row["cog_x_err_rms_after3_mm"] == want
