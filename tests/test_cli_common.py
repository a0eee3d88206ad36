"""What ``twmm run`` and ``twmm compare`` share: the controller flags -> the scenario's
[controller] keys, the one summary line, the progress bar and the output checks."""

from __future__ import annotations

import io
import re
import time

import pytest

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.sim.cli.common import (
    ProgressBar,
    apply_controller_flags,
    check_file_out,
    check_out,
    run_label,
    summary_line,
)
from twmm_wbc.sim.scenario.parse import load_scenario


@pytest.mark.parametrize(
    ("scenario", "given", "options"),
    [
        ("exp1", {}, {}),
        ("exp1", {"balancer": "pd", "arm_task": None}, {"balancer": "pd"}),
        ("exp1", {"arm_task": "cog-qp"}, {"arm_task": "cog-qp"}),
        ("exp1", {"arm_task": "cog-qp", "qp_backend": "osqp", "qp_fast": False},
         {"arm_task": "cog-qp", "qp_backend": "osqp", "qp_fast": False}),
        ("exp2", {"balancer": "lqr", "coupling": "model"},
         {"balancer": "lqr", "coupling": "model"}),
        ("exp2", {"arm_task": "cog-qp"}, {"arm_task": "cog-qp"}),  # applied, and recorded
    ],
)  # fmt: skip
def test_controller_flags_set_the_scenarios_controller_keys(scenario, given, options):
    """The flags given (None: not given) set those [controller] keys and no other."""
    sc = load_scenario(scenario)
    flagged = apply_controller_flags(given, sc)
    assert {k: flagged.controller[k] for k in options} == options
    assert all(flagged.controller[k] == v for k, v in sc.controller.items() if k not in options)
    if not options:
        assert flagged is sc


@pytest.mark.parametrize(
    ("given", "needle"),
    [
        ({"balancer": "mpc"}, "--balancer: 'mpc' is not one of backstepping, pd, lqr"),
        ({"arm_task": "ik"}, "--arm-task: 'ik'"),
        ({"coupling": "guess"}, "--coupling: 'guess'"),
        ({"arm_torque": "pid"}, "--arm-torque: 'pid'"),
        ({"qp_backend": "osqp"}, "--qp-backend: only the arm task 'cog-qp' uses a QP solver"),
        ({"arm_task": "hold"}, "scenario.commands.x_cog: the arm task 'hold' does not read"),
    ],
)
def test_controller_flags_refuse_what_would_not_run_as_asked(given, needle):
    with pytest.raises(TwmmInputError, match=re.escape(needle)):
        apply_controller_flags(given, load_scenario("exp1"))


def test_run_label_fills_in_the_scenario():
    sc = load_scenario("exp1")
    assert run_label(sc, {"balancer": "pd", "arm_task": "cog-qp"}) == "pd/cog-qp"
    assert run_label(sc, {}) == f"{sc.controller['balancer']}/{sc.controller['arm_task']}"


def test_summary_line_states_the_window_and_leaves_out_nan():
    m = {"settle_s": 1.0, "pitch_err_max_deg": 0.1234, "pitch_err_rms_deg": float("nan"),
         "cog_x_err_max_mm": 1.0, "cog_x_err_rms_mm": 0.5, "cog_z_err_max_mm": 0.25,
         "pitch_err_max_all_deg": 0.5, "cog_x_err_max_all_mm": 15.0,
         "cog_z_err_max_all_mm": None, "tau_w_peak": 1.5, "base_travel_m": -2.0,
         "fallen": False}  # fmt: skip
    assert summary_line("x", m) == (
        "x: balanced; after 1.0 s: pitch max 0.123 deg, CoG x max 1.00 mm, CoG x RMS 0.50 mm, "
        "CoG z max 0.25 mm; whole run: pitch max 0.500 deg, CoG x max 15.00 mm, "
        "peak tau_w 1.500 N m, travel -2.00 m"
    )
    assert summary_line("x", m, "sensor-fault", 2.499).startswith(
        "x: SENSOR-FAULT at 2.499 s; after 1.0 s: pitch max"
    )
    assert summary_line("x", dict(m, fallen=True)).startswith("x: FALLEN; after 1.0 s")


def test_summary_line_of_a_run_shorter_than_the_window():
    nan = float("nan")
    m = {"settle_s": 1.0, "pitch_err_max_deg": nan, "pitch_err_max_all_deg": 0.09,
         "tau_w_peak": 0.4, "base_travel_m": 0.0, "fallen": False,
         "metrics_note": "the run (0.5 s) is shorter than the 1.0 s settling window"}  # fmt: skip
    assert summary_line("s", m) == (
        "s: balanced; after 1.0 s: none, the run is shorter; whole run: pitch max 0.090 deg, "
        "peak tau_w 0.400 N m, travel 0.00 m"
    )


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_on_a_terminal_reaches_100_percent_with_the_time_left():
    stream = _Terminal()
    bar = ProgressBar("exp1", 12.0, stream=stream)
    for k in range(0, 12001, 100):
        bar(k / 12000)
    bar.done()
    text = stream.getvalue()
    assert "exp1: 100%" in text and "12.0/12.0 s simulated" in text
    assert re.search(r"\[\d\d:\d\d<\d\d:\d\d\]", text)  # elapsed < remaining
    assert bar.estimate is None or bar.estimate < 60  # too short to announce anything
    assert "estimated" not in text


