"""Benchmark cases of the plant and its Pinocchio floor (pin.aba, pin.computeMinverse).

Each function is a :attr:`~.framework.Benchmark.make` factory: ``(ctx, quick) -> Case``. The
entries that name them are in :data:`.cases.BENCHMARKS`.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from twmm_wbc.control.command import Torques
from twmm_wbc.robot.state import State

from ..plant.sagittal import Plant
from .framework import BenchContext, Case


def plant_step(ctx: BenchContext, quick: bool, method: str = "rolling") -> Case:
    """Plant.step with zero torques from the context's state, on the path no joint stop
    concerns (the fast path, its check in the last stage included).

    The plant is built with ``joint_stops=False``: the falling arm of this run reaches a stop
    at step 167 of 200, which the stops would integrate on their slower path
    (:func:`plant_step_at_stop` times that one); without them the run, its sub-steps and its
    check are those of a step that reaches no stop.

    Args:
        ctx: the shared context; its plant is used for the default method.
        quick: few steps per round.
        method: the plant's formulation, "rolling" or "constrained" (a new plant).

    Returns:
        The case; its extra reports the most sub-steps of a step, the final pitch [deg] and
        the plant's dt [s].
    """
    plant = Plant(ctx.plant.robot, dt=ctx.plant.dt, method=method, joint_stops=False)
    steps = 50 if quick else 200
    torques = Torques.sagittal(0.0, np.zeros(plant.robot.n_arm))
    step = plant.step

    def prepare() -> None:
        plant.reset(ctx.state0)

    def run() -> None:
        for _ in range(steps):
            step(torques)

    def extra() -> dict:
        # One untimed round to report the sub-steps the timed rounds used.
        plant.reset(ctx.state0)
        most = 0
        for _ in range(steps):
            step(torques)
            most = max(most, plant.last_substeps)
        return {
            "max_substeps": most,
            "q0_end_deg": math.degrees(plant.state.q0),
            "dt": plant.dt,
        }

    return Case(run=run, calls=steps, prepare=prepare, extra=extra)


def plant_step_at_stop(ctx: BenchContext, quick: bool) -> Case:
    """Plant.step with joint 1 pressed into its upper stop by its motor's limit torque (the
    stopped path of :mod:`~twmm_wbc.sim.plant.joint_stops`: the joint held by its constraint
    torque), from the context's state with joint 1 on that stop.

    Returns:
        The case; its extra reports the joints at a stop at the end and the plant's dt [s].
    """
    plant = ctx.plant
    r = plant.robot
    steps = 20 if quick else 100
    tau_arm = np.zeros(r.n_arm)
    tau_arm[0] = r.arm_effort[0]
    q = ctx.state0.q.copy()
    q[0] = r.upper[0]
    state0 = State.planar(q0=ctx.state0.q0, q=q, dq=np.zeros(r.n_arm))
    torques = Torques.sagittal(0.0, tau_arm)
    step = plant.step

    def prepare() -> None:
        plant.reset(state0)

    def run() -> None:
        for _ in range(steps):
            step(torques)

    def extra() -> dict:
        plant.reset(state0)
        for _ in range(steps):
            info = step(torques)
        return {"at_stop": list(info.at_stop), "dt": plant.dt}

    return Case(run=run, calls=steps, prepare=prepare, extra=extra)


def plant_step_constrained(ctx: BenchContext, quick: bool) -> Case:
    """:func:`plant_step` with ``Plant(method="constrained")``, the reference formulation."""
    return plant_step(ctx, quick, "constrained")


def pin_aba(ctx: BenchContext, quick: bool) -> Case:
    """pin.aba on the rolling model, as each RK4 stage of Plant.step calls it."""
    plant = ctx.plant
    plant.reset(ctx.state0)
    m, d = plant._model, plant._data
    y, v = plant._y.copy(), plant._v.copy()
    tau = np.zeros(m.nv)
    n = 200 if quick else 2000

    def run() -> None:
        for _ in range(n):
            pin.aba(m, d, y, v, tau)

    return Case(run=run, calls=n)


def pin_aba_full(ctx: BenchContext, quick: bool) -> Case:
    """pin.aba with the WORLD convention on the full model (wheels as joints)."""
    m, d = ctx.plant.model, ctx.plant.data
    q, v, tau = ctx.q, ctx.v, ctx.tau
    n = 200 if quick else 2000
    world = pin.Convention.WORLD

    def run() -> None:
        for _ in range(n):
            pin.aba(m, d, q, v, tau, world)

    return Case(run=run, calls=n)


def pin_minverse(ctx: BenchContext, quick: bool) -> Case:
    """pin.computeMinverse on the full model."""
    m, d, q = ctx.plant.model, ctx.plant.data, ctx.q
    n = 200 if quick else 2000

    def run() -> None:
        for _ in range(n):
            pin.computeMinverse(m, d, q)

    return Case(run=run, calls=n)
