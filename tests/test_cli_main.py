"""The ``twmm`` entry point: subcommands, usage errors (exit status 2, one line), help."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest
from cli_helpers import error_line

from twmm_wbc.sim.cli import main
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

    from twmm_wbc.sim.scenario import BUILTIN, BUILTIN_3D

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
