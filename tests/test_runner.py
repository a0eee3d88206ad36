"""The closed-loop runner: rows streamed to sinks, a bounded in-memory copy, how a run ends,
the controller's step time, and memory that stays flat over a long run."""

from __future__ import annotations

import itertools
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_matches_recorded_log

from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.control.measurement_guard import GuardConfig
from twmm_wbc.robot.loading import load_robot
from twmm_wbc.robot.state import State
from twmm_wbc.sim import Plant
from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.run.runner import (
    FIRST_TICKS,
    _Kept,
    estimator_columns,
    log_columns,
    run_closed_loop,
)
from twmm_wbc.sim.run.sensors import PitchSensor, SignalSpec
from twmm_wbc.sim.scenario.parse import parse_scenario


def _setup(robot, table4):
    plant = Plant(robot)
    ctrl = Controller(load_robot(), sagittal=True)
    init = State.planar(q=table4, dq=np.zeros(3))
    return plant, ctrl, init


@pytest.mark.parametrize("capacity", [2, 3, 7, 64, 1000])
def test_kept_copy_is_every_stride_th_row_and_the_last(capacity):
    rng = np.random.default_rng(1)
    full = np.arange(2 * 1001, dtype=float).reshape(1001, 2)
    kept = _Kept(capacity, 2)
    i = 0
    while i < len(full):  # blocks of uneven sizes
        n = int(rng.integers(1, 50))
        kept.add(full[i : i + n])
        i += n
    cols = kept.columns(["a", "b"])
    s = kept.stride
    want = full[::s]
    if (len(full) - 1) % s:
        want = np.vstack([want, full[-1]])
    np.testing.assert_array_equal(cols["a"], want[:, 0])
    assert len(cols["a"]) <= max(2, capacity) + 1
    assert s == 1 if capacity >= len(full) else s > 1
    assert kept.seen == len(full)


def test_sinks_see_every_row_and_the_log_keeps_a_bounded_copy(robot, table4):
    blocks = []
    plant, ctrl, init = _setup(robot, table4)
    full = run_closed_loop(plant, ctrl, init, 1.0, lambda t: Command(), keep_rows=None)
    log = run_closed_loop(plant, ctrl, init, 1.0, lambda t: Command(), sinks=[blocks.append],
                          keep_rows=300)  # fmt: skip
    names = log_columns(robot.n_arm, estimator_columns(ctrl))  # the default estimator's too
    assert list(full.columns) == names and "payload_mass" in names
    streamed = np.vstack(blocks)
    assert streamed.shape == (1001, len(names))
    for j, name in enumerate(names):  # the sinks got the very rows of a full log
        np.testing.assert_array_equal(streamed[:, j], full.columns[name], err_msg=name)
    assert full.stride == 1 and full.rows == log.rows == 1001
    assert log.stride == 4 and len(log["t"]) <= 301
    np.testing.assert_array_equal(log["t"][:-1], full["t"][::4][: len(log["t"]) - 1])
    assert log["t"][-1] == full["t"][-1] == 1.0  # the last tick is kept
    assert log.status == "balanced" and not log.fallen


def test_rows_completed_a_block_at_a_time_are_the_rows_made_whole(robot, table4, monkeypatch):
    """The true arm CoG, the held CoG and the payload written a block at a time (blocks of
    300 rows here) are the numbers a row made whole each tick has (a live viewer's run), bit
    for bit, and a live viewer sees whole rows."""
    from twmm_wbc.sim.run import runner
    from twmm_wbc.sim.run.driver import ControllerDriver

    monkeypatch.setattr(runner, "BLOCK_ROWS", 300)
    plant, _, init = _setup(robot, table4)
    ctrl = Controller(load_robot(), sagittal=True, arm_task="cog")
    x0 = float(robot.arm_cog(*init.reduced(robot.R)).pos[0])
    cmd = lambda t: Command(x_cog=x0 + 0.01 * math.sin(5.0 * t))  # noqa: E731
    seen = []
    driver = ControllerDriver(ctrl, cmd, hold_cog=("z_cog",))
    logs = [runner.run(plant, driver, init, 1.0, keep_rows=None, on_tick=tick)
            for tick in (None, seen.append)]  # fmt: skip
    block, whole = (log.columns for log in logs)
    assert list(block) == list(whole) and len(block["t"]) == 1001
    for name in whole:
        assert block[name].tobytes() == whole[name].tobytes(), name
    assert np.all(np.isfinite(block["x_cog"])) and np.all(block["z_cog_cmd"] == whole["z_cog"][0])
    assert [row["x_cog"] for row in seen] == whole["x_cog"].tolist()


