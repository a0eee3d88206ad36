"""The timing framework of the benchmarks: what a benchmark is, and how it is timed.

A :class:`Benchmark` is a name, a description and a factory that, given the shared
:class:`BenchContext`, returns a :class:`Case` — an untimed ``prepare`` run before every round
and a timed ``run`` that makes ``calls`` calls. :func:`time_interleaved` times all cases over
several rounds with :func:`time.perf_counter`, the rounds of all benchmarks interleaved, and
returns one :class:`Result` per benchmark (median and minimum time per call over the rounds).

The cases of every layer time their loops through the wrappers here: :func:`stepping` (a
plant's steps), :func:`record_closed_loop` and :func:`replaying` (a controller's recorded ticks).
Nothing here knows a particular benchmark: the entries are in :mod:`.cases`.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from twmm_wbc.robot.loading import load_robot
from twmm_wbc.robot.params import TABLE4_POSTURE_DEG
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State

from ..plant.sagittal import Plant

#: Pitch the plant is reset to before each timed round [rad]: near upright, so the robot does
#: not fall within a round and the plant keeps its minimum number of sub-steps.
RESET_PITCH = 0.01


def _noop() -> None:
    return None


@dataclass
class BenchContext:
    """Objects shared by the benchmarks (built once per run).

    Attributes:
        plant: the default plant (dt = 1 ms). robot: its robot (the shipped one; the plant's
            model is its ``planar``).
        state0: the physical state every plant round starts from.
        q: the Pinocchio configuration of that state (full model).
        v: its Pinocchio velocity [rad/s, m/s].
        tau: a zero Pinocchio torque [N m].
    """

    plant: Plant
    state0: State
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    robot: Robot

    @staticmethod
    def default(dt: float = 1e-3) -> BenchContext:
        """The context of the default robot at :data:`RESET_PITCH`, arm at Table 4.

        Args:
            dt: the plant's time step [s].

        Returns:
            The context; its plant is reset to ``state0``.
        """
        robot = load_robot()
        plant = Plant(robot, dt=dt)
        n = plant.robot.n_arm
        q_arm = np.radians(TABLE4_POSTURE_DEG) if n == 3 else np.zeros(n)
        state0 = State.planar(q0=RESET_PITCH, q=q_arm, dq=np.zeros(n))
        plant.reset(state0)
        q = plant.robot.chart_to_q(plant.y).copy()
        v = plant.v.copy()
        tau = np.zeros(plant.model.nv)
        return BenchContext(plant=plant, state0=state0, q=q, v=v, tau=tau, robot=robot)


@dataclass
class Case:
    """One prepared benchmark.

    Attributes:
        run: the timed work of one round; makes ``calls`` calls of the thing measured.
        calls: calls per round.
        prepare: untimed set-up before every round (e.g. a plant reset).
        extra: called once after all rounds; its dict goes into the report (e.g. sub-steps).
    """

    run: Callable[[], None]
    calls: int
    prepare: Callable[[], None] = _noop
    extra: Callable[[], dict] | None = None


@dataclass(frozen=True)
class Benchmark:
    """A named benchmark.

    Attributes:
        name: key in the report and the JSON file.
        description: what one call is.
        make: builds the :class:`Case` from the shared context; ``quick`` asks for few calls.
            It returns None for an optional peer that is not installed (the run skips it).
    """

    name: str
    description: str
    make: Callable[[BenchContext, bool], Case | None]


@dataclass
class Result:
    """Timing of one benchmark.

    Attributes:
        name: the benchmark's name.
        description: what one call is.
        rounds: timed rounds.
        calls: calls per round.
        per_call_us: time per call of each round [us].
        extra: the case's extra report entries.
    """

    name: str
    description: str
    rounds: int
    calls: int
    per_call_us: list[float] = field(default_factory=list)
    extra: dict = field(default_factory=dict)

    @property
    def median_us(self) -> float:
        """Median time per call over the rounds [us]."""
        return statistics.median(self.per_call_us)

    @property
    def min_us(self) -> float:
        """Minimum time per call over the rounds [us]."""
        return min(self.per_call_us)

    def as_dict(self) -> dict:
        """The result as a JSON-ready dict (the report's entry of this benchmark)."""
        return {
            "description": self.description,
            "median_us": self.median_us,
            "min_us": self.min_us,
            "rounds": self.rounds,
            "calls_per_round": self.calls,
            "per_call_us": self.per_call_us,
            **self.extra,
        }


def time_interleaved(cases: list[tuple[Benchmark, Case]], rounds: int) -> dict[str, Result]:
    """Time every case over ``rounds`` rounds, round-robin.

    Round k of every benchmark runs before round k + 1 of any. A slow spell of the machine (a
    busy neighbour on a shared host lasts seconds) then hits all benchmarks alike, so the ratios
    between them, which the targets are stated in, hold up better than with one benchmark timed
    after another. Every case runs once untimed first (warm-up, and numba's compilation or cache
    load).

    Args:
        cases: the benchmarks with their prepared cases, in report order.
        rounds: timed rounds per benchmark.

    Returns:
        The results by benchmark name, in the order of ``cases``.
    """
    clock = time.perf_counter
    results = {}
    for b, case in cases:
        results[b.name] = Result(b.name, b.description, rounds, case.calls)
        case.prepare()
        case.run()
    for _ in range(rounds):
        for b, case in cases:
            case.prepare()
            t0 = clock()
            case.run()
            elapsed = clock() - t0
            results[b.name].per_call_us.append(1e6 * elapsed / case.calls)
    for b, case in cases:
        if case.extra is not None:
            results[b.name].extra = case.extra()
    return results


def stepping(plant, state0: State, torques, steps: int,
             extra: Callable[[Callable[[], object]], dict]) -> Case:  # fmt: skip
    """The case timing ``steps`` steps of ``plant`` with ``torques`` from ``state0`` (reset
    before every round).

    Args:
        plant: any plant (``reset(state)``, ``step(torques)``).
        state0: the state every round starts from.
        torques: the torques of every step (:class:`~twmm_wbc.control.command.Torques`).
        steps: steps per round (the case's calls).
        extra: the report: called after a reset with the one-step function (it returns the
            step's info), it runs the steps once more and reports.

    Returns:
        The case.
    """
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


def record_closed_loop(plant, ctrl, command: Callable[[float], object], ticks: int) -> list:
    """Run a reset plant and controller in closed loop and keep what a replay needs.

    Replaying the ticks into a fresh controller with the same options reproduces the run's
    internal states exactly (everything is deterministic), so a timed replay measures the
    controller on its normal path, observers and QP included, without the plant.

    Args:
        plant: the plant, reset to the run's start.
        ctrl: the controller, reset to the same start.
        command: the command as a function of time [s].
        ticks: control ticks to record.

    Returns:
        The (measurement, command) of every tick.
    """
    out = []
    for k in range(ticks):
        meas = plant.state
        cmd = command(k * plant.dt)
        out.append((meas, cmd))
        tau = ctrl.step(meas, cmd)
        plant.step(tau)
    return out


def replaying(ctrl, ticks: list, prepare: Callable[[], None],
              extra: Callable[[], dict]) -> Case:  # fmt: skip
    """The case timing ``ctrl.step`` over recorded ticks (:func:`record_closed_loop`).

    Args:
        ctrl: the controller replayed into.
        ticks: the (measurement, command) of every tick; one call per tick.
        prepare: resets the controller before every round.
        extra: the case's report.

    Returns:
        The case.
    """
    step = ctrl.step

    def run() -> None:
        for meas, cmd in ticks:
            step(meas, cmd)

    return Case(run=run, calls=len(ticks), prepare=prepare, extra=extra)


def versions() -> dict[str, str]:
    """Versions of Python, numpy, Pinocchio, numba (its version changes the timings) and
    twmm_wbc, for the report."""
    import numba

    import twmm_wbc

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": pin.__version__,
        "numba": numba.__version__,
        "twmm_wbc": twmm_wbc.__version__,
    }


def machine() -> dict:
    """The machine the numbers come from: platform, processor, CPU count, OpenBLAS core type."""
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
    }
