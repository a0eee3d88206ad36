"""The report of a sweep (sim/sweep/report.py) on made-up rows: survival per axis value, the
heat map's cells, the worst cases as scenario files, a self-contained page; a zip axis reported
once, axis labels with units, histograms per status. No simulation."""

from __future__ import annotations

import math

import pytest

from twmm_wbc.sim.scenario.parse import parse_scenario, tomllib
from twmm_wbc.sim.sweep import table
from twmm_wbc.sim.sweep.report import (
    STATUS_COLOURS,
    Rows,
    axis_groups,
    cog_by_estimator,
    heat_axes,
    heat_labels,
    metric_series,
    plot_cog_by_estimator,
    plot_estimates,
    summary,
    true_parameters,
    worst_rows,
    write_report,
)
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


def zip_spec():
    return parse_spec({"base": "exp1", "set": {"duration": 1.0},
                       "axes": [{"paths": ["sensors.q0.rate", "sensors.q0.delay"],
                                 "values": [[200.0, 0.0], [60.0, 0.01], [25.0, 0.04]]},
                                {"path": "commands.x_cog.amplitude", "values": [0.01, 0.02]},
                                {"path": "sensors.seed", "values": [0, 1]}]})  # fmt: skip


def zip_rows(spec):
    rows = []
    for p in expand(spec):
        slow = p.params["sensors.q0.rate"] < 50
        pitch = 20.0 + p.index if slow else 0.1 * p.index
        rows.append({"point": p.index, "seed": p.seed, **p.params,
                     "status": "fallen" if slow else "balanced",
                     "pitch_err_max_all_deg": pitch})  # fmt: skip
    return Rows.from_table(table.to_table(rows, table.schema(spec)))


def test_a_zip_axis_is_reported_once_naming_its_paths_together_with_units(tmp_path):
    spec = zip_spec()
    rows = zip_rows(spec)
    groups = axis_groups(spec, rows)
    assert [a.name for a in groups] == ["sensors.q0.rate + sensors.q0.delay",
                                        "commands.x_cog.amplitude", "sensors.seed"]  # fmt: skip
    labels = ["sensors.q0.rate [Hz] + sensors.q0.delay [s]", "commands.x_cog.amplitude [m]",
              "sensors.seed"]  # fmt: skip
    assert [a.label for a in groups] == labels
    zipped = groups[0].groups
    assert [label for label, _ in zipped] == ["(200, 0)", "(60, 0.01)", "(25, 0.04)"]
    assert [idx for _, idx in zipped] == [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9, 10, 11]]
    info = summary(spec, rows)
    assert list(info["per_axis"]) == [a.name for a in groups]
    assert [f for _, f, _ in info["per_axis"]["sensors.q0.rate + sensors.q0.delay"]] == [
        1.0,
        1.0,
        0.0,
    ]
    as_dicts = [{k: v[i] for k, v in rows.cols.items()} for i in range(len(rows))]
    write_report(spec, table.to_table(as_dicts, table.schema(spec)), tmp_path)
    page = (tmp_path / "report.html").read_text()
    assert page.count("<h3>per sensors.q0.rate [Hz] + sensors.q0.delay [s]</h3>") == 1
    assert "<h3>per sensors.q0.rate</h3>" not in page and "per sensors.q0.delay" not in page


def test_heat_map_axes_carry_the_keys_units_or_the_key_alone():
    spec = zip_spec()  # x: the zip axis (its ticks: the rate), y: the CoG target
    assert heat_labels(spec) == ("sensors.q0.rate [Hz] (with sensors.q0.delay)",
                                 "commands.x_cog.amplitude [m]")  # fmt: skip
    push = push_spec()  # the heat map's ticks of a relative axis are its factors, the rows
    assert heat_labels(push) == ("plant.payload [kg]", "model_errors.l0 (factor)")
    groups = axis_groups(push, Rows.from_table(made_up_rows(push)))  # hold the values set
    assert groups[2].label == "model_errors.l0 [m]"
    assert [v for v, _ in groups[2].groups] == ["0.126", "0.14", "0.154"]
    seeds = {"path": "sensors.seed", "values": [0, 1], "unit": "seed"}
    fall = {"path": "controller.fall_limit_deg", "values": [20, 30]}
    declared = parse_spec({"base": "exp1", "axes": [seeds, fall]})
    assert heat_labels(declared) == ("sensors.seed [seed]", "controller.fall_limit_deg [deg]")
    unknown = parse_spec({"base": "exp1",
                          "axes": [{"path": "sensors.seed", "values": [0, 1]},
                                   {"path": "plant.payload", "values": [0.0, 0.2]}]})  # fmt: skip
    assert heat_labels(unknown) == ("sensors.seed", "plant.payload [kg]")


@pytest.mark.parametrize(
    "unit, where", [("", "sweep.axes[0].unit"), (["kg"], "sweep.axes[0].unit")]
)
def test_a_bad_unit_is_refused_naming_the_key(unit, where):
    from twmm_wbc.sim.scenario.ranges import ScenarioError

    with pytest.raises(ScenarioError, match=r"^sweep\.axes\[0\]\.unit: expected a unit text"):
        parse_spec({"base": "exp1", "axes": [{"path": "plant.payload", "values": [0.0],
                                              "unit": unit}]})  # fmt: skip


