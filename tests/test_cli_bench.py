"""``twmm bench`` (and ``bench/bench_plant.py``): the report, its JSON, exit status 2."""

from __future__ import annotations

import ast
import errno
import json
import subprocess
import sys
from pathlib import Path

from cli_helpers import error_line, numeric_strings

from twmm_wbc.sim.cli import main

REPO = Path(__file__).resolve().parent.parent


def test_bench_quick_writes_json(tmp_path, capsys):
    path = tmp_path / "b.json"
    assert main(["bench", "--quick", "--json", str(path)]) == 0
    rep = json.loads(path.read_text())
    assert numeric_strings(rep) == []  # numbers as numbers
    for name in ("plant_step", "pin_aba", "pin_computeMinverse"):
        b = rep["benchmarks"][name]
        assert b["median_us"] > 0 and b["min_us"] > 0
        assert b["min_us"] <= b["median_us"]
    assert rep["ratios_of_medians"]["plant_step/pin_aba"] > 0
    assert rep["benchmarks"]["plant_step"]["max_substeps"] >= 1
    # the stopped path is timed with its joint held on the stop all along
    assert rep["benchmarks"]["plant_step_at_stop"]["at_stop"] == [0]
    # everything issue 6 asks for is there, each with a time
    bench = rep["benchmarks"]
    wanted = ["controller_step_cog_wpi", "controller_step_cog_qp_fast_daqp",
              "controller_step_cog_qp_daqp", "controller_step_cog_qp_osqp",
              "closed_loop_exp1_tick", "pin_computeAllTerms", "scaling_cog_wpi_3dof",
              "scaling_cog_wpi_7dof", "plant_step_constrained"]  # fmt: skip
    for name in wanted:
        assert bench[name]["median_us"] > 0, name
    assert rep["closed_loop_real_time_factor"] > 0
    # the controller benchmarks replay a run that balanced, and the QPs solved it (not the
    # fallback): the times are of the normal path
    for name, b in bench.items():
        if name.startswith(("controller_step", "scaling_")):
            assert b["fallen"] is False, name
        if "qp_status" in b:
            assert b["qp_status"] == {"optimal": b["ticks"]}, name
    assert bench["closed_loop_exp1_tick"]["fallen"] is False
    # issue 20: each runner is timed on its bare loop's robot and command, which it balances
    assert bench["runner3d_tick_z1"]["fallen"] is False
    assert bench["closed_loop3d_tick_z1"]["fallen"] is False
    for pair in ("runner_exp1_tick/closed_loop_exp1_tick",
                 "runner3d_tick_z1/closed_loop3d_tick_z1"):  # fmt: skip
        assert rep["ratios_of_medians"][pair] > 0, pair
    import importlib.util

    if importlib.util.find_spec("pink") is not None:  # the 'bench' extra (CI installs it)
        assert bench["pink_solve_ik_daqp"]["median_us"] > 0
        assert "controller_step_cog_wpi/pink_solve_ik_daqp" in rep["ratios_of_medians"]
    else:
        assert "pink_solve_ik_daqp" in rep["skipped"]
    out = capsys.readouterr().out
    assert "plant_step" in out and "pin_aba" in out
    assert "x floor" in out.splitlines()[2] and "x Pink" in out.splitlines()[2]  # ratio columns
    assert [p.name for p in tmp_path.iterdir()] == ["b.json"]  # no temporary file left


def test_bench_json_into_missing_directory_exits_2(tmp_path, capsys):
    path = tmp_path / "missing" / "b.json"
    assert main(["bench", "--quick", "--json", str(path)]) == 2
    assert "does not exist" in error_line(capsys)
    assert not path.parent.exists()


def test_bench_plant_script_runs_twmm_bench(tmp_path):
    path = tmp_path / "missing" / "b.json"
    res = subprocess.run(
        [sys.executable, str(REPO / "bench" / "bench_plant.py"), "--json", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2
    assert res.stdout == ""
    assert res.stderr.strip().splitlines() == [
        f"twmm: error: --json: directory {str(path.parent)!r} does not exist"
    ]


def test_bench_package_has_no_command_line():
    import twmm_wbc.sim.bench as bench

    for f in Path(bench.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                assert "argparse" not in [a.name for a in node.names], f.name
            elif isinstance(node, ast.ImportFrom):
                assert node.module != "argparse", f.name
    for name in ("run", "format_report", "write_json", "BENCHMARKS"):
        assert hasattr(bench, name), name


def test_bench_json_write_error_is_one_line(tmp_path, capsys, monkeypatch):
    import twmm_wbc.sim.bench as bench

    def full_disk(report, path):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(bench, "run", lambda quick, rounds: {"benchmarks": {}})
    monkeypatch.setattr(bench, "write_json", full_disk)
    path = tmp_path / "b.json"
    assert main(["bench", "--quick", "--json", str(path)]) == 2
    assert (
        error_line(capsys) == f"twmm: error: --json: cannot write {path}: No space left on device"
    )
    assert list(tmp_path.iterdir()) == []
