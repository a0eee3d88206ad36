"""Benchmark cases of the plants (the sagittal one, the 3D one, MuJoCo) and their Pinocchio
floors (pin.aba, pin.computeMinverse on the same models).

Each public function is, or returns, a :attr:`~.framework.Benchmark.make` factory:
``(ctx, quick) -> Case``; every plant case times zero-torque steps through
:func:`~.framework.stepping`.
The entries that name them are in :data:`.cases.BENCHMARKS`.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pinocchio as pin

from twmm_wbc.control.command import Torques
from twmm_wbc.robot.state import State

from ..plant.exact import Plant3D
from ..plant.sagittal import Plant
from .framework import RESET_PITCH, BenchContext, Case, stepping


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

    def extra(one_step) -> dict:  # an untimed round: the sub-steps the timed rounds used
        most = 0
        for _ in range(steps):
            one_step()
            most = max(most, plant.last_substeps)
        return {"max_substeps": most, "q0_end_deg": math.degrees(plant.state.q0),
                "dt": plant.dt}  # fmt: skip

    torques = Torques.sagittal(0.0, np.zeros(plant.robot.n_arm))
    return stepping(plant, ctx.state0, torques, steps, extra)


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

    def extra(one_step) -> dict:
        for _ in range(steps):
            info = one_step()
        return {"at_stop": list(info.at_stop), "dt": plant.dt}

    return stepping(plant, state0, Torques.sagittal(0.0, tau_arm), steps, extra)


def plant_step_constrained(ctx: BenchContext, quick: bool) -> Case:
    """:func:`plant_step` with ``Plant(method="constrained")``, the reference formulation."""
    return plant_step(ctx, quick, "constrained")


def _aba(m: pin.Model, d: pin.Data, q: np.ndarray, v: np.ndarray, quick: bool) -> Case:
    """The case timing pin.aba(m, d, q, v, 0) (a plant's floor), 200 or 2,000 calls a round."""
    tau = np.zeros(m.nv)
    n = 200 if quick else 2000

    def run() -> None:
        for _ in range(n):
            pin.aba(m, d, q, v, tau)

    return Case(run=run, calls=n)


def pin_aba(ctx: BenchContext, quick: bool) -> Case:
    """pin.aba on the rolling model, as each RK4 stage of Plant.step calls it."""
    plant = ctx.plant
    plant.reset(ctx.state0)
    return _aba(plant._model, plant._data, plant._y.copy(), plant._v.copy(), quick)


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


@functools.cache
def _plant3d(robot: str) -> tuple[Plant3D, State]:
    """The 3D plant of ``robot`` ("paper" or a preset) and the state rounds start from: the
    static-equilibrium pitch + RESET_PITCH, the arm at rest (Table 4 for the paper's, else
    mid-range). Without joint stops (the paper's falling arm reaches one at step 168 of 200):
    the step timed is the fused one, its check in the last stage included, that a step
    reaching no stop takes."""
    from twmm_wbc.robot.loading import load_robot

    from ..run.engine_compare import rest_posture

    r = load_robot(robot)
    q_arm = rest_posture(r)
    q0 = r.static_equilibrium_pitch(q_arm) + RESET_PITCH
    return Plant3D(r, joint_stops=False), State(q0=q0, q=q_arm, dq=np.zeros(r.n_arm))


def _zero_per_wheel(plant) -> Torques:
    """Zero torques on both wheels and the arm of a 3D plant."""
    return Torques.per_wheel(0.0, 0.0, np.zeros(plant.robot.n_arm))


def plant3d_step(robot: str):
    """A factory timing Plant3D.step (zero torques, ground forces included) on ``robot``."""

    def make(ctx: BenchContext, quick: bool) -> Case:
        plant, state0 = _plant3d(robot)
        steps = 50 if quick else 200

        def extra(one_step) -> dict:
            most = 0
            for _ in range(steps):
                one_step()
                most = max(most, plant.last_substeps)
            return {"max_substeps": most, "q0_end_deg": math.degrees(plant.state.q0),
                    "nv": plant.model.nv}  # fmt: skip

        return stepping(plant, state0, _zero_per_wheel(plant), steps, extra)

    return make


def pin_aba_3d(robot: str):
    """A factory timing pin.aba on the 3D plant's full model of ``robot`` (the floor)."""

    def make(ctx: BenchContext, quick: bool) -> Case:
        plant, state0 = _plant3d(robot)
        plant.reset(state0)
        return _aba(plant.model, plant.data, plant.q_pin(), plant.v_pin(), quick)

    return make


def mujoco_step(robot: str):
    """A factory timing MujocoPlant.step (zero torques, the ground forces from MuJoCo's
    contacts) on ``robot`` from the state Plant3D's rounds start from, at its default settings
    (two MuJoCo steps of 0.5 ms per 1 ms step); None without mujoco."""

    def make(ctx: BenchContext, quick: bool) -> Case | None:
        try:
            import mujoco  # noqa: F401
        except ImportError:
            return None
        from ..plant.mujoco_plant import MujocoPlant

        exact, state0 = _plant3d(robot)
        plant = MujocoPlant(exact.robot, mu=1.0, joint_stops=False)
        steps = 50 if quick else 200

        def extra(one_step) -> dict:
            for _ in range(steps):
                one_step()
            return {"mujoco_steps_per_step": plant.n_substeps,
                    "q0_end_deg": math.degrees(plant.state.q0)}  # fmt: skip

        return stepping(plant, state0, _zero_per_wheel(plant), steps, extra)

    return make
