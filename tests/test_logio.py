"""Run outputs: CSV round trip, the streamed trajectory, write errors and atomic outputs."""

from __future__ import annotations

import errno
import json
import os

import numpy as np
import pytest

from twmm_wbc.sim.logio import (
    Outputs,
    TrajectoryWriter,
    claim_folder,
    free_name,
    read_csv,
    write_csv,
    write_run,
)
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


def test_streamed_trajectory_is_the_same_file(tmp_path):
    rng = np.random.default_rng(0)
    names = ["t", "q0", "x_cog_cmd"]
    data = np.column_stack([np.arange(1000) * 1e-3, rng.normal(size=1000), np.full(1000, np.nan)])
    data[5, 1] = -0.0
    data[6, 1] = 1e-300
    write_csv(RunLog(columns={n: data[:, j] for j, n in enumerate(names)}), tmp_path / "a.csv")
    with TrajectoryWriter(tmp_path / "b.csv", names) as w:
        for i in range(0, 1000, 333):
            w.write(data[i : i + 333])
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    back = read_csv(tmp_path / "b.csv")
    np.testing.assert_array_equal(back["q0"], data[:, 1])  # exact round trip
    assert (tmp_path / "b.csv").read_bytes().startswith(b"t,q0,x_cog_cmd\r\n0.0,")


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_full_disk_is_an_oserror_naming_the_file():
    with pytest.raises(OSError) as info:
        with TrajectoryWriter("/dev/full", ["a", "b"]) as w:
            w.write(np.ones((10_000, 2)))
    assert info.value.errno == errno.ENOSPC and info.value.filename == "/dev/full"


def test_outputs_stage_then_commit(tmp_path):
    with Outputs() as outs:
        folder = outs.folder(tmp_path / "new" / "deeper" / "run", "--out")
        page = outs.file(tmp_path / "page.html", "--html")
        (folder / "run.json").write_text("{}")
        page.write_text("<html>")
        assert folder.parent == tmp_path / "new" / "deeper" and folder.name.startswith(".run.")
        assert outs.final_path(folder / "run.json") == (
            tmp_path / "new" / "deeper" / "run" / "run.json",
            "--out",
        )
        err = OSError(errno.ENOSPC, "No space left on device", str(folder / "run.json"))
        assert outs.describe(err) == (
            f"--out: cannot write {tmp_path / 'new' / 'deeper' / 'run' / 'run.json'}: "
            "No space left on device"
        )
        outs.commit()
    assert (tmp_path / "new" / "deeper" / "run" / "run.json").read_text() == "{}"
    assert (tmp_path / "page.html").read_text() == "<html>"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new", "page.html"]
    assert [p.name for p in (tmp_path / "new" / "deeper").iterdir()] == ["run"]


@pytest.mark.parametrize("stop", [RuntimeError("plot failed"), KeyboardInterrupt()])
def test_outputs_leave_nothing_behind(tmp_path, stop):
    (tmp_path / "keep").mkdir()
    with pytest.raises(type(stop)), Outputs() as outs:
        folder = outs.folder(tmp_path / "a" / "b" / "run")
        outs.file(tmp_path / "keep" / "page.html")
        (folder / "trajectory.csv").write_text("t\n0.0\n")
        raise stop
    assert [p.name for p in tmp_path.iterdir()] == ["keep"]  # the parents it made are gone
    assert list((tmp_path / "keep").iterdir()) == []


def test_a_failed_commit_takes_back_what_it_renamed(tmp_path):
    (tmp_path / "page.html").mkdir()  # cannot be replaced by a file
    with pytest.raises(OSError), Outputs() as outs:
        folder = outs.folder(tmp_path / "run")
        (folder / "run.json").write_text("{}")
        outs.file(tmp_path / "page.html")
        outs.commit()
    assert [p.name for p in tmp_path.iterdir()] == ["page.html"]


def test_staging_in_a_folder_that_cannot_be_made_names_the_output(tmp_path):
    (tmp_path / "afile").write_text("")
    outs = Outputs()
    with pytest.raises(OSError) as info:
        outs.folder(tmp_path / "afile" / "x" / "run", "--out")
    assert info.value.filename == str(tmp_path / "afile" / "x" / "run")
    assert outs.describe(info.value).startswith(f"--out: cannot write {tmp_path}/afile/x/run: ")
    assert [p.name for p in tmp_path.iterdir()] == ["afile"]


def test_default_folders_started_together_never_collide(tmp_path):
    """Two runs stage the same default folder (started in the same second); the one that
    finishes second takes the next free name when it commits, and neither loses a file."""
    asked = tmp_path / "runs" / "exp1-20260101-120000"
    with Outputs() as first, Outputs() as second:
        a = first.folder(asked, "--out", next_free=True)
        b = second.folder(asked, "--out", next_free=True)
        (a / "run.json").write_text('{"run": "a"}')
        (b / "run.json").write_text('{"run": "b"}')
        second.commit()
        first.commit()
        assert second.final_folder(b) == asked
        assert first.final_folder(a) == asked.with_name(asked.name + "-2")
    assert (asked / "run.json").read_text() == '{"run": "b"}'
    assert (asked.with_name(asked.name + "-2") / "run.json").read_text() == '{"run": "a"}'
    assert sorted(p.name for p in asked.parent.iterdir()) == [asked.name, asked.name + "-2"]


def test_a_default_folder_that_exists_takes_the_next_free_name(tmp_path):
    asked = tmp_path / "exp1-20260101-120000"
    asked.mkdir()
    (tmp_path / "exp1-20260101-120000-2").write_text("a file, not a folder")
    assert free_name(asked) == tmp_path / "exp1-20260101-120000-3"
    with Outputs() as outs:
        tmp = outs.folder(asked, "--out", next_free=True)
        outs.commit()
    assert outs.final_folder(tmp) == tmp_path / "exp1-20260101-120000-3"
    with pytest.raises(FileExistsError), Outputs() as outs:  # a name the user gave: refused
        outs.folder(asked, "--out")


def test_claim_folder_is_exclusive(tmp_path):
    asked = tmp_path / "sweeps" / "s-20260101-120000"
    assert claim_folder(asked) == asked
    assert claim_folder(asked) == asked.with_name(asked.name + "-2")
    with pytest.raises(FileExistsError) as info:
        claim_folder(asked, next_free=False)
    assert info.value.filename == str(asked)
