"""``twmm run`` end to end (issue 5 acceptance): outputs, metrics, exit status 2; issue 11:
outputs checked before the run, write errors, Ctrl-C, short runs, sensor faults, live view."""

from __future__ import annotations

import errno
import json
import math
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import ClassVar

import pytest
from cli_helpers import error_line, interrupt, kept_live_view, numeric_strings

from twmm_wbc.sim.cli import main
from twmm_wbc.sim.cli.execute import RealTimePacer
from twmm_wbc.sim.run.logio import read_csv
from twmm_wbc.sim.run.metrics import compute_metrics

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("name", ["exp1", "exp2", "exp3"])
def test_run_builtin_writes_outputs_and_metrics_match(tmp_path, capsys, name):
    out = tmp_path / name
    html = tmp_path / f"{name}.html"
    extra = ["--html", str(html)] if name == "exp1" else []
    assert main(["run", name, "--out", str(out), *extra]) == 0
    for f in ("trajectory.csv", "run.json", "figure.png"):
        assert (out / f).stat().st_size > 0
    if extra:
        assert "MeshCat.Viewer" in html.read_text()
    info = json.loads((out / "run.json").read_text())
    cols = read_csv(out / "trajectory.csv")
    again = compute_metrics(cols)
    # the record leads with the run's outcome, from its log (the columns do not carry it)
    outcome = {"status": "balanced", "t_end": cols["t"][-1], "wheel": None}
    assert list(info["metrics"])[:3] == list(outcome)
    assert info["metrics"]["status"] == info["status"] == outcome["status"]
    assert info["metrics"]["t_end"] == pytest.approx(outcome["t_end"], abs=1e-9)
    assert info["metrics"]["wheel"] is None  # no wheel slipped or lifted off
    assert info["metrics"].keys() - outcome.keys() == again.keys()
    for key, value in again.items():
        if isinstance(value, float) and value != value:
            assert info["metrics"][key] is None, key  # null, never the string "nan"
        elif isinstance(value, float):
            assert info["metrics"][key] == pytest.approx(value, rel=1e-12), key
        else:
            assert info["metrics"][key] == value, key
    assert info["scenario"]["name"] == name and "pin" in info["versions"]
    assert info["status"] == "balanced" and info["rows"] == len(cols["t"])
    assert info["figure_stride"] == 1 and info["sensor_fault_count"] == 0
    assert info["metrics"]["settle_s"] == 1.0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith(f"{name}: balanced; after 1.0 s: pitch max") and "whole run:" in line


@pytest.mark.parametrize(
    "text, path",
    [
        ('duration = 5\n[controller]\nbalancr = "pd"\n', "scenario.controller"),
        ("duration = -5\n", "scenario.duration"),
        ('duration = 5\n[commands]\nq0 = { kind = "sine", amplitude = "big", unit = "deg", '
         "frequency = 0.1 }\n", "scenario.commands.q0.amplitude"),
    ],
)  # fmt: skip
def test_bad_scenario_exits_2_and_writes_nothing(tmp_path, capsys, text, path):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("twmm: error: ") and path in err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_bad_options_exit_2(tmp_path):
    assert main(["run", "exp1", "--balancer", "mpc", "--out", str(tmp_path / "o")]) == 2
    # a QP option without the QP arm task would silently do nothing: refused
    assert main(["run", "exp1", "--qp-backend", "osqp", "--out", str(tmp_path / "o")]) == 2
    assert main(["run", "exp2", "--no-qp-fast", "--out", str(tmp_path / "o")]) == 2
    (tmp_path / "taken").mkdir()
    assert main(["run", "exp1", "--out", str(tmp_path / "taken")]) == 2
    assert not (tmp_path / "o").exists()


TWMM = Path(sys.executable).with_name("twmm")


