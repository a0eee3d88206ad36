"""Issue 11's input errors through the console script, in a subprocess: each is exit 2, one
line ``twmm: error: ...`` naming the key path or the option (and the value), no traceback, and
no output folder left behind."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(sys.executable).with_name("twmm")

CASES = {
    # item 2: not UTF-8 TOML, or empty
    "utf-16": ("duration = 1.0\n".encode("utf-16"), [], "UTF-16"),
    "binary": (bytes(range(256)), [], "scenario:"),
    "empty": (b"# nothing here\n", [], "no keys"),
    # item 3: the key path and the value as written
    "inf amplitude": (
        b'[commands]\nx_cog = { kind = "sine", amplitude = inf, frequency = 0.1 }\n',
        [],
        "scenario.commands.x_cog.amplitude: must be finite, got inf",
    ),
    # item 4: values the robot cannot have, a name that would leave runs/
    "joint limit": (b"[initial]\nq_deg = [-300.0, 88.0, 55.0]\n", [], "initial.q_deg[0]"),
    "evil name": (b'name = "../../evil"\nduration = 1.0\n', [], "scenario.name"),
    "endless": (b"duration = 1e9\n", [], "scenario.duration"),
    # item 5: an option that would silently do nothing
    "qp backend without the qp task": (b"duration = 1.0\n", ["--qp-backend", "osqp"],
                                       "--qp-backend: only the arm task 'cog-qp'"),
    "unknown balancer": (b"duration = 1.0\n", ["--balancer", "mpc"], "--balancer: 'mpc'"),
    # issue 21 item 6: a start posture the CoG task cannot start from, or out of the limits
    "singular planar posture": (
        b'[initial]\nq_deg = [0.0, 0.0, 0.0]\n[controller]\narm_task = "cog"\n', [],
        "scenario.initial.q_deg: the CoG task is singular at [0, 0, 0] deg"),
    "singular posture by the flag": (
        b'[initial]\nq_deg = [0.0, 0.0, 0.0]\n[controller]\narm_task = "hold"\n',
        ["--arm-task", "cog"], "scenario.initial.q_deg: the CoG task is singular"),
    "paper in 3D without q_deg": (b'robot = "paper"\nduration = 1.0\n[commands]\nv = 0.0\n', [],
                                  "scenario.initial.q_deg: the CoG task is singular"),
    # issue 20 item 4: one schema; a key of the other plant names itself and why
    "a 3D command on the sagittal plant": (
        b"duration = 1.0\n[commands]\nw = 0.1\n", [],
        "scenario.commands.w: applies on a 3D plant (exact, mujoco) only, and this scenario "
        "runs on 'sagittal': the sagittal plant drives straight: it has no yaw rate"),
    "a preset on the sagittal plant": (
        b'robot = "z1"\n[plant]\nengine = "sagittal"\n', [],
        "scenario.robot: the sagittal plant ([plant] engine = 'sagittal') is the paper robot's"),
    "3D posture out of the limits": (
        b'robot = "z1"\n[initial]\nq_deg = [0.0, 85.0, 10.0, 0.0, 0.0, 0.0]\n'
        b"[commands]\nv = 0.0\n", [], "scenario.initial.q_deg[2]: must be in [-165, 0] deg"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(CASES))
def test_input_error_is_one_line_exit_2_and_nothing_written(tmp_path, case):
    content, flags, needle = CASES[case]
    scenario = tmp_path / "s.toml"
    scenario.write_bytes(content)
    res = subprocess.run([str(SCRIPT), "run", str(scenario), *flags, "--no-plot"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("twmm: error: "), res.stderr
    assert needle in lines[0] and "Traceback" not in res.stderr
    assert res.stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]  # no runs/, no staging


STEM_CASES = {
    "planar scenario": (["run"], b"duration = 1.0\n", "scenario"),
    "3D scenario": (["run"], b'robot = "z1"\nduration = 1.0\n', "scenario"),
    "sweep spec": (["sweep"], b'base = "exp1"\n[axes]\n"plant.payload" = [0.0, 0.1]\n', "sweep"),
}


@pytest.mark.parametrize("case", sorted(STEM_CASES))
def test_a_file_name_used_as_the_name_is_checked_like_name(tmp_path, case):
    """A file without ``name`` is named by its stem, which names the output folder and starts
    the one-line summary: a stem with a newline is refused like such a ``name`` (exit 2, one
    line naming the file), before anything runs."""
    command, content, what = STEM_CASES[case]
    bad = tmp_path / "a\nb.toml"
    bad.write_bytes(content)
    res = subprocess.run([str(SCRIPT), *command, str(bad)], cwd=tmp_path, capture_output=True,
                         text=True, timeout=120, stdin=subprocess.DEVNULL)  # fmt: skip
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and res.stdout == "" and "Traceback" not in res.stderr
    assert lines[0].startswith(
        f"twmm: error: {what}: the file name 'a\\nb.toml' (used as the {what}'s name) is not "
        "a plain name (letters, digits, '.', '-', '_'"
    ), lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == [bad.name]


def test_a_name_in_the_file_makes_its_file_name_free(tmp_path):
    """The stem is only checked when it is used: with ``name`` set, any file name runs."""
    odd = tmp_path / "a\nb.toml"
    odd.write_bytes(b'name = "plain"\nduration = 0.1\n')
    res = subprocess.run([str(SCRIPT), "run", str(odd), "--no-plot"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120,
                         stdin=subprocess.DEVNULL)  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith("plain: balanced") and len(res.stdout.splitlines()) == 1
    assert [p.name.startswith("plain-") for p in (tmp_path / "runs").iterdir()] == [True]
