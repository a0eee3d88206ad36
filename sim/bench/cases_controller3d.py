"""Benchmark cases of the 3D controller: its tick, the closed loop with Plant3D (bare and through
the runner), and the peer.

The tick replays a recorded closed-loop run (driving at 0.5 m/s, turning at 0.33 rad/s with
the CoG held) into a controller reset before every round, so it times the normal path on the
same inputs every round. Each public function returns a
:attr:`~.framework.Benchmark.make` factory ``(ctx, quick) -> Case``.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin

from twmm_wbc.robot.params import TABLE4_POSTURE_DEG

from ..plant.exact import Plant3D
from .framework import BenchContext, Case

#: the command of the recorded runs: the figure-eight's speed and yaw rate
V, W = 0.5, 0.5 / 1.5


@functools.cache
def _setup(robot: str):
    """The robot, its test posture and the initial state (driving at V, W, static pitch)."""
    from twmm_wbc.robot.loading import load_robot
    from twmm_wbc.robot.state import State

    r = load_robot(robot)
    if robot == "paper":
        q = np.radians(TABLE4_POSTURE_DEG)
    else:
        q = 0.5 * (np.maximum(r.lower, -np.pi) + np.minimum(r.upper, np.pi))
        if robot == "panda":
            q[3] = -1.5
    state0 = State(q0=r.static_equilibrium_pitch(q), q=q, dq=np.zeros(r.n_arm), v=V,
                          dpsi=W)  # fmt: skip
    return r, q, state0


def _controller(robot: str, ee: bool, options: tuple = ()):
    """A fresh controller of ``robot`` and the end-effector target it holds with ``ee`` (the
    start position 3 cm further forward, in the vehicle frame); ``options``: (name, value)
    pairs of the controller's options (e.g. its estimator; none: its defaults)."""
    from twmm_wbc.control.controller import Controller

    r, _, state0 = _setup(robot)
    ctrl = Controller(r, **dict(options))
    target = None
    if ee:
        target = r.ee(state0.chart(), state0.rates()).pose.translation + np.array([0.03, 0, 0])
    return ctrl, target


def _reset(ctrl, target, state0) -> None:
    ctrl.reset(state0)
    if target is not None:
        ctrl.ee_task.set_target(target, frame="vehicle")


@functools.cache
def _recorded(robot: str, ticks: int, ee: bool):
    """The measurements of a closed-loop run of ``ticks`` ticks, and whether it stayed up."""
    from twmm_wbc.control.controller import Command

    r, _, state0 = _setup(robot)
    plant = Plant3D(r)
    ctrl, target = _controller(robot, ee)
    plant.reset(state0)
    _reset(ctrl, target, state0)
    cmd = Command(v=V, w=W)
    meas = []
    for _ in range(ticks):
        s = plant.state
        meas.append(s)
        tau = ctrl.step(s, cmd)
        plant.step(tau)
    return meas, cmd, not ctrl.fallen


def controller3d_step(robot: str, ee: bool = False, options: tuple = ()):
    """A factory timing Controller.step on a recorded run of ``robot``, with
    an end-effector target below the CoG task if ``ee``, with the controller ``options``
    (:func:`_controller`; the recorded run's controller has the defaults)."""

    def make(ctx: BenchContext, quick: bool) -> Case:
        ticks = 50 if quick else 500
        r, _, state0 = _setup(robot)
        meas, cmd, upright = _recorded(robot, ticks, ee)
        ctrl, target = _controller(robot, ee, options)
        step = ctrl.step

        def prepare() -> None:
            _reset(ctrl, target, state0)

        def run() -> None:
            for m in meas:
                step(m, cmd)

        def extra() -> dict:
            rows = len(ctrl.parts()["task"].rows)
            est = ctrl.estimator
            return {"fallen": not upright, "ticks": ticks, "n_arm": r.n_arm, "cog_rows": rows,
                    "ee_task": ee, "arm_torque": ctrl.config.arm_torque,
                    "estimator": None if est is None else type(est).__name__,
                    "estimator_updates": None if est is None else est.updates}  # fmt: skip

        return Case(run=run, calls=ticks, prepare=prepare, extra=extra)

    return make


def closed_loop3d_tick(robot: str):
    """A factory timing one closed-loop tick: controller step + Plant3D.step."""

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


def pink_solve_ik_3d(robot: str):
    """The peer on the 3D model of ``robot``: Pink's solve_ik with a ComTask, a FrameTask on
    the end effector (position) and a PostureTask (DAQP), or None without Pink."""

    def make(ctx: BenchContext, quick: bool) -> Case | None:
        try:
            import pink
            from pink.tasks import ComTask, FrameTask, PostureTask
        except ImportError:
            return None
        import qpsolvers

        solver = "daqp" if "daqp" in qpsolvers.available_solvers else "osqp"
        r, _, state0 = _setup(robot)
        q = r.q_pin(state0.chart())
        conf = pink.Configuration(r.model, r.model.createData(), q)
        com = ComTask(cost=1.0)
        com.set_target(pin.centerOfMass(r.model, r.model.createData(), q) + np.array([0.01, 0, 0]))
        frame = FrameTask("ee", position_cost=1.0, orientation_cost=0.0)
        frame.set_target(conf.get_transform_frame_to_world("ee"))
        posture = PostureTask(cost=1e-3)
        posture.set_target(q)
        tasks = [com, frame, posture]
        n = 50 if quick else 500

        def run() -> None:
            for _ in range(n):
                pink.solve_ik(conf, tasks, 1e-3, solver=solver)

        return Case(run=run, calls=n, extra=lambda: {"solver": solver})

    return make
