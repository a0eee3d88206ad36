"""``twmm compare`` end to end (issue 5 acceptance): table, plot, exit status 2."""

from __future__ import annotations

import errno
import subprocess
import sys
from pathlib import Path

import pytest

from twmm_wbc.sim.cli import main

pytestmark = pytest.mark.slow


def test_bad_options_exit_2(tmp_path):
    assert main(["compare", "exp1", "--arm-task", "cog,mpc", "--out", str(tmp_path / "c")]) == 2
    assert main(["compare", "exp1", "--balancer", "pd,", "--qp-backend", "osqp",
                 "--out", str(tmp_path / "c")]) == 2  # fmt: skip
    assert not (tmp_path / "c").exists()


def test_compare_writes_table_and_plot(tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", "exp1", "--arm-task", "cog,cog-qp", "--out", str(out)]) == 0
    md = (out / "comparison.md").read_text()
    assert "backstepping/cog " in md and "backstepping/cog-qp" in md
    rows = (out / "comparison.csv").read_text().strip().splitlines()
    assert len(rows) == 3 and rows[0].startswith("run,")
    assert (out / "overlay.png").stat().st_size > 10_000
    header = rows[0].split(",")
    assert "status" in header and "pitch_err_max_all_deg" in header


def test_compare_with_and_without_the_estimator(tmp_path):
    """--estimator none,auto: the same scenario side by side, labelled by the estimator; on
    a robot with an unknown payload the estimator's run holds the CoG closer."""
    from importlib import resources

    exp1 = resources.files("twmm_wbc.sim").joinpath("scenarios/exp1.toml").read_text()
    sc = tmp_path / "payload.toml"
    sc.write_text(
        exp1.replace('name = "exp1"', 'name = "exp1-payload"') + "\n[plant]\npayload = 0.5\n"
    )
    out = tmp_path / "cmp"
    assert main(["compare", str(sc), "--estimator", "none,auto", "--out", str(out)]) == 0
    rows = (out / "comparison.csv").read_text().strip().splitlines()
    header = rows[0].split(",")
    by_run = {r.split(",")[0]: dict(zip(header, r.split(","), strict=True)) for r in rows[1:]}
    assert set(by_run) == {"backstepping/cog/none", "backstepping/cog/auto"}
    rms = {k: float(v["cog_x_err_rms_mm"]) for k, v in by_run.items()}
    assert rms["backstepping/cog/auto"] < 0.2 * rms["backstepping/cog/none"]
    assert (
        main(["compare", str(sc), "--estimator", "none,kalman", "--out", str(tmp_path / "x")]) == 2
    )


def test_an_unwritable_out_is_refused_before_the_runs(tmp_path):
    """Through the console script: a folder under a regular file (root cannot create it
    either) is refused at once, not after two 600 s runs."""
    (tmp_path / "long.toml").write_text("duration = 600.0\n")  # minutes for the two runs
    (tmp_path / "afile").write_text("")
    res = subprocess.run([str(Path(sys.executable).with_name("twmm")), "compare", "long.toml",
                          "--balancer", "pd,lqr", "--out", "afile/c"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=30)  # fmt: skip
    assert res.returncode == 2 and res.stdout == "" and "Traceback" not in res.stderr
    assert res.stderr.strip().splitlines() == [
        "twmm: error: --out: cannot create afile/c: afile is not a folder"
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "long.toml"]


def test_a_write_error_is_one_line_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    from twmm_wbc.sim.view import plots

    def full_disk(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(plots, "plot_overlay", full_disk)
    (tmp_path / "sc.toml").write_text("duration = 1.5\n")
    out = tmp_path / "runs" / "cmp"
    assert main(["compare", str(tmp_path / "sc.toml"), "--balancer", "pd,lqr",
                 "--out", str(out)]) == 2  # fmt: skip
    stdout, stderr = capsys.readouterr()
    assert stdout.count("balanced;") == 2  # the summary line of each run, printed as it ended
    # (on a cold numba cache the first run says it compiles, a line of its own before it)
    lines = [
        ln for ln in stderr.strip().splitlines() if ": compiling the numba kernels, " not in ln
    ]
    assert lines == [
        f"twmm: error: --out: cannot write {out / 'overlay.png'}: No space left on device"
    ]
    assert [p.name for p in tmp_path.iterdir()] == ["sc.toml"]


Z1_HELD = """robot = "z1"
duration = 0.6
[initial]
q0_deg = "equilibrium"
q_deg = [0.0, 85.0, -82.5, 0.0, 0.0, 0.0]
[commands]
v = 0.0
"""


def test_compare_runs_the_balancers_of_a_3d_scenario(tmp_path, capsys):
    path = tmp_path / "z1.toml"
    path.write_text(Z1_HELD)
    out = tmp_path / "cmp"
    assert main(["compare", str(path), "--balancer", "backstepping,lqr", "--out", str(out)]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if "/cog: " in ln]
    assert [ln.split(":")[0] for ln in lines] == ["backstepping/cog", "lqr/cog"]
    rows = (out / "comparison.csv").read_text().strip().splitlines()
    header, *body = (r.split(",") for r in rows)
    assert len(body) == 2 and "pitch_err_max_deg" in header
    pitch = [float(r[header.index("pitch_err_max_deg")]) for r in body]
    assert all(0.0 < p < 0.5 for p in pitch) and pitch[0] != pitch[1]  # two controllers
    assert (out / "overlay.png").stat().st_size > 10_000


def test_compare_refuses_an_open_loop_3d_scenario_naming_the_flag(tmp_path, capsys):
    path = tmp_path / "torque.toml"
    path.write_text('robot = "z1"\nduration = 0.5\n[commands]\ntau_r = 0.0\n')
    out = tmp_path / "cmp"
    assert main(["compare", str(path), "--balancer", "pd", "--out", str(out)]) == 2
    assert "--balancer: sets the controller; this 3D scenario is an open-loop" in (
        capsys.readouterr().err
    )
    assert not out.exists()
