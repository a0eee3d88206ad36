"""The compiled kernels: compiled here, and the same numbers as their Python source."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

from twmm_wbc.compiled import jit

SCRIPT = r"""
import json, numpy as np
from twmm_wbc.sim.plant.sagittal import Plant
from twmm_wbc import State, load_robot
from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.compiled.jit import ENABLED
robot = load_robot()
plant = Plant(robot)
ctrl = Controller(robot, sagittal=True, arm_task="cog")
st = State.planar(q0=0.02, q=np.radians([-30.0, 88.0, 55.0]), dq=np.zeros(3))
plant.reset(st)
ctrl.reset(st)
for k in range(300):
    tau = ctrl.step(plant.state, Command(x_cog=-0.01 + 1e-4 * k, z_cog=0.33))
    plant.step(tau)
print(json.dumps({"jit": ENABLED, "y": plant.y.tolist(), "v": plant.v.tolist()}))
"""


def _run(no_jit: bool) -> dict:
    env = dict(os.environ)
    env.pop("TWMM_NO_JIT", None)
    if no_jit:
        env["TWMM_NO_JIT"] = "1"
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         env=env, check=True)  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_kernels_are_compiled():
    """numba is a dependency: the hot path must not silently run as Python."""
    assert jit.ENABLED
    from twmm_wbc.control.cog_task import task_tick3

    assert hasattr(task_tick3, "py_func") and task_tick3.py_func is not task_tick3


def test_python_fallback_runs_the_same_closed_loop():
    """300 ticks of controller + plant with the kernels compiled and as plain Python agree to
    rounding: the compiled code does what its source says (and the fallback works)."""
    compiled, python = _run(False), _run(True)
    assert compiled["jit"] and not python["jit"]
    np.testing.assert_allclose(compiled["y"], python["y"], atol=1e-10)
    np.testing.assert_allclose(compiled["v"], python["v"], atol=1e-8)
    assert abs(compiled["y"][1] - 0.02) > 1e-4  # the pitch moved: not a run at rest


COMPILES = r"""
import sys
sys.path.insert(0, sys.argv[1])
from twmm_wbc.compiled.jit import watch_compiles
starts, ends = [], []
with watch_compiles(lambda: starts.append(1), lambda: ends.append(1)):
    import kernels  # a module of cached kernels: twice_plus_one calls plus_one
    value = kernels.twice_plus_one(2.0)
    kernels.twice_plus_one(3.0)  # compiled already in this process
print(len(starts), len(ends), value)
"""

KERNELS = """
from twmm_wbc.compiled.jit import kernel

@kernel
def plus_one(x):
    return x + 1.0

@kernel
def twice_plus_one(x):
    return 2.0 * plus_one(x)
"""


def test_watch_compiles_sees_a_cold_cache_and_not_a_warm_one(tmp_path):
    """With an empty NUMBA_CACHE_DIR the first process compiles the two kernels (the events
    nest: the callee compiles inside its caller); the second loads them from that cache and
    reports nothing."""
    (tmp_path / "kernels.py").write_text(KERNELS)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("TWMM_NO_JIT", None)

    def counts() -> list[str]:
        out = subprocess.run([sys.executable, "-c", COMPILES, str(tmp_path)],
                             capture_output=True, text=True, env=env, check=True)  # fmt: skip
        return out.stdout.split()

    assert counts() == ["2", "2", "6.0"]  # cold: both kernels compiled
    assert any((tmp_path / "cache").rglob("*.nbi"))  # and written to the cache
    assert counts() == ["0", "0", "6.0"]  # warm: loaded from the cache, nothing said


def test_watch_compiles_is_silent_outside_its_block():
    import numba

    calls = []
    with jit.watch_compiles(lambda: calls.append("start"), lambda: calls.append("end")):
        pass

    @numba.njit
    def fresh(x):  # not cached: compiled when first called, after the block
        return x * 3.0

    assert fresh(1.0) == 3.0
    assert calls == []


def test_inline_kernels_are_inlined_and_callable():
    """kernel(inline=True): inlined into the kernels that call it (numba's inline="always"),
    an ordinary kernel from Python; a plain kernel is not inlined."""
    from twmm_wbc.compiled.tick import chain_tail, tail_rest
    from twmm_wbc.control.observers import dob_update, wheel_torques

    if not jit.ENABLED:
        return
    assert tail_rest.targetoptions.get("inline") == "always"
    assert wheel_torques.targetoptions.get("inline") == "always"
    assert chain_tail.targetoptions.get("inline", "never") == "never"
    assert dob_update.targetoptions.get("inline", "never") == "never"
    S = np.linspace(0.1, 1.6, 16).reshape(8, 2)  # (a started DOB: S[STARTED] != 0)
    S1, S2 = S.copy(), S.copy()
    args = (0.1, 0.4, 1.0, 0.3, 2.0, 1.5, 5.0)
    assert wheel_torques(*args, S1, False) == wheel_torques.py_func(*args, S2, False)
    np.testing.assert_array_equal(S1, S2)
