"""A sweep run into its folder (sim/sweep/session.py): Ctrl-C propagates out of the library
function as a KeyboardInterrupt that says what was kept (and stops a pytest session that runs
it), the folder's lock is held for the run and released after it. A fake cluster: the points
run here, in-process."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest
from sweep_helpers import without_dask

from twmm_wbc.sim.sweep import session, table
from twmm_wbc.sim.sweep.lock import OutInUse, OutLock
from twmm_wbc.sim.sweep.run_point import run_point
from twmm_wbc.sim.sweep.spec import parse_spec


def small_spec():
    return parse_spec({"base": "exp1", "set": {"duration": 0.2},
                       "axes": [{"path": "plant.payload", "values": [0.0, 0.1, 0.2]}]})  # fmt: skip


@pytest.fixture
def in_process(monkeypatch):
    """run_sweep on a fake cluster; returns the list the run_points calls append to."""
    calls: list[dict] = []

    def run_points(client, points, on_row, name, progress=None):
        points = list(points)
        calls.append({"points": [p.index for p in points]})
        for p in points:
            on_row(run_point(p, name))
        return len(points)

    without_dask(monkeypatch, run_points)
    return calls


def test_ctrl_c_in_a_points_callback_propagates_and_the_rows_before_it_are_kept(
    tmp_path, monkeypatch, in_process
):
    spec = small_spec()
    out = tmp_path / "out"
    seen = []

    def add(self, row):
        seen.append(row["point"])
        if len(seen) == 2:
            raise KeyboardInterrupt  # as Ctrl-C lands while the second row is taken
        self.buffer.append(row)

    monkeypatch.setattr(table.RowWriter, "add", add)
    with pytest.raises(KeyboardInterrupt) as err:
        session.run_sweep(spec, out, report=False)
    exc = err.value
    assert isinstance(exc, session.SweepInterrupted) and exc.signum is None
    assert (exc.kept, exc.removed) == (1, False)
    assert exc.detail() == f"1 more rows kept in {out}; continue with: --resume with --out {out}"
    assert str(exc) == exc.detail()  # what pytest shows when it stops on it
    assert table.done_points(out) == {0}
    OutLock(out).acquire().release()  # the lock was released on the way out


def test_locked_while_it_runs_a_resume_runs_the_rest_a_new_folder_without_rows_goes(
    tmp_path, monkeypatch, in_process
):
    spec = small_spec()
    out = tmp_path / "out"
    held = []
    real = table.RowWriter.add

    def add(self, row):
        with pytest.raises(OutInUse):  # the folder is locked while the sweep runs
            OutLock(out).acquire()
        held.append(row["point"])
        if row["point"] == 1 and len(held) == 2:
            raise KeyboardInterrupt
        real(self, row)

    monkeypatch.setattr(table.RowWriter, "add", add)
    with pytest.raises(session.SweepInterrupted):
        session.run_sweep(spec, out, report=False)
    assert table.done_points(out) == {0}
    monkeypatch.setattr(table.RowWriter, "add", real)
    result = session.run_sweep(spec, out, resume=True, report=False)
    assert in_process[-1] == {"points": [1, 2]}
    assert (result.ran, result.done_before, result.duplicates) == (2, 1, [])
    assert result.rows.column("point").to_pylist() == [0, 1, 2]

    # Ctrl-C before any row of a new sweep: the folder goes
    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(session, "warm_up_workers", interrupted)
    with pytest.raises(session.SweepInterrupted) as err:
        session.run_sweep(spec, tmp_path / "new", report=False)
    assert err.value.removed and err.value.detail() == "nothing was written"
    assert not (tmp_path / "new").exists()


def test_a_second_sweep_on_a_folder_in_use_is_refused_before_it_runs(tmp_path, in_process):
    spec = small_spec()
    out = tmp_path / "out"
    session.run_sweep(spec, out, report=False)
    with OutLock(out), pytest.raises(OutInUse):
        session.run_sweep(spec, out, resume=True, report=False)
    assert len(in_process) == 1  # the refused resume ran nothing


INNER = """
import sys
import time

sys.path.insert(0, TESTS)
from sweep_helpers import without_dask
from twmm_wbc.sim.sweep import session
from twmm_wbc.sim.sweep.spec import parse_spec


def test_a_sweep_that_is_interrupted(tmp_path, monkeypatch):
    def run_points(client, points, on_row, name, progress=None):
        print("RUNNING", flush=True)
        time.sleep(120)  # Ctrl-C lands here

    without_dask(monkeypatch, run_points)
    spec = parse_spec({"base": "exp1", "axes": [{"path": "plant.payload", "values": [0.0]}]})
    session.run_sweep(spec, tmp_path / "out", report=False)


def test_the_next_one():
    print("THE NEXT TEST RAN", flush=True)
"""


def test_ctrl_c_during_a_sweep_in_pytest_stops_pytest(tmp_path):
    """The issue's case: a sweep run in-process by a test; Ctrl-C (SIGINT to pytest) stops the
    whole pytest session instead of failing one test and going on."""
    tests = str(Path(__file__).resolve().parent)
    (tmp_path / "test_inner.py").write_text(INNER.replace("TESTS", repr(tests)))
    proc = subprocess.Popen([sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider",
                             "test_inner.py"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)  # fmt: skip
    try:
        lines = []
        for line in proc.stdout:
            lines.append(line)
            if "RUNNING" in line:
                break
        assert "RUNNING" in "".join(lines), "".join(lines)
        proc.send_signal(signal.SIGINT)
        rest, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(30)
    output = "".join(lines) + rest
    assert proc.returncode == 2, output  # pytest's exit status for an interrupted session
    assert "SweepInterrupted" in output and "THE NEXT TEST RAN" not in output, output
