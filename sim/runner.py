"""Closed-loop runs: controller + plant at the control rate, with a log of every tick."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from twmm_wbc.controller import Command, WholeBodyController
from twmm_wbc.state import PhysicalState

from .plant import Plant
from .sensors import PitchSensor


@dataclass
class RunLog:
    """Trajectory of a run, one row per control tick (SI units, angles in rad).

    Attributes:
        columns: name -> array. Always: t, the state names (x, theta_w, q0, q1.., dx, dq0,
            dq1..), tau_w, tau1.., q0_cmd, x_cog, z_cog, x_cog_cmd, z_cog_cmd, v_cmd.
        fallen: whether the run ended with the robot fallen; t_end: last time [s].
        saturated_steps: ticks in which a torque limit clipped.
        controller_time, controller_calls: wall time spent in ``controller.step`` [s] and the
            number of calls.
    """

    columns: dict[str, np.ndarray] = field(default_factory=dict)
    fallen: bool = False
    t_end: float = 0.0
    saturated_steps: int = 0
    controller_time: float = 0.0
    controller_calls: int = 0

    @property
    def mean_step_time(self) -> float:
        """Mean wall time of one controller step [s]."""
        return self.controller_time / max(1, self.controller_calls)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]


def run_closed_loop(
    plant: Plant,
    controller: WholeBodyController,
    initial: PhysicalState,
    duration: float,
    command: Callable[[float], Command],
    sensor: PitchSensor | None = None,
    progress: Callable[[float], None] | None = None,
    on_tick: Callable[[dict], None] | None = None,
) -> RunLog:
    """Run ``duration`` seconds; ``command(t)`` gives the command of each tick.

    The run stops early, without raising, when the controller reports a fall. x_cog, z_cog
    are the plant's true arm CoG; the commands come from the controller's log (NaN when the
    arm holds a joint posture). ``progress(fraction)`` is called every 100 ticks;
    ``on_tick(row)`` every tick with that tick's logged values (e.g. a live viewer).
    """
    plant.reset(initial)
    sensor = sensor or PitchSensor(dt=controller.dt)
    sensor.reset()
    meas = sensor.measure(0.0, initial)
    controller.reset(meas)
    n_steps = round(duration / controller.dt)
    fall_limit = controller.config.fall_limit
    n_arm = plant.robot.n_arm
    names = initial.names()
    rows: dict[str, list[float]] = {k: [] for k in ["t", *names, "tau_w"]}
    for i in range(1, n_arm + 1):
        rows[f"tau{i}"] = []
    for k in ("q0_cmd", "x_cog", "z_cog", "x_cog_cmd", "z_cog_cmd", "v_cmd"):
        rows[k] = []
    fallen = False
    saturated = 0
    ctrl_time = 0.0
    t = 0.0
    robot = plant.robot
    true_cog = robot.arm_cog(*initial.reduced(robot.R))  # refilled every tick
    for k in range(n_steps + 1):
        t = k * controller.dt
        state = plant.state
        meas = sensor.measure(t, state) if k else meas
        cmd = command(t)
        t0 = time.perf_counter()
        tau = controller.step(meas, cmd)
        ctrl_time += time.perf_counter() - t0
        log = controller.log()
        fallen = fallen or controller.fallen or abs(state.q0) > fall_limit
        rows["t"].append(t)
        for name, value in state.as_dict().items():
            rows[name].append(value)
        rows["tau_w"].append(tau.tau_w)
        for i in range(n_arm):
            rows[f"tau{i + 1}"].append(float(tau.tau_arm[i]))
        rows["q0_cmd"].append(log.get("q0_cmd", math.nan))
        # the plant's (payload included), not the controller's belief
        robot.arm_cog(*state.reduced(robot.R), out=true_cog)
        rows["x_cog"].append(float(true_cog.pos[0]))
        rows["z_cog"].append(float(true_cog.pos[1]))
        rows["x_cog_cmd"].append(log.get("x_cog_cmd", math.nan))
        rows["z_cog_cmd"].append(log.get("z_cog_cmd", math.nan))
        rows["v_cmd"].append(math.nan if cmd.v is None else cmd.v)
        if on_tick is not None:
            on_tick({name: col[-1] for name, col in rows.items()})
        if controller.fallen or k == n_steps:
            break
        info = plant.step(tau.tau_w, tau.tau_arm)
        saturated += int(info.saturated)
        if progress is not None and k % 100 == 0:
            progress(t / duration)
    cols = {k: np.asarray(v, dtype=float) for k, v in rows.items()}
    return RunLog(
        columns=cols,
        fallen=fallen,
        t_end=t,
        saturated_steps=saturated,
        controller_time=ctrl_time,
        controller_calls=len(cols["t"]),
    )
