"""``twmm sweep`` end to end (issue 15): the CI-size model-errors study on a 2-worker
LocalCluster, its report, a worst case replayed by ``twmm run``, --resume, input errors (exit
2, nothing left behind), missing packages; a second sweep on a folder in use refused, Ctrl-C
(SIGINT to the process group, as a terminal sends it) with one line (issue 24); the full
501-point study slow-marked."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from cli_helpers import error_line, numeric_strings
from sweep_helpers import without_dask

from twmm_wbc.sim.cli import main
from twmm_wbc.sim.scenario.parse import tomllib
from twmm_wbc.sim.sweep.run_point import TIMING_COLUMNS
from twmm_wbc.sim.sweep.tomlwrite import dumps

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "sweeps"
TIMING = [name for name, _ in TIMING_COLUMNS]


def ci_spec(tmp_path: Path, samples: int = 4, duration: float = 3.0) -> Path:
    """model-errors.toml, fewer samples and shorter runs."""
    data = tomllib.loads((EXAMPLES / "model-errors.toml").read_text())
    data["samples"] = samples
    data["set"] = {"duration": duration}
    path = tmp_path / "me-ci.toml"
    path.write_text(dumps(data))
    return path


def per_controller(rows: list[dict]) -> dict[str, float]:
    out = {}
    for name in sorted({r["controller.balancer"] for r in rows}):
        mine = [r for r in rows if r["controller.balancer"] == name]
        out[name] = sum(r["status"] == "balanced" for r in mine) / len(mine)
    return out


def test_model_errors_ci_size_report_replay_and_resume(tmp_path, capsys, record_property):
    spec = ci_spec(tmp_path)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "2"]) == 0
    captured = capsys.readouterr()
    assert "dask dashboard:" in captured.err
    assert captured.out.strip().endswith(f"-> {out}")
    rows = pq.read_table(out / "rows.parquet").to_pylist()
    assert [r["point"] for r in rows] == list(range(12))
    assert {r["status"] for r in rows} <= {"balanced", "fallen", "sensor-fault"}
    assert all(r["t_end"] > 0 and r["seed"] > 0 for r in rows)
    record_property(
        "shown", f"survival per controller (CI size, 12 points): {per_controller(rows)}"
    )
    for png in ("survival.png", "metrics.png"):
        assert (out / png).stat().st_size > 1000
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") >= 2
    assert 'src="http' not in page and "<script" not in page  # opens offline
    assert "per controller.balancer" in page
    # the worst case replays with the same numbers
    worst = sorted((out / "worst").glob("point-*.toml"))
    assert 5 <= len(worst) <= 8  # 5 overall, and each balancer's worst if not among them
    balancers = {tomllib.loads(w.read_text())["controller"]["balancer"] for w in worst}
    assert balancers == {"backstepping", "pd", "lqr"}
    case = worst[0]
    point = int(case.stem.split("-")[1])
    row = next(r for r in rows if r["point"] == point)
    assert main(["run", str(case), "--out", str(tmp_path / "replay"), "--no-plot"]) == 0
    metrics = json.loads((tmp_path / "replay" / "run.json").read_text())["metrics"]
    for key, value in metrics.items():
        if isinstance(value, float):
            assert math.isclose(value, row[key], rel_tol=1e-12, abs_tol=1e-12), key
        elif value is None and key in row:
            assert row[key] is None or math.isnan(row[key]), key
    # resume: drop half the rows; --resume runs only those, and the result is the same
    table = pq.read_table(out / "rows.parquet")
    pq.write_table(table.filter(table.column("point").to_numpy() % 2 == 0), out / "rows.parquet")
    capsys.readouterr()
    assert main(["sweep", str(spec), "--out", str(out), "--resume", "--no-report"]) == 0
    assert "6 of 12 points to run (6 done)" in capsys.readouterr().err
    again = pq.read_table(out / "rows.parquet")
    assert again.drop_columns(TIMING).to_pylist() == table.drop_columns(TIMING).to_pylist()
    # a resume with another spec is refused
    (tmp_path / "other").mkdir()
    other = ci_spec(tmp_path / "other", samples=5)
    assert main(["sweep", str(other), "--out", str(out), "--resume"]) == 2
    assert "another spec" in error_line(capsys)


@pytest.mark.parametrize("axis, where", [
    ('path = "plant.masss"\nvalues = [1.0]', "scenario.plant: unknown key 'masss'"),
    ('path = "plant.payload"\nuniform = [0.5, 0.1]', "sweep.axes[0].uniform"),
    ('path = "controller.balancer"\nvalues = ["mpc"]', "scenario.controller.balancer"),
])  # fmt: skip
def test_a_bad_spec_exits_2_naming_the_key_path_and_writes_nothing(tmp_path, capsys, axis, where):
    spec = tmp_path / "bad.toml"
    spec.write_text(f'base = "exp1"\n[[axes]]\n{axis}\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 2
    assert where in error_line(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_bad_options_exit_2(tmp_path, capsys):
    spec = tmp_path / "ok.toml"
    spec.write_text('base = "exp1"\n[[axes]]\npath = "plant.payload"\nvalues = [0.0]\n')
    (tmp_path / "taken").mkdir()
    for argv, text in [(["--out", str(tmp_path / "taken")], "exists"),
                       (["--workers", "0"], "--workers"),
                       (["--scheduler", "tcp://127.0.0.1:1", "--workers", "2"], "not both"),
                       (["--scheduler", "tcp://127.0.0.1:1", "--dashboard-host", "::1"],
                        "--dashboard-host: a scheduler's"),
                       (["--dashboard-host", "a b"], "--dashboard-host: 'a b' does not resolve"),
                       (["--dashboard-host", "192.0.2.1"],
                        "--dashboard-host: cannot listen on '192.0.2.1': not an address of"),
                       (["--resume"], "--resume"),
                       (["--resume", "--out", str(tmp_path / "taken")], "no sweep")]:  # fmt: skip
        assert main(["sweep", str(spec), *argv]) == 2, argv
        assert text in error_line(capsys), argv
    assert main(["sweep", str(tmp_path / "missing.toml")]) == 2
    assert "not a file" in error_line(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.toml", "taken"]


def test_missing_packages_name_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow raises ImportError
    assert main(["sweep", str(tmp_path / "any.toml")]) == 2
    line = error_line(capsys)
    assert "pyarrow" in line and "pip install 'twmm-wbc[sweep]'" in line


@pytest.mark.slow
@pytest.mark.two_workers  # collected first: under -n 2 the other slow tests run beside it
def test_model_errors_full_501_points_on_two_workers(tmp_path, record_property):
    """The acceptance run: model-errors (the plant's robot drawn) on exp1 at full length,
    501 points. In-process through the library function, not ``main``: Ctrl-C propagates
    (a KeyboardInterrupt) and stops pytest, where ``main`` would turn it into exit 130. The
    survival line is printed after the run (tests/conftest.py), from an xdist worker too."""
    from twmm_wbc.sim.sweep.session import run_sweep
    from twmm_wbc.sim.sweep.spec import load_spec

    out = tmp_path / "full"
    result = run_sweep(load_spec(EXAMPLES / "model-errors.toml"), out, workers=2)
    assert result.ran == 501 and result.duplicates == []
    rows = pq.read_table(out / "rows.parquet").to_pylist()
    assert [r["point"] for r in rows] == list(range(501))
    assert not [r["error"] for r in rows if r["status"] == "error"]
    assert all(r["status"] != "balanced" or r["t_end"] == pytest.approx(12.0) for r in rows)
    survival = per_controller(rows)
    record_property(
        "shown",
        f"model-errors, 501 points: survival per controller {survival}; "
        f"worst {sorted(p.name for p in (out / 'worst').iterdir())}",
    )


@pytest.mark.parametrize("before, stop", [(2, None), (0, None), (1, signal.SIGTERM)])
def test_ctrl_c_keeps_the_finished_rows_or_leaves_nothing(tmp_path, capsys, monkeypatch, before,
                                                          stop):  # fmt: skip
    """Ctrl-C (or SIGTERM: ``stop``) after ``before`` rows: exit 130 (143); the rows stay as
    parts and the one line says how to resume; with none, the new folder is removed."""
    from twmm_wbc.sim.cli.app import Stopped
    from twmm_wbc.sim.sweep import table
    from twmm_wbc.sim.sweep.run_point import run_point

    def interrupted(client, points, on_row, name, progress=None):
        for p in list(points)[:before]:
            on_row(run_point(p, name))
        raise KeyboardInterrupt if stop is None else Stopped(stop)

    without_dask(monkeypatch, interrupted)
    spec = ci_spec(tmp_path, samples=2, duration=0.3)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out)]) == (130 if stop is None else 143)
    lines = capsys.readouterr().err.splitlines()
    assert lines[:1] == ["dask dashboard: not served (its pages need bokeh>=3.1: pip install "
                         "'twmm-wbc[sweep]')"]  # fmt: skip
    assert len(lines) == 3 and "points to run" in lines[1]
    what = "interrupted" if stop is None else "stopped by SIGTERM"
    if before:
        assert lines[2] == (f"twmm: {what}; {before} more rows kept in {out}; continue with: "
                            f"twmm sweep {spec} --out {out} --resume")  # fmt: skip
        assert table.done_points(out) == set(range(before))
        assert (out / "sweep.json").is_file() and not (out / "rows.parquet").exists()
    else:
        assert lines[2] == f"twmm: {what}; nothing was written" and not out.exists()


def test_a_taken_default_folder_and_a_full_disk_under_the_report(tmp_path, capsys, monkeypatch):
    """The clock frozen and sweeps/<name>-<time> taken by another sweep: this one claims
    <name>-<time>-2 and leaves the other alone. Its report then meets a full disk: one line
    naming the folder and the reason, exit status 2, no traceback."""
    import errno

    from twmm_wbc.sim.cli import common
    from twmm_wbc.sim.sweep import report
    from twmm_wbc.sim.sweep.run_point import run_point
    from twmm_wbc.sim.sweep.spec import load_spec

    def in_process(client, points, on_row, name, progress=None):
        for p in points:
            on_row(run_point(p, name))

    def full_disk(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    without_dask(monkeypatch, in_process)
    monkeypatch.setattr(report, "write_report", full_disk)
    monkeypatch.setattr(common, "timestamp", lambda: "20260101-120000")
    monkeypatch.chdir(tmp_path)
    spec = ci_spec(tmp_path, samples=1, duration=0.3)
    taken = Path("sweeps") / f"{load_spec(spec).name}-20260101-120000"
    taken.mkdir(parents=True)
    (taken / "sweep.json").write_text("{}")
    assert main(["sweep", str(spec)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    ours = taken.with_name(taken.name + "-2")
    assert err.strip().splitlines()[-1] == (
        f"twmm: error: --out: cannot write {ours}: No space left on device"
    )
    assert (taken / "sweep.json").read_text() == "{}"  # the other sweep's, untouched
    record = json.loads((ours / "sweep.json").read_text())
    assert numeric_strings(record) == [] and record["size"] == 3


def _stderr_lines(proc: subprocess.Popen) -> list[str]:
    """The lines ``proc`` writes on stderr, as they come (read by a thread)."""
    lines: list[str] = []

    def read():
        for line in proc.stderr:
            lines.append(line.rstrip("\n"))

    threading.Thread(target=read, daemon=True).start()
    return lines


def test_a_second_sweep_on_a_folder_in_use_is_refused_and_ctrl_c_says_one_line(tmp_path, capsys):
    spec = tmp_path / "long.toml"  # point 0 is short, the others run long (10 min each)
    spec.write_text('name = "long"\nbase = "exp1"\n[[axes]]\npath = "duration"\n'
                    "values = [0.3, 600.0, 600.0, 600.0]\n")  # fmt: skip
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "twmm_wbc.sim.cli", "sweep", str(spec), "--out",
                             str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)  # fmt: skip
    try:
        err = _stderr_lines(proc)
        deadline = time.monotonic() + 300
        while not any("points to run" in line for line in err) and proc.poll() is None:
            assert time.monotonic() < deadline, err
            time.sleep(0.2)
        assert proc.poll() is None, err
        for argv in (["--resume"], []):  # a resume, and a new sweep into the same folder
            assert main(["sweep", str(spec), "--out", str(out), *argv]) == 2
            assert error_line(capsys) == (f"twmm: error: --out: {out} is in use by another "
                                          f"sweep (pid {proc.pid})")  # fmt: skip
        time.sleep(3.0)  # the workers are in their warm-up or a point
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole process group
        assert proc.wait(120) == 130
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(30)
    time.sleep(0.2)  # the reader thread takes the last lines
    assert proc.stdout.read() == ""
    proc.stdout.close()
    assert err[0].startswith("dask dashboard: http://127.0.0.1:"), err
    assert err[1] == f"long: 4 of 4 points to run (0 done) -> {out}", err
    assert len(err) == 3, "\n".join(err)  # the one line, no worker's traceback
    kept = err[2].removeprefix("twmm: interrupted; ")
    assert kept == "nothing was written" or kept.endswith(
        f"rows kept in {out}; continue with: twmm sweep {spec} --out {out} --resume"
    ), err[2]
    assert out.exists() == (kept != "nothing was written")
