"""The 3D plant's policies: a **policy** is any callable ``(t, state) -> (tau_r, tau_l,
tau_arm)`` (time [s], the :class:`~twmm_wbc.robot.state.State`, torques [N m]) that drives a 3D
plant through a :class:`~.driver.PolicyDriver`; the open-loop torque schedule of a 3D scenario is
one (:class:`OpenLoopPolicy`), the controller another
(:class:`~.control_policy.ControlPolicy3D`). A scenario's run, with a policy given or its own, is
set up by :func:`~.setup.setup_run` (the 3D plants' steps: :mod:`.plant3d_setup`) and run by
the one runner; the names of the 3D runner before 0.3.0 (``twmm_wbc.sim.runner3d``) are served
here, the deprecated ones warning.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from twmm_wbc.deprecated import warn_renamed
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State

from ..plant.protocol import PlantBackend
from .driver import PolicyDriver
from .log_schema import CONTACT_CODES, log_columns3d  # noqa: F401 (their home was here)
from .plant3d_setup import build_plant, controller_robot, initial_state  # noqa: F401 (as well)
from .runner import KEEP_ROWS, RunLog, Sink, run

#: A policy: (t [s], state) -> (tau_r, tau_l [N m], tau_arm [N m], one per arm joint).
Policy = Callable[[float, State], tuple[float, float, np.ndarray]]


def run_policy(
    plant: PlantBackend,
    policy: Policy,
    initial: State,
    duration: float,
    fall_limit: float = math.radians(30.0),
    progress: Callable[[float], None] | None = None,
    on_tick: Callable[[dict], None] | None = None,
    sinks: Sequence[Sink] = (),
    keep_rows: int | None = KEEP_ROWS,
) -> RunLog:
    """Deprecated (removed after 0.3): ``run(plant, PolicyDriver(policy, fall_limit),
    initial, duration, ...)``, which this calls.

    Run ``duration`` [s] at the plant's dt; ``policy(t, state)`` gives each tick's torques.

    Each row holds the state at t, the torques applied from t (after the plant's clipping)
    and the ground forces at t under them. The run stops at the first row whose contact is
    not ``ok`` (that row is logged: status, time and wheel; not on a plant whose
    ``simulates_contact`` is true) or whose |q0| exceeds ``fall_limit`` [rad]; neither raises.

    Args:
        plant: the plant (a :class:`~twmm_wbc.sim.plant.protocol.PlantBackend`:
            :class:`~twmm_wbc.sim.plant.exact.Plant3D` or
            :class:`~twmm_wbc.sim.plant.mujoco_plant.MujocoPlant`; reset to ``initial`` here).
        policy: see :data:`Policy`.
        initial: the initial state. duration: [s]. fall_limit: [rad].
        progress: called with the fraction done every 100 ticks and at the end.
        on_tick: called every tick with the row as a dict (a live viewer).
            A policy with ``extra_columns`` (names) and ``values`` (an array of as many,
            the last call's) adds them to every row.
        sinks: each gets every block of rows (at most :data:`~.runner.BLOCK_ROWS`).
        keep_rows: the most rows kept in memory (None: all).
    """
    warn_renamed("sim.runner3d.run_policy", "sim.run.runner.run with a sim.run.driver.PolicyDriver")
    return run(plant, PolicyDriver(policy, fall_limit), initial, duration, progress, on_tick,
               sinks, keep_rows)  # fmt: skip


class OpenLoopPolicy:
    """The torque schedule of a 3D scenario as a :data:`Policy`.

    Args:
        commands: a :class:`~twmm_wbc.sim.scenario.parse.Scenario`'s commands: ``tau_r``, ``tau_l``
            (signals [N m]) and ``arm`` (``"gravity-hold"`` or one signal per joint).
        robot: the robot whose gravity torques hold the arm (the plant's).
    """

    def __init__(self, commands: dict, robot: Robot):
        from ..scenario.deprecated import ARM_GRAVITY_HOLD

        self.tau_r, self.tau_l = commands["tau_r"], commands["tau_l"]
        self.arm = commands["arm"]
        self.hold = self.arm == ARM_GRAVITY_HOLD
        self.robot = robot

    def __call__(self, t: float, state: State) -> tuple[float, float, np.ndarray]:
        if self.hold:
            arm = self.robot.generalized_gravity(state.chart())[3:]
        else:
            arm = np.array([s(t)[0] for s in self.arm])
        return self.tau_r(t)[0], self.tau_l(t)[0], arm


#: the deprecated names of the 3D runner: old name -> (new name, module, attribute): the one
#: result, log, status vocabulary and metrics record of every robot (a 3D run that ran its
#: duration is ``balanced``, ``ok`` before)
_RENAMED = {
    "Result3D": ("sim.run.experiments.RunResult", ".experiments", "RunResult"),
    "RunLog3D": ("sim.run.runner.RunLog", ".runner", "RunLog"),
    "STATUSES_3D": ("sim.run.runner.STATUSES (ok -> balanced)", ".runner", "STATUSES"),
    "Metrics3D": ("sim.run.metrics.MetricsAccumulator", ".metrics", "MetricsAccumulator"),
}


def __getattr__(name: str):
    """A deprecated name of :data:`_RENAMED`, with a :class:`DeprecationWarning`."""
    if name not in _RENAMED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    new, module, attribute = _RENAMED[name]
    warn_renamed(f"sim.runner3d.{name}", new)
    return getattr(importlib.import_module(module, __package__), attribute)


def run_scenario3d(
    sc,
    policy: Policy | None = None,
    progress: Callable[[float], None] | None = None,
    on_tick: Callable[[dict], None] | None = None,
    trajectory: str | Path | None = None,
    keep_rows: int | None = KEEP_ROWS,
):
    """Deprecated (removed after 0.3): :func:`~.experiments.run_scenario`, the one entry point
    for every scenario, which this calls."""
    from .experiments import run_scenario

    warn_renamed("sim.runner3d.run_scenario3d", "sim.run.experiments.run_scenario")
    return run_scenario(sc, progress=progress, on_tick=on_tick, trajectory=trajectory,
                        keep_rows=keep_rows, policy=policy)  # fmt: skip