def twmm(*args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    """The console script in a subprocess (no terminal: no progress bar)."""
    return subprocess.run([str(TWMM), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)  # fmt: skip


def one_error_line(res: subprocess.CompletedProcess) -> str:
    assert res.returncode == 2, res.stderr
    assert res.stdout == "" and "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("twmm: error: "), res.stderr
    return lines[0]


def long_scenario(folder: Path, duration: float = 600.0) -> Path:
    """A scenario that runs for a minute or more (600 s, against the loader's 4 h): a check made
    after it would time out the test."""
    path = folder / "long.toml"
    path.write_text(f'name = "long"\nduration = {duration}\n[commands]\nv = 0.0\n')
    return path


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--out", "afile/x"], "twmm: error: --out: cannot create afile/x: afile is not a folder"),
        (["--out", "afile/x/y/z"], "--out: cannot create afile/x/y/z: afile is not a folder"),
        (["--html", "afile/x.html", "--out", "o"],
         "twmm: error: --html: cannot write afile/x.html: afile is not a folder"),
        (["--html", "missing/x.html", "--out", "o"], "--html: folder missing does not exist"),
        (["--html", ".", "--out", "o"], "--html: . is a folder; give a file name"),
    ],
)  # fmt: skip
def test_an_output_that_cannot_be_written_is_refused_before_the_run(tmp_path, args, needle):
    """A path under a regular file cannot be created, not even by root: refused at once (the
    600 s scenario would time out the test if it ran first), nothing left behind."""
    long_scenario(tmp_path)
    (tmp_path / "afile").write_text("")
    res = twmm("run", "long.toml", *args, cwd=tmp_path, timeout=30)
    assert needle in one_error_line(res)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "long.toml"]


class _FullDisk:
    """A file whose writes fail as on a full disk (the OSError names no file)."""

    def __init__(self, f):
        self.f = f

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.f.close()

    def write(self, text):
        raise OSError(errno.ENOSPC, "No space left on device")

    def close(self):
        self.f.close()


def _fail_on_call(n: int, real):
    """A replacement for ``real`` that raises ENOSPC on its n-th call (no file name)."""
    calls = [0]

    def fake(*args, **kwargs):
        calls[0] += 1
        if calls[0] >= n:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(*args, **kwargs)

    return fake


@pytest.mark.parametrize("where", ["trajectory", "run.json", "figure", "html"])
def test_a_full_disk_is_one_line_and_leaves_nothing(tmp_path, capsys, monkeypatch, where):
    from twmm_wbc.sim.run import logio
    from twmm_wbc.sim.view import plots, viewer

    if where == "trajectory":  # the disk fills up while the trajectory streams
        write = logio.TrajectoryWriter.write

        def write_to_a_full_disk(self, block):
            if self.rows:  # the second block on
                self._file = _FullDisk(self._file)
            write(self, block)

        monkeypatch.setattr(logio.TrajectoryWriter, "write", write_to_a_full_disk)
        needle = f"--out: cannot write {tmp_path / 'runs' / 'o' / 'trajectory.csv'}: No space"
    elif where == "run.json":  # the file opens, its text does not fit

        def open_on_a_full_disk(path, *args, **kwargs):
            f = open(path, *args, **kwargs)
            return _FullDisk(f) if str(path).endswith("run.json") else f

        monkeypatch.setattr(logio, "open", open_on_a_full_disk, raising=False)
        needle = f"--out: cannot write {tmp_path / 'runs' / 'o' / 'run.json'}: No space"
    elif where == "figure":
        monkeypatch.setattr(plots, "plot_run", _fail_on_call(1, None))
        needle = f"--out: cannot write {tmp_path / 'runs' / 'o' / 'figure.png'}: No space"
    else:
        monkeypatch.setattr(viewer, "record_html", _fail_on_call(1, None))
        needle = f"--html: cannot write {tmp_path / 'x.html'}: No space left on device"
    sc = tmp_path / "sc.toml"
    sc.write_text("duration = 5.0\n")
    argv = [
        "run",
        str(sc),
        "--out",
        str(tmp_path / "runs" / "o"),
        "--html",
        str(tmp_path / "x.html"),
    ]
    assert main(argv) == 2
    assert needle in error_line(capsys)
    assert [p.name for p in tmp_path.iterdir()] == ["sc.toml"]  # not even runs/


