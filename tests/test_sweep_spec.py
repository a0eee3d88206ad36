"""Sweep specs (sim/sweep/spec.py, paths.py): axes, expansion, validation; the search's grid
then bisection (search.py); the TOML writer of the worst cases (tomlwrite.py). No simulation."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from twmm_wbc.sim.scenario.parse import ScenarioError, tomllib
from twmm_wbc.sim.sweep.paths import parse_path, set_path
from twmm_wbc.sim.sweep.search import largest_surviving
from twmm_wbc.sim.sweep.spec import expand, load_spec, parse_spec, sample_seed
from twmm_wbc.sim.sweep.tomlwrite import dumps

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "sweeps"


def spec(**extra) -> dict:
    return {"base": "exp1", "set": {"duration": 2.0}, **extra}


def test_paths_parse_and_set_create_tables_but_not_list_items():
    assert parse_path("x", "disturbances[0].force[1]") == ("disturbances", 0, "force", 1)
    data: dict = {"disturbances": [{"force": [0.0, 0.0]}]}
    set_path(data, parse_path("x", "sensors.q0.rate"), 60.0, "x")
    set_path(data, parse_path("x", "disturbances[0].force[1]"), 5.0, "x")
    assert data == {"disturbances": [{"force": [0.0, 5.0]}], "sensors": {"q0": {"rate": 60.0}}}
    with pytest.raises(ScenarioError, match=r"w: scenario.disturbances has no item \[3\]"):
        set_path(data, parse_path("w", "disturbances[3].start"), 1.0, "w")
    for bad in ("", "a..b", "a[x]", "1a", 3):
        with pytest.raises(ScenarioError, match="not a key path"):
            parse_path("sweep.axes[0].path", bad)


def test_grid_axes_are_a_cartesian_product_in_odometer_order():
    s = parse_spec(spec(axes=[{"path": "plant.payload", "values": [0.0, 0.5]},
                              {"path": "controller.balancer", "values": ["pd", "lqr",
                                                                         "backstepping"]},
                              {"paths": ["sensors.q0.rate", "sensors.q0.delay"],
                               "values": [[100.0, 0.0], [50.0, 0.01]]}]))  # fmt: skip
    points = list(expand(s))
    assert s.size == len(points) == 12 and [p.index for p in points] == list(range(12))
    assert points[0].params == {"plant.payload": 0.0, "controller.balancer": "pd",
                                "sensors.q0.rate": 100.0, "sensors.q0.delay": 0.0}  # fmt: skip
    assert points[1].params["sensors.q0.delay"] == 0.01  # the last axis turns fastest
    assert points[11].params["plant.payload"] == 0.5
    assert points[5].scenario["controller"]["balancer"] == "backstepping"
    assert points[5].scenario["duration"] == 2.0  # [set]
    assert points[5].scenario["sensors"] == {"q0": {"rate": 50.0, "delay": 0.01}}


def test_linspace_and_relative_grid():
    s = parse_spec(spec(axes=[{"path": "model_errors.l0", "linspace": [0.5, 1.5, 3],
                               "relative": True}]))  # fmt: skip
    assert [p.params["model_errors.l0"] for p in expand(s)] == pytest.approx([0.07, 0.14, 0.21])


def test_random_draws_are_seeded_in_range_and_common_across_grid_points():
    axes = [{"path": "controller.balancer", "values": ["backstepping", "pd"]},
            {"path": "model_errors.l0", "uniform": [0.65, 1.35], "relative": True},
            {"path": "model_errors.link_masses", "uniform": [0.8, 1.2], "relative": True},
            {"path": "plant.payload", "loguniform": [0.01, 0.5]},
            {"path": "initial.q0_deg", "normal": [0.0, 3.0], "clip": [-2.0, 2.0]},
            {"path": "sensors", "choice": [{}, {"q0": {"rate": 60.0}}]}]  # fmt: skip
    s = parse_spec(spec(seed=11, samples=40, axes=axes))
    points = list(expand(s))
    assert len(points) == 80
    a, b = points[:40], points[40:]
    for p, q in zip(a, b, strict=True):  # sample s of each controller: the same draws
        assert p.seed == q.seed == sample_seed(11, p.index)
        assert {k: v for k, v in p.params.items() if k != "controller.balancer"} == {
            k: v for k, v in q.params.items() if k != "controller.balancer"
        }
    l0 = [p.params["model_errors.l0"] for p in a]
    assert 0.65 * 0.14 <= min(l0) and max(l0) <= 1.35 * 0.14 and len(set(l0)) == 40
    m1 = [p.params["model_errors.link_masses[1]"] for p in a]
    assert 0.8 * 0.84 <= min(m1) and max(m1) <= 1.2 * 0.84
    assert all(0.01 <= p.params["plant.payload"] <= 0.5 for p in a)
    assert all(-2.0 <= p.params["initial.q0_deg"] <= 2.0 for p in a)
    assert 5 < sum(p.scenario["sensors"] == {} for p in a) < 35  # about half
    again = list(expand(parse_spec(spec(seed=11, samples=40, axes=axes))))
    assert [p.params for p in again] == [p.params for p in points]
    other = list(expand(parse_spec(spec(seed=12, samples=40, axes=axes))))
    assert [p.params for p in other] != [p.params for p in points]


@pytest.mark.parametrize("axes, where", [
    ([{"path": "plant.masss", "values": [1.0]}], "scenario.plant: unknown key 'masss'"),
    ([{"path": "controller.balancr", "values": ["pd"]}], "scenario.controller: unknown key"),
    ([{"path": "plant.payload", "values": [-1.0]}], "scenario.plant.payload"),
    ([{"path": "plant.payload", "uniform": [1.0, 0.5]}], "sweep.axes[0].uniform"),
    ([{"path": "plant.payload", "values": [0.1], "uniform": [0, 1]}],
     "sweep.axes[0]: give exactly"),
    ([{"path": "plant.payload", "normal": [0.1, 0.1], "weights": [1]}], "sweep.axes[0].weights"),
    ([{"path": "plant.payload", "uniform": [0.5, 2.0], "relative": True}],
     "sweep.axes[0].relative"),
    ([{"path": "plant.payload", "values": [0.1]}, {"path": "plant.payload", "values": [0.2]}],
     "sweep.axes[1]: plant.payload is set by sweep.axes[0]"),
    ([{"paths": ["sensors.q0.rate", "sensors.q0.delay"], "values": [[1.0]]}],
     "sweep.axes[0].values[0]"),
    ([{"path": "disturbances[0].start", "values": [1.0]}], "no item [0]"),
    ([{"path": "plant.payload", "bogus": 1}], "sweep.axes[0]: unknown key 'bogus'"),
])  # fmt: skip
def test_bad_axes_name_their_key_path(axes, where):
    with pytest.raises(ScenarioError) as info:
        parse_spec(spec(axes=axes))
    assert where in str(info.value)


def test_bad_spec_keys():
    search = {"path": "plant.payload", "low": 1, "high": 0}
    too_far = {"path": "plant.payload", "low": 0, "high": 50}
    for data, where in [({"base": "exp9"}, "sweep.base"), ({"base": "exp1", "sed": 1}, "sweep:"),
                        ({"base": "exp1", "samples": 3}, "sweep.samples"),
                        ({"base": "exp1", "seed": -1}, "sweep.seed"),
                        ({"base": "exp1", "set": {"duration": -1.0}}, "scenario.duration"),
                        ({"base": "exp1", "search": search}, "sweep.search"),
                        ({"base": "exp1", "search": too_far},
                         "scenario.plant.payload")]:  # fmt: skip
        with pytest.raises(ScenarioError, match=where.replace(".", r"\.")):
            parse_spec(data)


def test_search_spec_of_a_push_knows_its_impulse():
    push = {"link": "body", "force": [0.0, 0.0], "start": 1.0, "duration": 0.1}
    search = {"path": "disturbances[0].force[0]", "low": 0, "high": 300, "grid": 4}
    s = parse_spec({"base": "exp1", "set": {"disturbances": [push]}, "search": search})
    assert s.search.impulse_duration_path == "disturbances[0].duration"
    assert s.search.tolerance == pytest.approx(3.0) and s.size == 1


def test_the_example_studies_load():
    assert load_spec(EXAMPLES / "push-map.toml").size == 72
    assert load_spec(EXAMPLES / "model-errors.toml").size == 501
    assert load_spec(EXAMPLES / "sensor-rate.toml").size == 75


def test_search_scans_a_grid_then_bisects_and_reports_a_nonmonotone_boundary():
    calls = []

    def evaluate(v):  # survives below 37 and again in (80, 90): not monotone
        calls.append(v)
        return (v < 37.0 or 80.0 < v < 90.0), v

    r = largest_surviving(evaluate, 0.0, 100.0, 11, 0.5)
    assert r.outcome == "bracketed" and r.limit < 37.0 <= r.first_fail
    assert r.first_fail - r.limit == r.resolution <= 0.5
    assert r.nonmonotone == 0  # 80 < 90 only: no grid value in (80, 90)
    assert r.result == r.limit and r.runs == len(calls) == 11 + 5
    r2 = largest_surviving(lambda v: (v < 37.0 or v == 90.0, v), 0.0, 100.0, 11, 0.5)
    assert r2.nonmonotone == 1  # 90 survived above the first failure, 40
    assert largest_surviving(lambda v: (True, v), 0, 10, 3, 1).outcome == "above-high"
    low = largest_surviving(lambda v: (False, v), 0, 10, 3, 1)
    assert low.outcome == "below-low" and low.limit is None and low.result == 0.0


def test_toml_writer_round_trips_a_scenario():
    data = {"name": "x", "duration": 1.5, "dt": 0.001, "initial": {"q_deg": [-30.0, 88.0, 55.0]},
            "commands": {"q0": {"kind": "constant", "value": 0.1 + 0.2, "unit": "deg"}},
            "sensors": {"q0": {"rate": 60.0, "dropouts": [[1.0, 0.5]]}},
            "disturbances": [{"link": "ee", "force": [1e-300, -0.0], "start": 1.0,
                              "duration": 0.1}, {"link": "body", "force": [1.0, 2.0]}],
            "description": 'a "quoted" ü \\ text', "weird key": True}  # fmt: skip
    text = dumps(data, "line one\nline two")
    assert text.startswith("# line one\n# line two\n")
    back = tomllib.loads(text)
    assert back == data and math.copysign(1, back["disturbances"][0]["force"][1]) == -1


def test_a_base_file_naming_a_preset_beside_it_sweeps_from_any_folder(tmp_path, monkeypatch):
    """A base scenario whose robot is a preset file next to it (a relative path): the spec,
    read from another folder, hands every point the preset's absolute path, so that a point
    parses (in a worker, wherever it runs) to that robot."""
    from twmm_wbc.sim.scenario.parse import decode_scenario, parse_scenario

    study = tmp_path / "study"
    study.mkdir()
    preset = Path(__file__).resolve().parent / "data" / "user-preset-z1.toml"
    (study / "my-z1.toml").write_text(preset.read_text())
    (study / "base.toml").write_text('robot = "my-z1.toml"\nduration = 0.5\n[commands]\nv = 0.0\n')
    spec_text = 'name = "s"\nbase = "base.toml"\n[[axes]]\npath = "duration"\nvalues = [0.5]\n'
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    spec = parse_spec(decode_scenario(spec_text.encode(), "spec"), study)
    (point,) = expand(spec)
    want = str((study / "my-z1.toml").resolve())
    assert point.scenario["robot"] == want and parse_scenario(point.scenario).robot == want