def test_a_layout_without_complete_makes_whole_rows(robot, table4):
    """A row layout of the protocol before ``complete`` (``start(state)``, ``row``) still
    runs: its rows are taken as they are."""
    from twmm_wbc.sim.run import runner
    from twmm_wbc.sim.run.driver import ControllerDriver

    class WholeRows:  # a layout that knows nothing of blocks
        def __init__(self, inner):
            self.inner, self.names, self.applied = inner, inner.names, inner.applied

        def start(self, state):
            self.inner.start(state)  # (per_tick by default: whole rows)

        def row(self, *args):
            return self.inner.row(*args)

    plant, ctrl, init = _setup(robot, table4)
    driver = ControllerDriver(ctrl, lambda t: Command())
    want = runner.run(plant, driver, init, 0.3, keep_rows=None).columns
    got = runner.run(plant, driver, init, 0.3, keep_rows=None,
                     rows=WholeRows(driver.rows(plant.robot))).columns  # fmt: skip
    assert all(got[k].tobytes() == want[k].tobytes() for k in want)


def test_progress_reaches_one(robot, table4):
    seen = []
    plant, ctrl, init = _setup(robot, table4)
    run_closed_loop(plant, ctrl, init, 0.35, lambda t: Command(), progress=seen.append)
    assert seen[0] == 0.0 and seen[-1] == pytest.approx(1.0)
    assert all(a <= b for a, b in itertools.pairwise(seen))


def test_first_ticks_are_timed_apart(robot, table4):
    plant, ctrl, init = _setup(robot, table4)
    log = run_closed_loop(plant, ctrl, init, 0.5, lambda t: Command())
    assert log.controller_calls == 501 and log.first_ticks == FIRST_TICKS
    assert 0.0 < log.first_ticks_time < log.controller_time
    steady = (log.controller_time - log.first_ticks_time) / (501 - FIRST_TICKS)
    assert log.mean_step_time == pytest.approx(steady)
    short = run_closed_loop(plant, ctrl, init, 0.05, lambda t: Command())  # 51 calls
    assert short.first_ticks == 51 and short.mean_step_time == pytest.approx(
        short.controller_time / 51
    )


def test_a_latched_sensor_fault_ends_the_run_like_a_fall():
    """A pitch sensor that goes dead at 2 s: the guard predicts, stops the base, and latches
    "sensor-fault" after ``fault_time``; the run ends there, without an exception."""
    sc = parse_scenario({"duration": 10.0})
    dead = SignalSpec(dropouts=((2.0, 100.0),))
    res = run_scenario(sc, sensor=PitchSensor(q0=dead, dq0=dead))
    log = res.log
    fault_time = GuardConfig().fault_time
    assert log.status == "sensor-fault" and not log.fallen
    assert 1.99 + fault_time <= log.t_end <= 2.02 + fault_time
    assert log["t"][-1] == log.t_end and log.rows == len(log["t"])
    assert log.fault_count == 1
    (fault,) = log.faults
    assert fault["t"] == pytest.approx(2.0) and fault["kind"] == "non-finite"
    assert fault["fields"] == "q0, dq0" and fault["duration"] > fault_time
    assert not res.metrics["fallen"] and res.metrics["pitch_err_max_deg"] < 5.0  # balanced


def test_a_fall_ends_the_run_with_status_fallen(robot, table4):
    plant, ctrl, init = _setup(robot, table4)
    init = State.planar(q0=0.6, q=table4, dq=np.zeros(3))  # beyond the 30 deg fall limit
    log = run_closed_loop(plant, ctrl, init, 2.0, lambda t: Command())
    assert log.status == "fallen" and log.fallen and log.t_end == 0.0