@pytest.mark.parametrize(
    ("signum", "status", "line"),
    [
        (signal.SIGINT, 130, "twmm: interrupted; nothing was written"),
        (signal.SIGTERM, 143, "twmm: stopped by SIGTERM; nothing was written"),
    ],
)
def test_ctrl_c_stops_cleanly_and_leaves_nothing(tmp_path, signum, status, line):
    """A long run (600 s through the QP solved by qpsolvers: minutes of wall time) says its
    expected wall time on stderr first; SIGINT (Ctrl-C) then stops it: one line, exit status
    130, no traceback, no output folder, no staging folder. SIGTERM likewise, status 143."""
    long_scenario(tmp_path)
    slow = ["--arm-task", "cog-qp", "--qp-backend", "osqp", "--no-qp-fast"]
    proc = subprocess.Popen([str(TWMM), "run", "long.toml", "--out", "o", *slow], cwd=tmp_path,
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        ready, _, _ = select.select([proc.stderr], [], [], 60.0)
        assert ready, "no estimate of the wall time on stderr within 60 s"
        first = proc.stderr.readline()  # the estimate, once the run has been measured
        assert first.startswith("long: estimated wall time "), first
        assert "(600 s simulated at " in first
        assert list(tmp_path.glob(".o.*/trajectory.csv"))  # streaming into the staging folder
        time.sleep(1.0)
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == status, err
    assert "Traceback" not in err and out == ""
    assert err.strip().splitlines() == [line]
    assert [p.name for p in tmp_path.iterdir()] == ["long.toml"]


def test_a_run_shorter_than_the_settling_window(tmp_path, capsys):
    sc = tmp_path / "short.toml"
    sc.write_text("duration = 0.5\n")
    assert main(["run", str(sc), "--out", str(tmp_path / "o"), "--no-plot"]) == 0
    info = json.loads((tmp_path / "o" / "run.json").read_text())
    m = info["metrics"]
    assert m["pitch_err_max_deg"] is None and m["cog_x_err_rms_mm"] is None
    assert m["metrics_note"].startswith("the run (0.5 s) is shorter than the 1.0 s settling")
    assert m["pitch_err_max_all_deg"] > 0 and m["tau_w_peak"] > 0
    assert '"nan"' not in (tmp_path / "o" / "run.json").read_text()
    line = capsys.readouterr().out.strip()
    assert line.startswith("short: balanced; after 1.0 s: none, the run is shorter; whole run: "
                           "pitch max ")  # fmt: skip


def test_a_sensor_fault_ends_the_run_and_run_json_says_so(tmp_path, capsys, monkeypatch):
    from twmm_wbc.control.measurement_guard import GuardConfig
    from twmm_wbc.sim.cli import run as run_cmd
    from twmm_wbc.sim.run.sensors import PitchSensor, SignalSpec

    real = run_cmd.run_scenario
    dead = SignalSpec(dropouts=((0.05, 0.01), (2.0, 100.0)))  # a glitch, then a dead sensor
    fault_time = GuardConfig().fault_time  # [s] of bad samples before the latch

    def with_dead_sensor(sc, **kwargs):
        return real(sc, sensor=PitchSensor(q0=dead, dq0=dead), **kwargs)

    monkeypatch.setattr(run_cmd, "run_scenario", with_dead_sensor)
    assert main(["run", "exp1", "--out", str(tmp_path / "o"), "--no-plot"]) == 0
    info = json.loads((tmp_path / "o" / "run.json").read_text())
    assert info["status"] == "sensor-fault" and info["fallen"] is False
    assert 1.99 + fault_time <= info["t_end"] <= 2.02 + fault_time
    assert info["sensor_fault_count"] == 2
    glitch, dead_one = info["sensor_faults"]
    assert glitch["t"] == pytest.approx(0.05) and glitch["duration"] == pytest.approx(0.01)
    assert glitch["kind"] == "non-finite" and glitch["fields"] == "q0, dq0"
    assert dead_one["t"] == pytest.approx(2.0) and dead_one["duration"] > fault_time
    assert capsys.readouterr().out.startswith("exp1: SENSOR-FAULT at 2.")


def test_run_json_records_what_ran(tmp_path):
    """The flags reach the controller and run.json records its configuration, with the QP
    solver the arm task used; the step time is the steady one, the first ticks apart."""
    out = tmp_path / "o"
    argv = ["run", "exp1", "--out", str(out), "--no-plot", "--arm-task", "cog-qp",
            "--qp-backend", "daqp", "--no-qp-fast", "--balancer", "lqr"]  # fmt: skip
    assert main(argv) == 0
    info = json.loads((out / "run.json").read_text())
    c = info["controller"]
    ran = (c["arm_task"], c["qp_backend"], c["qp_fast"], c["balancer"])
    assert ran == ("cog-qp", "daqp", False, "lqr")
    assert c["arm_task_solver"] == "qp:daqp"
    assert info["controller_first_ticks"] == 100 and info["controller_first_ticks_ms"] > 0
    assert 0 < info["mean_controller_step_us"] < 1e5
    assert main(["run", "exp2", "--out", str(tmp_path / "p"), "--no-plot"]) == 0
    c = json.loads((tmp_path / "p" / "run.json").read_text())["controller"]
    assert c["arm_task"] == "hold" and c["arm_task_solver"] is None


def test_fast_needs_meshcat(tmp_path, capsys):
    assert main(["run", "exp1", "--fast", "--out", str(tmp_path / "o")]) == 2
    assert "--fast: only --meshcat plays at real time" in error_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_real_time_pacer_waits_for_the_wall_clock():
    from twmm_wbc.sim.cli.execute import RealTimePacer

    now = [100.0]
    slept, seen = [], []

    def sleep(s):
        slept.append(s)
        now[0] += s

    pace = RealTimePacer(seen.append, clock=lambda: now[0], sleep=sleep)
    for k in range(11):  # 10 ms of simulated time, computed in no time
        pace({"t": k * 1e-3})
    assert len(seen) == 11 and 100.010 - pace.slack <= now[0] <= 100.010
    assert slept and all(s > pace.slack for s in slept)
    before = now[0] + 1.0
    now[0] = before  # a run slower than real time is not slowed further
    pace({"t": 0.011})
    assert now[0] == before


def _meshcat_scenario(tmp_path: Path, duration: float) -> None:
    (tmp_path / "sc.toml").write_text(f'name = "sc"\nduration = {duration}\n')


def test_meshcat_prints_its_url_once_and_a_script_does_not_wait(tmp_path):
    """No terminal on stdin and no --wait: the server ends with the run (a script or a test
    never hangs), the URL printed once, the outputs written."""
    _meshcat_scenario(tmp_path, 0.5)
    res = twmm("run", "sc.toml", "--meshcat", "--no-plot", "--out", "o", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    text = res.stdout + res.stderr
    assert text.count("http://127.0.0.1:") == 1 and "meshcat: http://127.0.0.1:" in text, text
    assert "run done; serving" not in text and "Traceback" not in text
    assert (tmp_path / "o" / "run.json").is_file()


class _FakeClockPacer(RealTimePacer):
    """The CLI's pacer on a fake clock: it records that it was built and what it waited."""

    made: ClassVar[list[_FakeClockPacer]] = []

    def __init__(self, on_tick):
        self.now = 0.0
        self.frames = 0

        def counted(row):
            self.frames += 1
            on_tick(row)

        super().__init__(counted, clock=lambda: self.now, sleep=self._sleep)
        self.made.append(self)

    def _sleep(self, seconds: float) -> None:
        self.now += seconds


@pytest.mark.parametrize("fast", [False, True])
def test_meshcat_is_paced_at_real_time_unless_fast(tmp_path, monkeypatch, fast):
    """--meshcat wraps the viewer in the real-time pacer (every tick goes through it, and it
    waits the simulated time out on its clock); --fast gives the viewer the ticks directly."""
    from twmm_wbc.sim.cli import execute as run_cmd

    _FakeClockPacer.made = []
    monkeypatch.setattr(run_cmd, "RealTimePacer", _FakeClockPacer)
    _meshcat_scenario(tmp_path, 0.5)
    flags = ["--fast"] if fast else []
    argv = ["run", str(tmp_path / "sc.toml"), "--meshcat", "--wait", "0", "--no-plot",
            "--out", str(tmp_path / "o"), *flags]  # fmt: skip
    assert main(argv) == 0
    rows = len(read_csv(tmp_path / "o" / "trajectory.csv")["t"])
    if fast:
        assert _FakeClockPacer.made == []
    else:
        (pacer,) = _FakeClockPacer.made
        assert pacer.frames == rows  # every tick, through the pacer
        assert 0.5 - pacer.slack <= pacer.now <= 0.5 + 1e-9  # the 0.5 s played out


def test_live_tick_paces_the_viewer_unless_fast():
    from twmm_wbc.sim.cli.execute import live_tick

    seen = []
    assert live_tick(seen.append, fast=True) == seen.append
    paced = live_tick(seen.append, fast=False)
    assert isinstance(paced, RealTimePacer) and paced.on_tick == seen.append


class _Live:
    """A stand-in viewer for keep_serving: its URL and a server that ends after ``life``."""

    url = "http://127.0.0.1:7000/static/"

    def __init__(self, life: float = math.inf):
        self.life, self.now = life, 0.0

    def alive(self) -> bool:
        return self.now < self.life

    def sleep(self, seconds: float) -> None:
        self.now += seconds


@pytest.mark.parametrize(
    ("seconds", "life", "waited", "said"),
    [
        (0.0, math.inf, 0.0, ""),
        (2.0, math.inf, 2.0, "for 2 s (Ctrl-C stops it sooner)"),
        (math.inf, 3.0, 3.0, "press Ctrl-C to stop"),  # until the server ends
    ],
)
def test_keep_serving_waits_as_told(capsys, seconds, life, waited, said):
    from twmm_wbc.sim.cli.execute import keep_serving

    live = _Live(life)
    keep_serving(live, seconds, clock=lambda: live.now, sleep=live.sleep)
    assert live.now == pytest.approx(waited)
    err = capsys.readouterr().err
    if said:
        assert err.startswith(f"meshcat: run done; serving {live.url} - {said}\n"), err
    else:
        assert err == ""
    assert ("the server has ended" in err) == math.isfinite(life)


def test_keep_serving_stops_quietly_on_ctrl_c(capsys):
    from twmm_wbc.sim.cli.execute import keep_serving

    live = _Live()

    def interrupted(seconds):
        raise KeyboardInterrupt

    keep_serving(live, math.inf, clock=lambda: 0.0, sleep=interrupted)  # returns, no raise
    assert capsys.readouterr().err.count("\n") == 2  # the serving line, then a line end


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def test_meshcat_wait_serves_after_the_run_until_ctrl_c(tmp_path):
    """--wait inf: after the run (outputs written) the server still answers, until Ctrl-C,
    which ends twmm with status 0 and stops the server."""
    import urllib.request

    _meshcat_scenario(tmp_path, 0.3)
    with kept_live_view(tmp_path, "sc.toml", timeout=120.0) as (proc, url, said):
        assert url.startswith("http://127.0.0.1:") and said.count(url) == 2, said
        assert said.rstrip().endswith(f"serving {url} - press Ctrl-C to stop")
        assert (tmp_path / "o" / "run.json").is_file()  # the outputs are in place already
        with urllib.request.urlopen(url, timeout=10) as resp:
            assert resp.status == 200
        servers = _children(proc.pid)
        assert len(servers) == 1, servers  # the meshcat server
        out, err = interrupt(proc)
    assert proc.returncode == 0, err
    assert "Traceback" not in err and "interrupted" not in err
    assert out.startswith("sc: balanced")
    with pytest.raises(ProcessLookupError):  # the server has stopped (and was reaped)
        os.kill(servers[0], 0)


@pytest.mark.parametrize(
    ("flags", "needle"),
    [
        (["--wait", "5"], "--wait: keeps the --meshcat server after the run; give it with"),
        (["--meshcat-host", "0.0.0.0"], "--meshcat-host: sets where the --meshcat server"),
        (["--meshcat", "--wait", "-1"], "--wait: -1 s; give seconds >= 0 (inf: until Ctrl-C)"),
        (["--meshcat", "--wait", "nan"], "--wait: nan s; give seconds >= 0"),
        (["--meshcat", "--meshcat-host", "192.0.2.7"],
         "--meshcat-host: cannot listen on '192.0.2.7': not an address of this machine"),
        (["--meshcat", "--meshcat-host", "no-such-host.invalid"],
         "--meshcat-host: 'no-such-host.invalid' does not resolve"),
    ],
)  # fmt: skip
def test_bad_live_view_options_exit_2_before_the_run(tmp_path, capsys, flags, needle):
    assert main(["run", "exp1", "--out", str(tmp_path / "o"), *flags]) == 2
    assert needle in error_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_two_runs_started_in_the_same_second_get_two_folders(tmp_path, capsys, monkeypatch):
    """The clock frozen: a second run starts and finishes while the first one simulates, both
    on the default folder runs/<name>-<time>. The first to finish takes it, the other the
    next free name, runs/<name>-<time>-2; both are complete and their summary lines say
    where they went."""
    from twmm_wbc.sim.cli import common
    from twmm_wbc.sim.cli import run as run_cmd

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(common, "timestamp", lambda: "20260101-120000")
    (tmp_path / "short.toml").write_text('name = "short"\nduration = 0.2\n')
    real, calls = run_cmd.run_scenario, []

    def with_a_second_run(sc, **kwargs):
        calls.append(sc.name)
        if len(calls) == 1:  # the second run, started (and finished) while the first runs
            assert main(["run", "short.toml", "--no-plot"]) == 0
        return real(sc, **kwargs)

    monkeypatch.setattr(run_cmd, "run_scenario", with_a_second_run)
    assert main(["run", "short.toml", "--no-plot"]) == 0
    first = Path("runs") / "short-20260101-120000"
    second = Path("runs") / "short-20260101-120000-2"
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == [first.name, second.name]
    for folder in (first, second):
        assert sorted(p.name for p in folder.iterdir()) == ["run.json", "trajectory.csv"]
        info = json.loads((folder / "run.json").read_text())
        assert info["rows"] == len(read_csv(folder / "trajectory.csv")["t"]) > 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].endswith(f"-> {first}") and lines[1].endswith(f"-> {second}")


def test_a_reader_that_went_away_leaves_the_outputs_and_exits_quietly(tmp_path):
    """``twmm run ... | head -0``: the outputs are written before the summary line, which
    finds its reader gone: exit status 141, nothing on stderr, the folder complete."""
    import os

    (tmp_path / "short.toml").write_text('name = "short"\nduration = 0.2\n')
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        res = subprocess.run([str(TWMM), "run", "short.toml", "--no-plot", "--out", "o"],
                             cwd=tmp_path, stdout=write_end, stderr=subprocess.PIPE, text=True,
                             stdin=subprocess.DEVNULL, timeout=120)  # fmt: skip
    finally:
        os.close(write_end)
    assert res.returncode == 141 and res.stderr == ""
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["run.json", "trajectory.csv"]


def test_run_json_records_when_how_and_with_what_it_ran(tmp_path):
    """run.json records the command line as given, the start (ISO 8601, UTC), the wall time,
    the git commit, the versions numba among them, and each trajectory column's unit; every
    number in it is a number."""
    import datetime

    (tmp_path / "short.toml").write_text('name = "short"\nduration = 0.2\n')
    argv = ["run", str(tmp_path / "short.toml"), "--no-plot", "--out", str(tmp_path / "o"),
            "--balancer", "pd"]  # fmt: skip
    before = datetime.datetime.now(datetime.timezone.utc)
    t0 = time.perf_counter()
    assert main(argv) == 0
    elapsed = time.perf_counter() - t0
    after = datetime.datetime.now(datetime.timezone.utc)
    info = json.loads((tmp_path / "o" / "run.json").read_text())
    assert info["command_line"] == ["twmm", *argv]
    started = datetime.datetime.fromisoformat(info["started_utc"])
    assert started.utcoffset() == datetime.timedelta(0)
    slack = datetime.timedelta(milliseconds=1)  # the recorded start's rounding
    assert before - slack <= started <= after  # recorded within the command
    assert elapsed >= info["wall_time_s"] > 0  # a part of the command, measured by it
    assert set(info["versions"]) >= {"python", "twmm-wbc", "pin", "numpy", "numba"}
    from twmm_wbc.sim.run.logio import git_commit

    assert info["git_commit"] == git_commit()  # the checkout's HEAD, or None from a copy
    header = (tmp_path / "o" / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert list(info["units"]) == header and None not in info["units"].values()
    assert info["units"]["q0"] == "rad" and info["units"]["tau_w"] == "N m"
    assert numeric_strings(info) == []
