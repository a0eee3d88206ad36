"""The optimised 3D tick and plant step give the numbers of the reference revision.

``tests/data/replay3d.npz`` holds closed-loop runs recorded by ``tests/replay3d.py`` before
the tick and the plant step were optimised (commit "Record closed-loop 3D reference runs");
every tick's torques, state, ground forces and controller log must match them, compiled and
as plain Python (``TWMM_NO_JIT=1``, in a subprocess).
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))
import replay3d

#: the recorded runs' agreement; they matched bit for bit when recorded, compiled or not
TOL = 1e-10


def _compare(robot: str, ee: bool) -> None:
    ref = np.load(replay3d.DATA)
    got = replay3d.record(robot, ee)
    for name, arr in got.items():
        want = ref[f"{replay3d.key(robot, ee)}/{name}"]
        assert arr.shape == want.shape, name
        scale = np.maximum(1.0, np.abs(want))
        err = np.nanmax(np.abs(arr - want) / scale)
        assert err <= TOL, f"{robot} ee={ee} {name}: {err:.3g}"
        assert (np.isnan(arr) == np.isnan(want)).all(), name


@pytest.mark.parametrize(("robot", "ee"), replay3d.RUNS)
def test_replay_matches_reference(robot: str, ee: bool) -> None:
    _compare(robot, ee)


def test_replay_matches_reference_without_jit() -> None:
    env = dict(os.environ, TWMM_NO_JIT="1")
    code = ("import sys; sys.path.insert(0, 'tests'); import test_replay3d as t, replay3d as r\n"
            "for robot, ee in r.RUNS[:3]: t._compare(robot, ee)\nprint('ok')")  # fmt: skip
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=root)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
