"""Benchmark cases of the 3D plant beside its Pinocchio floor, pin.aba on the same model.

Each factory is a :attr:`~.framework.Benchmark.make` factory ``(ctx, quick) -> Case``; the
robots are built on first use and shared by a plant case and its floor.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from twmm_wbc.control.command import Torques
from twmm_wbc.robot.state import State

from ..plant.exact import Plant3D
from .framework import RESET_PITCH, BenchContext, Case


@functools.cache
def _plant(robot: str) -> tuple[Plant3D, object]:
    """The 3D plant of ``robot`` ("paper" or a preset) and the state rounds start from: the
    static-equilibrium pitch + RESET_PITCH, the arm at Table 4 (paper) or mid-range. Without
    joint stops (the paper's falling arm reaches one at step 168 of 200): the step timed is
    the fused one, its check in the last stage included, that a step reaching no stop
    takes."""
    from twmm_wbc.robot.loading import load_robot

    from ..run.engine_compare import rest_posture

    r = load_robot(robot)
    q_arm = rest_posture(r)
    q0 = r.static_equilibrium_pitch(q_arm) + RESET_PITCH
    return Plant3D(r, joint_stops=False), State(q0=q0, q=q_arm, dq=np.zeros(r.n_arm))


def _stepping(plant: Plant3D, state0: State, steps: int,
              extra: Callable[[Callable[[], None]], dict]) -> Case:  # fmt: skip
    """The case timing ``steps`` zero-torque steps of a 3D plant from ``state0``; ``extra``
    (called after a reset) runs them once more and reports."""
    torques = Torques.per_wheel(0.0, 0.0, np.zeros(plant.robot.n_arm))
    step = plant.step

    def prepare() -> None:
        plant.reset(state0)

    def run() -> None:
        for _ in range(steps):
            step(torques)

    def report() -> dict:
        plant.reset(state0)
        return extra(lambda: step(torques))

    return Case(run=run, calls=steps, prepare=prepare, extra=report)


def plant3d_step(robot: str):
    """A factory timing Plant3D.step (zero torques, ground forces included) on ``robot``."""

    def make(ctx: BenchContext, quick: bool) -> Case:
        plant, state0 = _plant(robot)
        steps = 50 if quick else 200

        def extra(one_step) -> dict:
            most = 0
            for _ in range(steps):
                one_step()
                most = max(most, plant.last_substeps)
            return {"max_substeps": most, "q0_end_deg": math.degrees(plant.state.q0),
                    "nv": plant.model.nv}  # fmt: skip

        return _stepping(plant, state0, steps, extra)

    return make


def pin_aba_3d(robot: str):
    """A factory timing pin.aba on the 3D plant's full model of ``robot`` (the floor)."""

    def make(ctx: BenchContext, quick: bool) -> Case:
        plant, state0 = _plant(robot)
        plant.reset(state0)
        m, d = plant.model, plant.data
        q, v = plant.q_pin(), plant.v_pin()
        tau = np.zeros(m.nv)
        n = 200 if quick else 2000

        def run() -> None:
            for _ in range(n):
                pin.aba(m, d, q, v, tau)

        return Case(run=run, calls=n)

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

        exact, state0 = _plant(robot)
        plant = MujocoPlant(exact.robot, mu=1.0, joint_stops=False)
        steps = 50 if quick else 200

        def extra(one_step) -> dict:
            for _ in range(steps):
                one_step()
            return {"mujoco_steps_per_step": plant.n_substeps,
                    "q0_end_deg": math.degrees(plant.state.q0)}  # fmt: skip

        return _stepping(plant, state0, steps, extra)

    return make
