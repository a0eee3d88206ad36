"""Benchmark cases of the closed loop for every robot: controller + plant ticks, bare and
through the runner (experiment 1 on the sagittal plant; a 3D robot driving and turning on
Plant3D).

Each public function is, or returns, a :attr:`~.framework.Benchmark.make` factory:
``(ctx, quick) -> Case``. The entries that name them are in :data:`.cases.BENCHMARKS`.
"""

from __future__ import annotations

import math

import numpy as np

from twmm_wbc.robot.state import State

from ..plant.exact import Plant3D
from ..plant.sagittal import Plant
from .cases_controller import V, W, _setup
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


def closed_loop3d_tick(robot: str):
    """A factory timing one 3D closed-loop tick of ``robot``: controller step + Plant3D.step,
    from the 3D controller cases' start with their command (V, W, the CoG held)."""

    def make(ctx: BenchContext, quick: bool) -> Case:
        from twmm_wbc.control.controller import Command, Controller

        r, _, state0 = _setup(robot)
        plant = Plant3D(r)
        ctrl = Controller(r)
        cmd = Command(v=V, w=W)
        ticks = 50 if quick else 500

        def prepare() -> None:
            plant.reset(state0)
            ctrl.reset(state0)

        def run() -> None:
            for _ in range(ticks):
                tau = ctrl.step(plant.state, cmd)
                plant.step(tau)

        def extra() -> dict:
            return {"fallen": bool(ctrl.fallen), "dt": plant.dt}

        return Case(run=run, calls=ticks, prepare=prepare, extra=extra)

    return make


def _scenario(robot: str):
    """A controlled 3D scenario of ``robot`` with closed_loop3d_tick's command (V, W, the CoG
    held) and the default controller settings, as ``twmm run`` parses one."""
    from ..scenario.parse import parse_scenario

    data = {"name": f"bench-{robot}", "robot": robot, "duration": 1.0, "dt": 1e-3,
            "commands": {"v": V, "w": W}}  # fmt: skip
    return parse_scenario(data)


def runner3d_tick(robot: str):
    """A factory timing one tick of the 3D runner (runner.run, a PolicyDriver with the 3D
    controller's ControlPolicy3D: its command, the per-tick log and the policy's columns) on
    closed_loop3d_tick's robot, start, command and plant: the pair's difference is the
    runner's bookkeeping."""

    def make(ctx: BenchContext, quick: bool) -> Case:
        from ..run.control_policy import ControlPolicy3D
        from ..run.driver import PolicyDriver
        from ..run.runner import run as run_loop

        r, _, state0 = _setup(robot)
        plant = Plant3D(r)
        sc = _scenario(robot)
        duration = 0.2 if quick else 2.0  # (as runner_exp1: a run's own cost spread as in it)
        policy = [None]
        fallen = [False]

        def prepare() -> None:  # a fresh policy resets its controller on its first tick
            policy[0] = ControlPolicy3D(sc.control, r, plant.dt, sc.fall_limit)

        def run() -> None:
            log = run_loop(plant, PolicyDriver(policy[0], sc.fall_limit), state0, duration)
            fallen[0] = log.fallen

        def extra() -> dict:
            return {"fallen": fallen[0], "dt": plant.dt}

        calls = round(duration / plant.dt) + 1
        return Case(run=run, calls=calls, prepare=prepare, extra=extra)

    return make
