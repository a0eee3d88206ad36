"""``twmm compare``'s table and overlay for every robot: one set of columns, "-" where a run
does not have a metric, the one figure overlaid (sim/cli/compare.py, without running)."""

from __future__ import annotations

import csv
import math

import numpy as np

from twmm_wbc.sim.cli.compare import COLUMNS, MISSING, _write_comparison


def _planar_log(n: int = 50) -> dict:
    t = np.linspace(0.0, 1.0, n)
    return {"t": t, "q0": 0.01 * t, "x": 0.1 * t, "dx": 0.1 + 0 * t, "x_cog": 0 * t,
            "z_cog": 0.3 + 0 * t, "q0_cmd": 0 * t, "x_cog_cmd": 0 * t,
            "z_cog_cmd": np.full(n, np.nan), "v_cmd": np.full(n, np.nan)}  # fmt: skip


def _spatial_log(n: int = 50) -> dict:
    t = np.linspace(0.0, 1.0, n)
    return {"t": t, "x": 0.3 * t, "y": 0 * t, "q0": 0.01 * t, "v": 0.3 + 0 * t, "dpsi": 0 * t,
            "N_r": 70 + 0 * t, "N_l": 70 + 0 * t, "Fx_r": 0 * t, "Fy_r": 0 * t, "Fx_l": 0 * t,
            "Fy_l": 0 * t, "v_cmd": 0.3 + 0 * t, "w_cmd": 0 * t, "q0_cmd": 0 * t}  # fmt: skip


def _read(folder):
    with open(folder / "comparison.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_every_robot_s_table_has_the_same_columns(tmp_path):
    """A planar comparison and a 3D one: the same header (COLUMNS); a metric a run does not
    have is "-" in comparison.md and an empty cell in comparison.csv; both get overlay.png."""
    planar = {"run": "pd/cog", "status": "balanced", "pitch_err_max_deg": 0.1,
              "tau_w_peak": 3.0, "fallen": False, "t_end": 1.0, "step_us": 50.0}  # fmt: skip
    spatial = {"run": "pd/cog", "status": "balanced", "pitch_err_max_deg": 0.2,
               "w_err_rms": 0.01, "tau_wheel_peak": 2.0, "q0_max_abs_deg": 0.6,
               "cog_err_rms_mm": None, "fallen": False, "t_end": 1.0,
               "step_us": 80.0}  # fmt: skip
    for name, row, log in (("p", planar, _planar_log()), ("s", spatial, _spatial_log())):
        folder = tmp_path / name
        folder.mkdir()
        _write_comparison(folder, name, [row], {row["run"]: log}, mu=0.8 if name == "s" else None)
        (read,) = _read(folder)
        assert tuple(read) == COLUMNS
        for key in COLUMNS:
            assert (read[key] == "") is (row.get(key) is None), key
        md = (folder / "comparison.md").read_text().splitlines()
        assert md[2] == "| " + " | ".join(COLUMNS) + " |"
        cells = [c.strip() for c in md[4].strip("|").split("|")]
        assert len(cells) == len(COLUMNS)
        assert [c == MISSING for c in cells] == [row.get(k) is None for k in COLUMNS]
        assert (folder / "overlay.png").stat().st_size > 10_000
    assert math.isclose(float(_read(tmp_path / "s")[0]["w_err_rms"]), 0.01)