def test_the_histograms_data_is_split_by_status(tmp_path):
    spec = zip_spec()
    rows = zip_rows(spec)
    rows.cols["status"][1] = "error"  # an error row has no metric
    rows.cols["pitch_err_max_all_deg"][1] = None
    rows.cols["status"][2] = "sensor-fault"
    series = dict(metric_series(rows))
    assert list(series) == ["pitch_err_max_all_deg"]  # the only metric with values
    pitch = series["pitch_err_max_all_deg"]
    assert list(pitch) == ["balanced", "fallen", "sensor-fault"]  # STATUS_COLOURS' order
    assert pitch["balanced"] == pytest.approx([0.0, 0.3, 0.4, 0.5, 0.6, 0.7])
    assert pitch["fallen"] == [28.0, 29.0, 30.0, 31.0]
    assert pitch["sensor-fault"] == pytest.approx([0.2])
    assert len(set(STATUS_COLOURS.values())) == len(STATUS_COLOURS)  # one colour each


def _estimator_rows() -> Rows:
    """Two balancers x two estimators x 4 plants: link 1 heavier by 0.1 k kg, link 3 by
    0.02 k kg, a payload of 0.1 k kg; the estimate 90 % of the truth (payload-rls: no link
    estimate). The CoG x RMS after 1 s is 10 mm above the one after 3 s (the table's)."""
    cols: dict[str, list] = {k: [] for k in (
        "point", "status", "controller.balancer", "controller.estimator", "plant.link_masses[0]",
        "plant.link_masses[2]", "plant.payload", "cog_x_err_rms_mm", "cog_x_err_rms_after3_mm",
        "est.link1_dm", "est.payload_mass")}  # fmt: skip
    i = 0
    for bal in ("backstepping", "pd"):
        for est in ("payload-rls", "inertial-rls"):
            for k in range(4):
                cols["point"].append(i)
                cols["status"].append("balanced")
                cols["controller.balancer"].append(bal)
                cols["controller.estimator"].append(est)
                cols["plant.link_masses[0]"].append(1.06 + 0.1 * k)
                cols["plant.link_masses[2]"].append(0.25 + 0.02 * k)
                cols["plant.payload"].append(0.1 * k)
                rms = (1.0 if est == "inertial-rls" else 4.0) + k
                cols["cog_x_err_rms_after3_mm"].append(rms)
                cols["cog_x_err_rms_mm"].append(rms + 10.0)
                cols["est.link1_dm"].append(0.09 * k if est == "inertial-rls" else None)
                cols["est.payload_mass"].append(0.09 * k)
                i += 1
    return Rows(cols)


def test_estimates_against_the_truth_and_the_cog_error_per_estimator(tmp_path):
    rows = _estimator_rows()
    truth = true_parameters(rows)
    assert truth["link1_dm"][:4] == pytest.approx([0.0, 0.1, 0.2, 0.3])
    assert truth["link3_dm"][:4] == pytest.approx([0.0, 0.02, 0.04, 0.06])  # the last link too
    assert truth["payload_mass"][:4] == pytest.approx([0.0, 0.1, 0.2, 0.3])  # not + link 3's
    assert truth["link2_dm"] == pytest.approx([0.0] * 16)  # no column: no correction
    table_rows = {(r[0], r[1]): r[2:] for r in cog_by_estimator(rows)}
    # backstepping, inertial-rls: 1, 2, 3, 4 mm after 3 s: median 2.5, max 4, half under 3 mm
    assert table_rows[("backstepping", "inertial-rls")] == [4, "2.50", "3.85", "4.00", "0.500"]
    assert table_rows[("pd", "payload-rls")][3:] == ["7.00", "0.000"]
    assert plot_estimates(rows, tmp_path / "e.png") and (tmp_path / "e.png").stat().st_size
    assert plot_cog_by_estimator(rows, tmp_path / "c.png") and (tmp_path / "c.png").is_file()
    # without an estimator axis: one row per balancer (the scenario's estimator), no plot
    del rows.cols["controller.estimator"]
    table_rows = cog_by_estimator(rows)
    assert [r[:3] for r in table_rows] == [["backstepping", "(scenario's)", 8],
                                           ["pd", "(scenario's)", 8]]  # fmt: skip
    assert table_rows[0][5:] == ["7.00", "0.250"]  # 1..4 and 4..7 mm: 2 of 8 under 3 mm
    assert not plot_cog_by_estimator(rows, tmp_path / "x.png")
    rows.cols["cog_x_err_rms_after3_mm"] = [None] * len(rows)  # rows of an older sweep
    assert cog_by_estimator(rows) == []
    for c in ("est.link1_dm", "est.payload_mass"):
        rows.cols[c] = [None] * len(rows)
    assert not plot_estimates(rows, tmp_path / "y.png")


def test_a_3d_studys_estimates_are_against_its_own_robot(tmp_path):
    """The Z1 study's truth: the Z1's link masses (six links) and the payload it picks up
    unknown (``plant.payloads[0].mass``); its rows' est.* columns are plotted."""
    from twmm_wbc.sim.scenario.robots import load_robot3d

    z1 = load_robot3d("z1")
    m6 = z1.model.inertias[z1.arm_ids[5]].mass
    rows = Rows({"point": [0, 1], "status": ["balanced"] * 2,
                 "plant.link_masses[5]": [m6 + 0.1, m6 - 0.2],
                 "plant.payloads[0].mass": [0.3, 0.0],
                 "est.link6_dm": [0.08, -0.15], "est.payload_mass": [0.25, 0.01]})  # fmt: skip
    truth = true_parameters(rows, z1)
    assert truth["link6_dm"] == pytest.approx([0.1, -0.2])
    assert truth["link1_dm"] == pytest.approx([0.0, 0.0])
    assert truth["payload_mass"] == pytest.approx([0.3, 0.0])
    assert plot_estimates(rows, tmp_path / "e.png", z1) and (tmp_path / "e.png").stat().st_size
