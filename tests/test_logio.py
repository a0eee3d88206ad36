"""Run outputs: CSV round trip, the streamed trajectory, write errors and atomic outputs,
default folders that never collide, the columns' units (and the README's table of them), the
git commit and numbers as numbers in run.json."""

from __future__ import annotations

import errno
import json
import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from twmm_wbc.sim.run import logio
from twmm_wbc.sim.run.logio import (
    COLUMNS,
    Outputs,
    TrajectoryWriter,
    claim_folder,
    column_unit,
    column_units,
    free_name,
    read_csv,
    write_csv,
    write_json,
)
from twmm_wbc.sim.run.runner import RunLog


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


README = Path(__file__).resolve().parent.parent / "README.md"


def _logs_columns(robot) -> dict[str, list[str]]:
    """The columns of a planar log (with the default estimator's) and of a controlled 3D log
    with end-effector windows, each for two arm sizes."""
    from twmm_wbc.control.controller import Controller
    from twmm_wbc.robot.loading import load_robot
    from twmm_wbc.sim.run.control_policy import (
        CONTROL_COLUMNS,
        EE_COLUMNS,
        SPEED_COLUMNS,
        TRACTION_COLUMNS,
    )
    from twmm_wbc.sim.run.policy import log_columns3d
    from twmm_wbc.sim.run.runner import estimator_columns, log_columns

    extra = estimator_columns(Controller(load_robot(), sagittal=True, estimator="payload-rls"))
    assert extra, "the estimator adds columns"
    return {
        "planar": log_columns(3, extra) + log_columns(7),
        "3D": log_columns3d(6, CONTROL_COLUMNS + EE_COLUMNS + SPEED_COLUMNS + TRACTION_COLUMNS)
        + log_columns3d(7),
    }


def test_every_column_of_a_planar_and_a_3d_log_has_a_unit(robot):
    """Each column a planar or a 3D run logs has its unit in COLUMNS, in the log it is
    declared for; and COLUMNS lists no column that no log has (it cannot go stale)."""
    logs = _logs_columns(robot)
    declared = {name: (unit, log) for name, unit, log, _ in COLUMNS}
    used = set()
    for kind, names in logs.items():
        units = column_units(names)
        assert [n for n, u in units.items() if u is None] == [], kind
        for name in names:
            key = name if name in declared else re.sub(r"(\D+?)\d+$", r"\g<1>1..\g<1>n", name)
            assert declared[key][1] in (kind, "both"), (name, kind)
            assert units[name] == declared[key][0]
            used.add(key)
    assert used == set(declared)
    assert column_unit("q0") == "rad" and column_unit("q2") == "rad"  # q0 is the pitch
    assert column_unit("dq7") == "rad/s" and column_unit("tau3") == "N m"
    assert column_unit("a_plugin_column") is None


def test_the_readme_table_lists_the_same_columns_and_units():
    """The README's table of the trajectory columns, parsed: the same rows as COLUMNS."""
    lines = README.read_text().splitlines()
    start = lines.index("| column | unit | log | what |")
    assert set(lines[start + 1]) <= set("|-")
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert len(cells) == 4, line
        assert cells[0].startswith("`") and cells[0].endswith("`"), line
        rows.append((cells[0].strip("`"), *cells[1:]))
    assert rows == [tuple(c) for c in COLUMNS]


def test_git_commit_is_the_checkout_head_or_none(tmp_path, monkeypatch):
    """Run from this checkout: its HEAD (``-dirty`` with local changes); from a copy that is
    no checkout, or without git: None, and no error."""
    root = Path(logio.__file__).resolve().parents[2]
    logio.git_commit.cache_clear()
    try:
        git = ["git", "-C", str(root), "rev-parse", "HEAD"]
        head = subprocess.run(git, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        head = None
    if (root / ".git").exists() and head is not None:
        assert logio.git_commit().removesuffix("-dirty") == head
    copy = tmp_path / "site-packages" / "twmm_wbc" / "sim" / "run" / "logio.py"
    monkeypatch.setattr(logio, "__file__", str(copy))
    logio.git_commit.cache_clear()
    assert logio.git_commit() is None
    monkeypatch.setattr(logio, "__file__", str(root / "sim" / "run" / "logio.py"))

    def no_git(*args, **kwargs):
        raise FileNotFoundError(2, "No such file or directory", "git")

    monkeypatch.setattr(logio.subprocess, "run", no_git)
    logio.git_commit.cache_clear()
    assert logio.git_commit() is None
    logio.git_commit.cache_clear()


def test_json_outputs_keep_numbers_as_numbers(tmp_path):
    write_json(tmp_path / "run.json", {"a": np.float64(0.25), "n": np.int64(3),
                                       "gap": float("nan"), "far": float("inf")})  # fmt: skip
    info = json.loads((tmp_path / "run.json").read_text())
    assert (info["a"], info["n"], info["gap"], info["far"]) == (0.25, 3, None, "inf")
    assert set(info["versions"]) >= {"python", "twmm-wbc", "pin", "numpy", "numba"}
    assert "git_commit" in info
