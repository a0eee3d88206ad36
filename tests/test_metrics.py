"""Metrics: streamed block by block as in one go, the settling window said, whole-run maxima,
and a run shorter than the window."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.run.logio import write_json
from twmm_wbc.sim.run.metrics import LATE, SETTLE, MetricsAccumulator, compute_metrics
from twmm_wbc.sim.run.runner import log_columns
from twmm_wbc.sim.scenario.parse import load_scenario, parse_scenario

NAMES = log_columns(3)


def synthetic(n: int = 3000, dt: float = 1e-3, seed: int = 0) -> dict[str, np.ndarray]:
    """Columns of a made-up run: a large pitch and CoG error in the first second."""
    rng = np.random.default_rng(seed)
    cols = {name: rng.normal(0.0, 1e-3, n) for name in NAMES}
    t = np.arange(n) * dt
    cols["t"] = t
    cols["q0_cmd"] = np.zeros(n)
    cols["q0"] = np.where(t < 0.5, 0.01, 0.001 * np.sin(t))
    cols["x_cog_cmd"] = np.zeros(n)
    cols["x_cog"] = np.where(t < 0.3, -0.015, 1e-4 * np.cos(t))
    cols["z_cog_cmd"] = np.full(n, np.nan)  # no z command
    cols["x"] = np.linspace(0.0, 2.0, n)
    return cols


def old_metrics(cols, settle=1.0):
    """The metrics as the code before the streaming log computed them (reference)."""
    t = np.asarray(cols["t"])
    m = t >= settle

    def stats(err):
        err = err[np.isfinite(err)]
        if err.size == 0:
            return math.nan, math.nan
        return float(np.max(np.abs(err))), float(np.sqrt(np.mean(err**2)))

    out = {}
    out["pitch_err_max_deg"], out["pitch_err_rms_deg"] = stats(
        np.degrees(cols["q0"] - cols["q0_cmd"])[m]
    )
    out["cog_x_err_max_mm"], out["cog_x_err_rms_mm"] = stats(
        1e3 * (cols["x_cog"] - cols["x_cog_cmd"])[m]
    )
    out["cog_z_err_max_mm"], out["cog_z_err_rms_mm"] = stats(
        1e3 * (cols["z_cog"] - cols["z_cog_cmd"])[m]
    )
    out["tau_w_peak"] = float(np.max(np.abs(cols["tau_w"])))
    out["base_travel_m"] = float(cols["x"][-1] - cols["x"][0])
    return out


def test_one_block_gives_the_historical_values_exactly():
    cols = synthetic()
    new, old = compute_metrics(cols), old_metrics(cols)
    for key, value in old.items():
        if math.isnan(value):
            assert math.isnan(new[key]), key
        else:
            assert new[key] == value, key


def test_streamed_blocks_give_the_same_metrics():
    cols = synthetic(5000)
    data = np.column_stack([cols[n] for n in NAMES])
    acc = MetricsAccumulator(NAMES)
    rng = np.random.default_rng(3)
    i = 0
    while i < len(data):
        n = int(rng.integers(1, 700))
        acc(data[i : i + n])
        i += n
    streamed, whole = acc.result(), compute_metrics(cols)
    assert streamed.keys() == whole.keys()
    for key, value in whole.items():
        if isinstance(value, float) and math.isnan(value):
            assert math.isnan(streamed[key]), key
        elif isinstance(value, float):
            assert streamed[key] == pytest.approx(value, rel=1e-13), key
        else:
            assert streamed[key] == value, key


def test_travel_is_the_displacement_and_path_length_the_distance_driven():
    """The axle goes 2 m forward and 0.5 m back: base_travel_m is the net +1.5 m (signed),
    path_length_m the 2.5 m driven, streamed in blocks as at once."""
    cols = synthetic(3001)
    cols["x"] = np.concatenate((np.linspace(0.0, 2.0, 2001), np.linspace(2.0, 1.5, 1001)[1:]))
    m = compute_metrics(cols)
    assert m["base_travel_m"] == pytest.approx(1.5, abs=1e-12)
    assert m["path_length_m"] == pytest.approx(2.5, rel=1e-12)
    acc = MetricsAccumulator(NAMES)
    data = np.column_stack([cols[n] for n in NAMES])
    for i in range(0, len(data), 333):
        acc(data[i : i + 333])
    assert acc.result()["path_length_m"] == pytest.approx(2.5, rel=1e-12)


def test_the_window_is_said_and_the_whole_run_maxima_include_the_first_second():
    m = compute_metrics(synthetic())
    assert m["settle_s"] == SETTLE == 1.0
    assert m["pitch_err_max_deg"] < 0.06  # after 1 s: 0.001 rad
    assert m["pitch_err_max_all_deg"] == pytest.approx(math.degrees(0.01))
    assert m["cog_x_err_max_mm"] < 0.2
    assert m["cog_x_err_max_all_mm"] == pytest.approx(15.0)
    assert math.isnan(m["cog_z_err_max_all_mm"]) and math.isnan(m["cog_z_err_max_mm"])
    assert m["metrics_note"] == "no command in z_cog_cmd: no metrics of that error"


def test_the_cog_rms_after_3_s_leaves_out_what_comes_before():
    """issue 25's metric: a 2 mm CoG error until 3 s, then 0.5 mm: 0.5 mm after 3 s, while the
    RMS after 1 s has both (streamed in blocks that straddle 3 s, as at once)."""
    cols = synthetic(6000)
    t = cols["t"]
    cols["x_cog"] = np.where(t < LATE, 0.002, 0.0005)
    m = compute_metrics(cols)
    assert LATE == 3.0
    assert m["cog_x_err_rms_after3_mm"] == pytest.approx(0.5, rel=1e-12)
    assert m["cog_x_err_rms_mm"] == pytest.approx(math.sqrt((2000 * 4.0 + 3000 * 0.25) / 5000))
    acc = MetricsAccumulator(NAMES)
    data = np.column_stack([cols[n] for n in NAMES])
    for i in range(0, len(data), 700):
        acc(data[i : i + 700])
    assert acc.result()["cog_x_err_rms_after3_mm"] == pytest.approx(0.5, rel=1e-12)
    assert math.isnan(compute_metrics(synthetic(2999))["cog_x_err_rms_after3_mm"])


def test_exp1_whole_run_shows_the_start_up_transient():
    """exp1's figure shows a 15 mm CoG error and 0.13 deg of pitch in the first second; the
    settled metrics leave them out and say so, the whole-run ones have them."""
    m = run_scenario(load_scenario("exp1")).metrics
    assert m["cog_x_err_max_mm"] == pytest.approx(0.7737, abs=1e-4)
    assert m["cog_x_err_max_all_mm"] == pytest.approx(15.0, abs=0.01)
    assert m["pitch_err_max_all_deg"] > m["pitch_err_max_deg"]
    assert "metrics_note" not in m


def test_a_run_shorter_than_the_window_gives_null_with_a_reason(tmp_path):
    res = run_scenario(parse_scenario({"duration": 0.5}))
    m = res.metrics
    assert math.isnan(m["pitch_err_max_deg"]) and math.isnan(m["cog_x_err_rms_mm"])
    assert m["pitch_err_max_all_deg"] > 0.0 and m["tau_w_peak"] > 0.0
    assert m["metrics_note"].startswith("the run (0.5 s) is shorter than the 1.0 s settling window")
    write_json(tmp_path / "run.json", {"metrics": m})
    text = (tmp_path / "run.json").read_text()
    assert '"nan"' not in text and "NaN" not in text
    saved = json.loads(text)["metrics"]
    assert saved["pitch_err_max_deg"] is None and saved["settle_s"] == 1.0
    assert saved["pitch_err_max_all_deg"] == pytest.approx(m["pitch_err_max_all_deg"])


def test_a_run_judges_fallen_by_the_scenario_fall_limit():
    """A scenario with fall_limit_deg = 5 whose start (4.5 deg, pitching at 100 deg/s) leans
    past 5 deg, and not past the default 30, reports fallen in its metrics as the controller
    and the log do."""
    from twmm_wbc.sim.run.experiments import run_scenario
    from twmm_wbc.sim.scenario.parse import parse_scenario

    sc = parse_scenario({"duration": 2.0, "initial": {"q0_deg": 4.5, "dq0_deg": 100.0},
                         "controller": {"arm_task": "hold", "fall_limit_deg": 5.0}})  # fmt: skip
    res = run_scenario(sc)
    assert res.log.fallen and res.log.status == "fallen"
    assert res.metrics["fallen"] is True
    assert np.degrees(np.max(np.abs(res.log["q0"]))) < 30.0


def _trajectory(names: list[str], x: np.ndarray, y: np.ndarray, psi: float) -> np.ndarray:
    """Rows of ``names``: the axle at (x, y), heading psi, a pitch sway, the rest 0 (the
    commands NaN: a planar run holding its posture)."""
    t = np.arange(len(x)) * 1e-3
    rows = np.zeros((len(x), len(names)))
    cols = {"t": t, "x": x, "y": y, "psi": np.full(len(x), psi), "q0": 0.1 * np.sin(5.0 * t),
            "tau_w": 2.0 * np.cos(t), "tau_r": np.cos(t), "tau_l": np.cos(t),
            "N_r": 40.0 + np.sin(t), "N_l": 41.0 - np.sin(t)}  # fmt: skip
    for j, name in enumerate(names):
        if name in cols:
            rows[:, j] = cols[name]
        elif name.endswith("_cmd"):
            rows[:, j] = math.nan
    return rows


def _streamed(names: list[str], rows: np.ndarray, **kw) -> MetricsAccumulator:
    acc = MetricsAccumulator(names, **kw)
    for start in range(0, len(rows), 700):  # blocks, as a run streams them
        acc(rows[start : start + 700])
    return acc


def test_one_record_for_every_robot_with_one_meaning_of_each_word():
    """The same drive (back and forth along its heading) logged as a planar row and as a 3D
    row, straight and turned: the motion figures (max |q0|, base_travel_m the displacement
    along the start heading, path_length_m the distance driven, the final pose, fallen) are
    the same numbers; each record has the figures its columns allow (the planar one its
    tracking errors, the 3D one its contact forces and the larger wheel torque), and a 3D
    log without forces (the sagittal plant's NaN columns) gives NaN, not inf."""
    from twmm_wbc.sim.run.log_schema import log_columns3d

    s = np.arange(2001) * 1e-3
    along = 0.4 * np.sin(2.0 * s)  # forward 0.4 m, back, forward again
    planar_names, names3d = log_columns(3), log_columns3d(3)
    planar = _streamed(planar_names, _trajectory(planar_names, along, 0.0 * along, 0.0))
    straight = _streamed(names3d, _trajectory(names3d, along, 0.0 * along, 0.0))
    psi = 0.7
    turned = _trajectory(names3d, 1.0 + along * math.cos(psi), -2.0 + along * math.sin(psi), psi)
    turned = _streamed(names3d, turned).result(weight=100.0)
    p, s3 = planar.result(), straight.result(weight=100.0)
    assert p["base_travel_m"] == s3["base_travel_m"] == along[-1] - along[0]
    assert p["path_length_m"] == pytest.approx(s3["path_length_m"], rel=1e-14)
    assert p["path_length_m"] > 2.0 * abs(p["base_travel_m"])  # it went back and forth
    assert turned["base_travel_m"] == pytest.approx(p["base_travel_m"], rel=1e-12)
    assert turned["path_length_m"] == pytest.approx(p["path_length_m"], rel=1e-12)
    assert p["q0_max_abs_deg"] == s3["q0_max_abs_deg"] == turned["q0_max_abs_deg"] > 5.0
    assert p["final_pose"] == s3["final_pose"] and turned["final_pose"]["psi_deg"] == (
        pytest.approx(math.degrees(psi)))  # fmt: skip
    assert not p["fallen"] and not s3["fallen"]
    assert "pitch_err_max_deg" in p and "N_r_min" not in p and p["tau_w_peak"] == 2.0
    assert "pitch_err_max_deg" not in s3 and s3["tau_wheel_peak"] == 1.0
    assert s3["N_min_share_of_weight"] == pytest.approx(min(s3["N_r_min"], s3["N_l_min"]) / 100)
    blind = _trajectory(names3d, along, 0.0 * along, 0.0)
    blind[:, names3d.index("N_r")] = blind[:, names3d.index("N_l")] = math.nan
    r = _streamed(names3d, blind).result(weight=100.0)
    assert math.isnan(r["N_r_min"]) and math.isnan(r["N_min_share_of_weight"])
