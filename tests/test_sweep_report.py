"""The report of a sweep (sim/sweep/report.py) on made-up rows: survival per axis value, the
heat map's cells, the worst cases as scenario files, a self-contained page. No simulation."""

from __future__ import annotations

import math

import pytest

from twmm_wbc.sim.scenario import parse_scenario, tomllib
from twmm_wbc.sim.sweep import table
from twmm_wbc.sim.sweep.report import Rows, heat_axes, summary, worst_rows, write_report
from twmm_wbc.sim.sweep.spec import expand, parse_spec

PUSH = {"link": "body", "force": [0.0, 0.0], "start": 1.0, "duration": 0.1}


def push_spec():
    return parse_spec({"base": "exp1", "set": {"duration": 3.0, "disturbances": [PUSH]},
                       "axes": [{"path": "plant.payload", "values": [0.0, 0.5]},
                                {"path": "controller.balancer", "values": ["pd", "lqr"]},
                                {"path": "model_errors.l0", "values": [0.9, 1.0, 1.1],
                                 "relative": True}],
                       "search": {"path": "disturbances[0].force[0]", "low": 0.0,
                                  "high": 400.0, "grid": 5, "tolerance": 5.0}})  # fmt: skip


def made_up_rows(spec):
    rows = []
    for p in expand(spec):
        limit = 100.0 + 10 * p.index
        outcome = "bracketed"
        if p.index == 3:
            limit, outcome = math.nan, "below-low"
        if p.index == 5:
            limit, outcome = 400.0, "above-high"
        rows.append({"point": p.index, "seed": p.seed, **p.params, "status": "balanced",
                     "search_limit": limit, "search_outcome": outcome, "search_resolution": 3.1,
                     "search_nonmonotone": int(p.index == 7), "search_runs": 9,
                     "search_limit_impulse_Ns": 0.1 * limit,
                     "pitch_err_max_all_deg": 1.0})  # fmt: skip
    return table.to_table(rows, table.schema(spec))


def test_heat_map_axes_are_the_numeric_grid_axes_and_cells_follow_grid_positions(tmp_path):
    spec = push_spec()
    assert heat_axes(spec) == (0, 2, [1])  # payload x l0 (relative), one panel per balancer
    assert [spec.grid_index(i) for i in (0, 1, 3, 11)] == [(0, 0, 0), (0, 0, 1), (0, 1, 0),
                                                          (1, 1, 2)]  # fmt: skip
    info = write_report(spec, made_up_rows(spec), tmp_path)
    assert (tmp_path / "heatmap.png").stat().st_size > 5000
    assert info["search_outcomes"] == {"bracketed": 10, "below-low": 1, "above-high": 1}
    page = (tmp_path / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 3 and "http://" not in page
    assert "1 points had a surviving grid value above the first failure" in page
    assert "1 failed even at the low end" in page


def test_worst_cases_of_a_search_replay_the_limit(tmp_path):
    spec = push_spec()
    t = made_up_rows(spec)
    rows = Rows.from_table(t)
    assert [rows.cols["point"][i] for i in worst_rows(spec, rows)] == [
        3,
        0,
        1,
        2,
        4,
    ]  # pd and lqr among them
    write_report(spec, t, tmp_path)
    data = tomllib.loads((tmp_path / "worst" / "point-1.toml").read_text())
    assert data["disturbances"][0]["force"] == [110.0, 0.0]  # the limit found
    assert data["model_errors"]["l0"] == pytest.approx(0.14)
    sc = parse_scenario(data)
    assert sc.name == f"{spec.name}-point-1" and sc.controller["balancer"] == "pd"
    low = tomllib.loads((tmp_path / "worst" / "point-3.toml").read_text())
    assert low["disturbances"][0]["force"] == [0.0, 0.0]  # even low failed: replay low


def test_survival_per_axis_value_and_worst_monte_carlo_cases():
    spec = parse_spec({"base": "exp1", "samples": 20, "seed": 1,
                       "axes": [{"path": "controller.balancer", "values": ["pd", "lqr"]},
                                {"path": "plant.payload", "uniform": [0.0, 0.5]}]})  # fmt: skip
    rows = []
    for p in expand(spec):  # pd falls with a payload over 0.3 kg; one lqr run errs
        fell = p.params["controller.balancer"] == "pd" and p.params["plant.payload"] > 0.3
        status = "error" if p.index == 25 else ("fallen" if fell else "balanced")
        rows.append({"point": p.index, "seed": p.seed, **p.params, "status": status,
                     "pitch_err_max_all_deg": 30.0 if fell else 0.01 * p.index})  # fmt: skip
    t = table.to_table(rows, table.schema(spec))
    info = summary(spec, Rows.from_table(t))
    fell = sum(r["status"] == "fallen" for r in rows)
    assert info["runs"] == 39 and info["survival"] == pytest.approx((39 - fell) / 39)
    per = dict((v, (f, n)) for v, f, n in info["per_axis"]["controller.balancer"])
    assert per["lqr"] == (1.0, 19) and per["pd"] == ((20 - fell) / 20, 20)
    assert len(info["per_axis"]["plant.payload"]) == 5  # quintiles
    worst = [rows[i]["point"] for i in worst_rows(spec, Rows.from_table(t))]
    fallen = sorted(r["point"] for r in rows if r["status"] == "fallen")
    assert len(fallen) >= 5 and worst[:5] == fallen[:5] and 25 not in worst
    # every pd case above is worse than any lqr one: lqr's worst is added, its largest error
    lqr = [r for r in rows if r["controller.balancer"] == "lqr" and r["status"] != "error"]
    assert worst[5:] == [max(lqr, key=lambda r: r["pitch_err_max_all_deg"])["point"]]