def test_progress_elsewhere_draws_nothing_but_announces_a_long_run(monkeypatch):
    clock = iter([100.0, 100.02, 100.03])  # the wall clock [s] at each call
    monkeypatch.setattr(time, "perf_counter", lambda: next(clock))
    stream = io.StringIO()
    bar = ProgressBar("long", 7200.0, stream=stream, calibrate=0.01)
    bar(0.0)
    bar(0.0001)  # 0.72 s simulated in 20 ms: 200 s for the run
    bar(0.0002)
    bar.done()
    (line,) = stream.getvalue().splitlines()
    assert line == ("long: estimated wall time 3 min 20 s (7200 s simulated at 36.0 x real "
                    "time); Ctrl-C stops it and writes nothing")  # fmt: skip
    assert bar.estimate == pytest.approx(200.02)  # 20 ms elapsed + 1 / (0.005 of the run per s)


def test_check_out_refuses_what_cannot_be_created(tmp_path):
    (tmp_path / "afile").write_text("")
    (tmp_path / "taken").mkdir()
    check_out(tmp_path / "new" / "deeper" / "run")  # parents are created later
    with pytest.raises(TwmmInputError, match="afile is not a folder"):
        check_out(tmp_path / "afile" / "x")
    with pytest.raises(TwmmInputError, match="exists already"):
        check_out(tmp_path / "taken")
    with pytest.raises(TwmmInputError, match=r"--html: folder .* does not exist"):
        check_file_out(tmp_path / "missing" / "x.html", "--html")
    with pytest.raises(TwmmInputError, match="is a folder; give a file name"):
        check_file_out(tmp_path / "taken", "--html")


def test_progress_bar_says_once_that_numba_is_compiling_and_not_when_it_is_not():
    """Two kernels compiled in the block: one line, with the expected time; the wall-time
    estimate restarts after the compile. Kernels already compiled: nothing is said."""
    import numba

    @numba.njit
    def first(x):
        return x + 1.0

    @numba.njit
    def second(x):
        return x * 2.0

    stream = io.StringIO()
    bar = ProgressBar("turn", 37.7, stream=stream)
    bar(0.0)
    with bar.compiling("about 1-2 min"):
        first(1.0)
        second(1.0)
    (line,) = stream.getvalue().splitlines()
    assert line.startswith("turn: compiling the numba kernels, about 1-2 min")
    assert bar._start is None  # the estimate is calibrated from the next call, not over the compile
    quiet = io.StringIO()
    bar = ProgressBar("turn", 37.7, stream=quiet)
    with bar.compiling("about 1-2 min"):
        first(2.0)
        second(2.0)
    assert quiet.getvalue() == ""


@pytest.mark.slow  # compiles the planar kernels into an empty cache (10-30 s)
def test_a_first_run_says_it_compiles_and_a_second_does_not(tmp_path):
    """twmm run with an empty NUMBA_CACHE_DIR says that numba compiles, once, with the planar
    estimate; the next run, on the cache the first one wrote, says nothing of it."""
    import os
    import subprocess
    import sys

    from twmm_wbc.sim.cli.common import COMPILE_TIME_PLANAR

    (tmp_path / "short.toml").write_text('name = "short"\nduration = 0.2\n')
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("TWMM_NO_JIT", None)

    def run(out: str) -> str:
        res = subprocess.run([sys.executable, "-m", "twmm_wbc.sim.cli", "run", "short.toml",
                              "--out", out, "--no-plot"], cwd=tmp_path, env=env,
                             capture_output=True, text=True, timeout=900)  # fmt: skip
        assert res.returncode == 0, res.stderr
        return res.stderr

    cold = run("cold")
    assert cold.count("compiling the numba kernels") == 1, cold
    assert f"short: compiling the numba kernels, {COMPILE_TIME_PLANAR}" in cold
    assert "compiling" not in run("warm")


def test_the_one_summary_line_of_a_3d_run_is_the_3d_runners_line():
    """The summary line of runs on the 3D plant (a controlled one with waypoints, an open-loop
    one ending in lift-off), from their run.json metrics, as ``twmm run`` printed them before
    the run jobs were one (``sim/cli/run3d.py``'s ``summary_line3d``, recorded)."""
    import json
    from pathlib import Path

    recorded = Path(__file__).resolve().parent / "data" / "summary-lines-3d.json"
    for run in json.loads(recorded.read_text()):
        assert summary_line(run["name"], run["metrics"]) == run["line"]