def _rss_mb(pid: int) -> float | None:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux's /proc")
def test_memory_stays_flat_over_a_long_run(tmp_path):
    """``twmm run`` of a 10-minute scenario (the loader takes up to 4 h; about a minute of
    wall time): the RSS of the process, sampled against the simulated time (the rows streamed
    into the staging trajectory.csv so far), may grow after the first simulated minute by so
    little that a 2-hour run would stay within 50 MB of its first minute."""
    duration = 600.0
    (tmp_path / "long.toml").write_text(
        f'name = "long"\nduration = {duration}\n[commands]\nv = 0.0\n'
    )
    exe = Path(sys.executable).with_name("twmm")
    proc = subprocess.Popen(
        [str(exe), "run", "long.toml", "--out", "o", "--no-plot"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    samples = []  # (bytes of trajectory.csv, RSS [MB])
    try:
        while proc.poll() is None:
            rss = _rss_mb(proc.pid)
            staged = list(tmp_path.glob(".o.*/trajectory.csv"))
            if rss is not None and staged:
                try:
                    samples.append((os.path.getsize(staged[0]), rss))
                except OSError:  # renamed into place meanwhile
                    pass
            time.sleep(0.25)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    rows = round(duration / 1e-3) + 1
    info = json.loads((tmp_path / "o" / "run.json").read_text())
    assert info["rows"] == rows and info["figure_stride"] > 1  # every row on disk, not in RAM
    with open(tmp_path / "o" / "trajectory.csv", "rb") as f:
        assert sum(1 for _ in f) == rows + 1  # and the header
    bytes_per_row = (tmp_path / "o" / "trajectory.csv").stat().st_size / rows
    t = np.array([s / bytes_per_row * 1e-3 for s, _ in samples])  # simulated time [s]
    rss = np.array([r for _, r in samples])
    after = t >= 60.0
    assert after.sum() > 50, "too few samples after the first minute"
    slope = np.polyfit(t[after], rss[after], 1)[0] * 3600.0  # [MB per simulated hour]
    first_minute = rss[after][0]
    projected = slope * (7200.0 - 60.0) / 3600.0  # growth from the first minute to 2 h [MB]
    print(f"\nRSS after the first simulated minute {first_minute:.1f} MB, at the end "
          f"{rss[-1]:.1f} MB, max {rss.max():.1f} MB; growth {slope:+.2f} MB per simulated "
          f"hour over {t[-1] / 60:.1f} min simulated: {projected:+.1f} MB by 2 h")  # fmt: skip
    assert projected < 50.0
    assert rss[after].max() - first_minute < 50.0
    assert math.isfinite(slope)
    shutil.rmtree(tmp_path / "o")  # about 240 MB of trajectory


def test_a_sensed_exp1_logs_the_recorded_rows():
    """exp1 for 1.5 s through a sensor that samples, delays, adds noise, drops out and freezes
    (recorded with the runner of 0.2.0, whose per-tick log built dicts): the runner's
    bookkeeping puts every value in its column and tick."""
    import dataclasses

    from twmm_wbc.sim.scenario.parse import load_scenario

    q0 = SignalSpec(rate=60.0, noise=0.002, delay=0.01, dropouts=((0.5, 0.03),))
    dq0 = SignalSpec(noise=0.01, frozen=((0.8, 0.05),))
    sensor = PitchSensor(q0=q0, dq0=dq0, dt=1e-3, seed=3)
    sc = dataclasses.replace(load_scenario("exp1"), duration=1.5)
    log = run_scenario(sc, sensor=sensor, keep_rows=None).log
    assert log.rows == 1501 and log.fault_count > 0  # the dropout reached the guard
    assert_matches_recorded_log(log.columns, "runner_exp1_sensed_log")


def test_one_log_and_one_status_vocabulary_for_every_robot(robot, table4):
    """A planar and a 3D run return the same RunLog class; their statuses come from one list
    (the sweep's, with its "error"), "balanced" for a run that ran its duration on either
    robot, and ``fallen`` means the robot fell: a 3D run ended by a slip is not fallen. The
    old 3D names warn and are the new ones."""
    from twmm_wbc.sim.plant.contact import SLIP
    from twmm_wbc.sim.run.driver import ControllerDriver
    from twmm_wbc.sim.run.experiments import run_scenario
    from twmm_wbc.sim.run.runner import STATUSES, RunLog, run
    from twmm_wbc.sim.sweep.spec import STATUSES as SWEEP_STATUSES

    assert SWEEP_STATUSES == (*STATUSES, "error")
    plant, ctrl, init = _setup(robot, table4)
    planar = run(plant, ControllerDriver(ctrl, lambda t: Command()), init, 0.05)
    coast = {"robot": "z1", "duration": 0.05, "initial": {"q0_deg": "equilibrium"}}
    spatial = run_scenario(parse_scenario(coast)).log
    slip = {**coast, "duration": 1.0, "plant": {"mu": 0.05}, "commands": {
        "tau_r": {"kind": "step", "time": 0.02, "after": 3.0},
        "tau_l": {"kind": "step", "time": 0.02, "after": -3.0}}}  # fmt: skip
    slipped = run_scenario(parse_scenario(slip)).log
    for log in (planar, spatial, slipped):
        assert type(log) is RunLog and log.status in STATUSES
        assert log.fallen == (log.status == "fallen")
    assert planar.status == spatial.status == "balanced" and not planar.fallen
    assert slipped.status == SLIP and not slipped.fallen and slipped.t_end < 1.0
    assert planar.fall_limit == ctrl.config.fall_limit
    from twmm_wbc.sim.run import policy as runner3d

    with pytest.warns(DeprecationWarning, match="RunLog3D"):
        assert runner3d.RunLog3D is RunLog
    with pytest.warns(DeprecationWarning, match="STATUSES_3D"):
        assert runner3d.STATUSES_3D is STATUSES
