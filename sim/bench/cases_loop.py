"""Benchmark cases of the closed loop: ticks of experiment 1, bare and through the runner.

Each function is a :attr:`~.framework.Benchmark.make` factory: ``(ctx, quick) -> Case``. The
entries that name them are in :data:`.cases.BENCHMARKS`.
"""

from __future__ import annotations

import math

import numpy as np

from twmm_wbc.robot.state import State

from ..plant.sagittal import Plant
from .framework import BenchContext, Case


def _exp1_setup():
    """exp1's scenario, plant, controller and initial state."""
    from twmm_wbc.control.controller import Controller

    from ..run.experiments import build_robots, controller_options
    from ..scenario.parse import load_scenario

    sc = load_scenario("exp1")
    plant_robot, ctrl_robot = build_robots(sc)
    plant = Plant(plant_robot, dt=sc.dt)
    ctrl = Controller(ctrl_robot, **controller_options(sc))
    n = plant_robot.n_arm
    init = State.planar(q0=sc.initial["q0"], q=np.array(sc.initial["q"]), dq=np.zeros(n))
    return sc, plant, ctrl, init


def closed_loop_exp1(ctx: BenchContext, quick: bool) -> Case:
    """Ticks of exp1 in sequence: its command, Controller.step, Plant.step.

    The rounds continue one run (no reset), so they cover exp1's hold and its CoG sine.

    Returns:
        The case; its extra reports dt [s], the simulated time [s], whether the robot fell and
        the largest |pitch| at the end of a round [deg].
    """
    from ..run.experiments import scenario_command

    sc, plant, ctrl, init = _exp1_setup()
    plant.reset(init)
    ctrl.reset(init)
    command = scenario_command(sc)
    ticks = 100 if quick else 1000
    k0 = [0]
    worst = [0.0]

    def run() -> None:
        step, pstep, dt = ctrl.step, plant.step, plant.dt
        k = k0[0]
        for _ in range(ticks):
            meas = plant.state
            tau = step(meas, command(k * dt))
            pstep(tau)
            k += 1
        k0[0] = k
        worst[0] = max(worst[0], abs(plant.state.q0))

    def extra() -> dict:
        return {"dt": plant.dt, "simulated_s": k0[0] * plant.dt, "fallen": bool(ctrl.fallen),
                "max_abs_q0_deg_at_round_ends": math.degrees(worst[0])}  # fmt: skip

    return Case(run=run, calls=ticks, extra=extra)


def runner_exp1(ctx: BenchContext, quick: bool) -> Case:
    """exp1 through runner.run with a ControllerDriver (the loop of ``twmm run``: sensor,
    logging, true CoG).

    Returns:
        The case; one call is one tick; its extra reports dt [s].
    """
    from ..run.driver import ControllerDriver
    from ..run.experiments import scenario_command
    from ..run.runner import run as run_loop

    sc, plant, ctrl, init = _exp1_setup()
    duration = 0.2 if quick else 2.0

    def run() -> None:
        run_loop(plant, ControllerDriver(ctrl, scenario_command(sc)), init, duration)

    return Case(run=run, calls=round(duration / sc.dt) + 1, extra=lambda: {"dt": sc.dt})
