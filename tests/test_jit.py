"""The compiled kernels: compiled here, and the same numbers as their Python source."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

from twmm_wbc import jit

SCRIPT = r"""
import json, numpy as np
from twmm_wbc.sim.plant import Plant
from twmm_wbc import PhysicalState, load_robot
from twmm_wbc.controller import Command, WholeBodyController
from twmm_wbc.jit import ENABLED
robot = load_robot()
plant = Plant(robot)
ctrl = WholeBodyController(robot, arm_task="cog")
st = PhysicalState(q0=0.02, q=np.radians([-30.0, 88.0, 55.0]), dq=np.zeros(3))
plant.reset(st)
ctrl.reset(st)
for k in range(300):
    tau = ctrl.step(plant.state, Command(x_cog=-0.01 + 1e-4 * k, z_cog=0.33))
    plant.step(tau.tau_w, tau.tau_arm)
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
    from twmm_wbc.cog_task import wpi_tick

    assert hasattr(wpi_tick, "py_func") and wpi_tick.py_func is not wpi_tick


def test_python_fallback_runs_the_same_closed_loop():
    """300 ticks of controller + plant with the kernels compiled and as plain Python agree to
    rounding: the compiled code does what its source says (and the fallback works)."""
    compiled, python = _run(False), _run(True)
    assert compiled["jit"] and not python["jit"]
    np.testing.assert_allclose(compiled["y"], python["y"], atol=1e-10)
    np.testing.assert_allclose(compiled["v"], python["v"], atol=1e-8)
    assert abs(compiled["y"][1] - 0.02) > 1e-4  # the pitch moved: not a run at rest
