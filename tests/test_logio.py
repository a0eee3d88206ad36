"""Run outputs: CSV round trip and atomic folders."""

from __future__ import annotations

import json

import numpy as np
import pytest

from twmm_wbc.sim.logio import read_csv, write_run
from twmm_wbc.sim.runner import RunLog


def small_log():
    t = np.arange(5) * 1e-3
    return RunLog(columns={"t": t, "q0": np.sin(t), "x_cog_cmd": np.full(5, np.nan)})


def test_csv_round_trip_and_json(tmp_path):
    out = write_run(tmp_path / "run", small_log(), {"metrics": {"a": 1.5, "b": float("nan")}})
    cols = read_csv(out / "trajectory.csv")
    np.testing.assert_array_equal(cols["q0"], np.sin(np.arange(5) * 1e-3))
    assert np.all(np.isnan(cols["x_cog_cmd"]))
    info = json.loads((out / "run.json").read_text())
    assert info["metrics"]["a"] == 1.5 and "pin" in info["versions"]


def test_failure_leaves_no_folder(tmp_path):
    def boom(tmp):
        (tmp / "figure.png").write_text("half")
        raise RuntimeError("plot failed")

    with pytest.raises(RuntimeError):
        write_run(tmp_path / "run", small_log(), {}, boom)
    assert list(tmp_path.iterdir()) == []


def test_existing_folder_is_refused(tmp_path):
    (tmp_path / "run").mkdir()
    with pytest.raises(FileExistsError, match="exists"):
        write_run(tmp_path / "run", small_log(), {})
