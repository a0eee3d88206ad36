"""The ``twmm`` entry point: subcommands, usage errors (exit status 2, one line), help; a
reader of stdout that went away (exit status 141, quiet), stdout on a full disk."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from cli_helpers import error_line

from twmm_wbc.sim.cli import main
from twmm_wbc.sim.cli.app import EXIT_BROKEN_PIPE
from twmm_wbc.sim.cli.model import join_negative_values


@pytest.mark.parametrize(
    "argv", [[], ["nosuchcommand"], ["model", "--nosuchoption"], ["model", "--posture"]]
)
def test_usage_errors_exit_2(argv, capsys):
    assert main(argv) == 2
    error_line(capsys)


def test_help_exits_0(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "model" in out and "bench" in out


def test_help_lists_every_subcommand(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in ("model", "run", "compare", "bench"):
        assert name in out


def test_run_help_lists_every_shipped_scenario(capsys):
    """Every scenario file the package ships (planar and 3D) is named in ``twmm run --help``,
    and the built-in lists are those files."""
    from pathlib import Path

    from twmm_wbc.sim.scenario.parse import BUILTIN, BUILTIN_3D

    shipped = {p.stem for p in (Path(__file__).parent.parent / "sim" / "scenarios").glob("*.toml")}
    assert {"exp1", "exp2", "exp3", "turn", "panda-pick"} <= shipped
    assert set(BUILTIN) | set(BUILTIN_3D) == shipped and not set(BUILTIN) & set(BUILTIN_3D)
    assert set(BUILTIN) == {"exp1", "exp2", "exp3"}
    assert main(["run", "--help"]) == 0
    text = re.sub(r"-\s+", "-", re.sub(r"[ \t]*\n[ \t]*", " ", capsys.readouterr().out))
    listed = set(re.findall(r"[\w-]+", text.split("planar:", 1)[1].split("or a scenario", 1)[0]))
    assert shipped <= listed, shipped - listed


def test_missing_command_names_the_commands(capsys):
    assert main([]) == 2
    line = error_line(capsys)
    assert "choose one of: model, run, compare, bench" in line


@pytest.mark.parametrize(
    ("argv", "joined"),
    [
        (["model", "--posture", "-30,88,55"], ["model", "--posture=-30,88,55"]),
        (["model", "--posture", "-.5,1,2"], ["model", "--posture=-.5,1,2"]),
        (["model", "--posture", "10,20,30"], ["model", "--posture", "10,20,30"]),
        (["model", "--posture", "--json"], ["model", "--posture", "--json"]),
        (["model", "--posture"], ["model", "--posture"]),
        (["--", "--posture", "-1"], ["--", "--posture", "-1"]),
    ],
)
def test_negative_posture_values_are_joined(argv, joined):
    assert join_negative_values(argv) == joined


def test_negative_posture_reaches_the_model(capsys):
    assert main(["model", "--json", "--posture", "-30,88,55"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["posture"]["q_arm_deg"] == [-30.0, 88.0, 55.0]
    assert rep["posture"]["source"] == "--posture"


def test_python_m_runs_twmm():
    res = subprocess.run(
        [sys.executable, "-m", "twmm_wbc.sim.cli", "--version"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith("twmm ")


TWMM = Path(sys.executable).with_name("twmm")


def _twmm_to(stdout, stderr, *args: str) -> int:
    """The console script with its stdout and stderr on the given files; its exit status."""
    return subprocess.run([str(TWMM), *args], stdout=stdout, stderr=stderr,
                          stdin=subprocess.DEVNULL, timeout=120).returncode  # fmt: skip


@pytest.mark.parametrize("args", [["model", "--json"], ["model"]])
def test_a_reader_that_went_away_ends_the_command_quietly(args, tmp_path):
    """stdout a pipe whose reader has closed (``twmm model --json | head -1`` when head has
    gone before twmm writes): exit status 141 (128 + SIGPIPE), nothing on stderr, no
    traceback, and nothing from the interpreter's flush at exit either."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    err = tmp_path / "err.txt"
    try:
        with err.open("w") as f:
            status = _twmm_to(write_end, f, *args)
    finally:
        os.close(write_end)
    assert status == EXIT_BROKEN_PIPE == 141
    assert err.read_text() == ""


def test_a_reader_of_stderr_that_went_away_leaves_the_exit_status(tmp_path):
    """An input error whose one line cannot reach stderr (its reader gone): still status 2."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        status = _twmm_to(subprocess.DEVNULL, write_end, "model", "--urdf", "/nonexistent.urdf")
    finally:
        os.close(write_end)
    assert status == 2


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize("args", [["model", "--json"], ["model"]])
def test_stdout_on_a_full_disk_is_one_line_and_exit_2(args, tmp_path):
    """stdout redirected to /dev/full (every write: ENOSPC): one line naming stdout and the
    reason, exit status 2, no traceback (nor the interpreter's at exit)."""
    err = tmp_path / "err.txt"
    with open("/dev/full", "w") as full, err.open("w") as f:
        status = _twmm_to(full, f, *args)
    assert status == 2
    assert err.read_text() == "twmm: error: cannot write <stdout>: No space left on device\n"
