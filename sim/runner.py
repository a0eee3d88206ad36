"""Closed-loop runs: controller + plant at the control rate, with a log of every tick.

Memory stays flat however long the run: the rows are written into a preallocated block of
:data:`BLOCK_ROWS` rows and each full block is handed to the ``sinks`` (a trajectory file
being written, a metrics accumulator, ...) and then dropped. What the :class:`RunLog` keeps
in memory is bounded by ``keep_rows`` (default :data:`KEEP_ROWS`): every row for a run of up
to that many ticks, a decimated copy (every ``stride``-th row, plus the last) for a longer one.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from twmm_wbc.controller import Command, Controller
from twmm_wbc.state import State, planar_names

from .plant import Plant
from .sensors import PitchSensor

#: rows gathered before they go to the sinks and the in-memory copy
BLOCK_ROWS = 4096
#: the most rows the in-memory copy of a run keeps (50 s at 1 kHz, about 9 MB for the paper's
#: robot); a longer run keeps every stride-th row, the stride doubling as it goes
KEEP_ROWS = 50_000
#: controller steps timed apart from the mean step time: the first calls compile numba's
#: kernels on a cold cache (seconds), and warm the caches
FIRST_TICKS = 100
#: the final statuses of a run
STATUSES = ("balanced", "fallen", "sensor-fault")

#: a sink takes one block of rows (rows x columns, in the order of :func:`log_columns`)
Sink = Callable[[np.ndarray], None]


def log_columns(n_arm: int, extra: Sequence[str] = ()) -> list[str]:
    """The names of the logged columns, in their order (docs/conventions.md, section 6).

    Args:
        n_arm: the number of arm joints.
        extra: columns after the standard ones (:func:`estimator_columns`).
    """
    tau = [f"tau{i}" for i in range(1, n_arm + 1)]
    return ["t", *planar_names(n_arm), "tau_w", *tau, "q0_cmd", "x_cog", "z_cog", "x_cog_cmd",
            "z_cog_cmd", "v_cmd", *extra]  # fmt: skip


def estimator_columns(controller) -> tuple[str, ...]:
    """The columns a controller's estimator adds to the log: the keys of its ``log()``
    (e.g. payload_mass, payload_converged), then ``payload_true``, the payload the plant
    carries [kg], to compare with; none without an estimator."""
    est = getattr(controller, "estimator", None)
    return () if est is None else (*est.log(), "payload_true")


@dataclass
class RunLog:
    """Trajectory of a run (SI units, angles in rad) and how it ended.

    Attributes:
        columns: name -> array, the in-memory copy (see the module docstring): every tick when
            ``stride`` is 1, else every ``stride``-th tick and the last one. Always: t, the
            state names (x, theta_w, q0, q1.., dx, dq0, dq1..), tau_w, tau1.., q0_cmd, x_cog,
            z_cog, x_cog_cmd, z_cog_cmd, v_cmd.
        fallen: whether the run ended with the robot fallen; t_end: last time [s].
        status: how the run ended: ``"balanced"`` (it ran its duration), ``"fallen"`` or
            ``"sensor-fault"`` (the controller latched it and the run stopped there).
        saturated_steps: ticks in which a torque limit clipped.
        controller_time, controller_calls: wall time spent in ``controller.step`` [s] and the
            number of calls, all of them.
        first_ticks, first_ticks_time: how many of the first calls are timed apart (numba
            compiles its kernels in them on a cold cache) and their wall time [s].
        rows: the number of ticks logged (written to the sinks), whatever ``columns`` keeps.
        stride: the decimation of ``columns`` (1: every row).
        faults: the measurement guard's dropouts (t [s], fields, kind, duration [s]), at most
            the guard's limit; fault_count: all of them.
    """

    columns: dict[str, np.ndarray] = field(default_factory=dict)
    fallen: bool = False
    t_end: float = 0.0
    saturated_steps: int = 0
    controller_time: float = 0.0
    controller_calls: int = 0
    status: str = "balanced"
    first_ticks: int = 0
    first_ticks_time: float = 0.0
    rows: int = 0
    stride: int = 1
    faults: list[dict] = field(default_factory=list)
    fault_count: int = 0

    @property
    def mean_step_time(self) -> float:
        """Mean wall time of one controller step [s] in steady state: without the first
        :attr:`first_ticks` calls (all calls if there are no more)."""
        n = self.controller_calls - self.first_ticks
        if n <= 0:
            return self.controller_time / max(1, self.controller_calls)
        return (self.controller_time - self.first_ticks_time) / n

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]


class _Kept:
    """The bounded in-memory copy of the rows: every row up to ``capacity``, then every
    ``stride``-th (the stride doubles, in place, each time the buffer fills)."""

    def __init__(self, capacity: int, n_cols: int):
        self.buf = np.empty((max(2, capacity), n_cols))
        self.n = 0  # rows in buf
        self.stride = 1
        self.seen = 0  # rows offered so far
        self.last: np.ndarray | None = None

    def add(self, block: np.ndarray) -> None:
        """Offer the next rows (rows x columns); those on the stride are kept."""
        start = self.seen  # global index of block[0]
        self.seen += len(block)
        self.last = block[-1].copy()
        i = (-start) % self.stride  # the first row of the block on the stride
        while i < len(block):
            if self.n == len(self.buf):  # full: keep every other row, the stride doubles
                half = (self.n + 1) // 2
                self.buf[:half] = self.buf[: self.n : 2]
                self.n = half
                self.stride *= 2
                i += (-(start + i)) % self.stride
                continue
            take = block[i :: self.stride][: len(self.buf) - self.n]
            self.buf[self.n : self.n + len(take)] = take
            self.n += len(take)
            i += len(take) * self.stride

    def columns(self, names: list[str]) -> dict[str, np.ndarray]:
        data = self.buf[: self.n]
        if self.last is not None and self.stride > 1 and (self.seen - 1) % self.stride:
            data = np.vstack([data, self.last])  # the last tick, off the stride
        data = np.ascontiguousarray(data.T)
        return {name: data[j] for j, name in enumerate(names)}


class RowStream:
    """A run's rows on their way: written into a preallocated block of :data:`BLOCK_ROWS`
    rows, each full block passed to every sink and to the bounded in-memory copy (``kept``).

    Args:
        n_cols: columns per row; capacity: rows the in-memory copy keeps before it decimates;
        sinks: callables taking a block (rows x columns).
    """

    def __init__(self, n_cols: int, capacity: int, sinks: Sequence[Sink]):
        self.kept = _Kept(capacity, n_cols)
        self.sinks = tuple(sinks)
        self.n_cols = n_cols
        self.block = np.empty((BLOCK_ROWS, n_cols))
        self.n = 0  # rows in block

    def add(self, row: Sequence[float]) -> None:
        """Add one row (a tick); a full block goes on."""
        self.block[self.n] = row
        self.n += 1
        if self.n == BLOCK_ROWS:
            self.flush()

    def flush(self) -> None:
        """Pass on the rows gathered so far (none: nothing). A sink may keep the block: the
        next rows go into a new one."""
        if not self.n:
            return
        block = self.block[: self.n]
        self.block = np.empty((BLOCK_ROWS, self.n_cols))
        self.n = 0
        for sink in self.sinks:
            sink(block)
        self.kept.add(block)


def fault_records(guard) -> list[dict]:
    """The measurement guard's dropouts as a run's log and run.json have them, for every
    robot: t [s], fields, kind, duration [s] (none without a guard)."""
    if guard is None:
        return []
    return [{"t": f.t, "fields": f.fields, "kind": f.kind, "duration": f.duration}
            for f in guard.faults]  # fmt: skip


def run_closed_loop(
    plant: Plant,
    controller: Controller,
    initial: State,
    duration: float,
    command: Callable[[float], Command],
    sensor: PitchSensor | None = None,
    progress: Callable[[float], None] | None = None,
    on_tick: Callable[[dict], None] | None = None,
    sinks: Sequence[Sink] = (),
    keep_rows: int | None = KEEP_ROWS,
    hold_cog: Sequence[str] = (),
) -> RunLog:
    """Run ``duration`` [s]; ``command(t)`` gives the command of each tick.

    The run stops early, without raising, when the controller reports a fall or latches
    ``"sensor-fault"`` (:attr:`RunLog.status` says which). x_cog, z_cog are the plant's true
    arm CoG; the commands come from the controller's log (NaN when the arm holds a joint
    posture).

    Args:
        plant, controller, initial, duration, command, sensor: the run.
        progress: called with the fraction of ``duration`` done [0..1] every 100 ticks and
            once at the end (1.0 for a run that ran its duration).
        on_tick: called every tick with that tick's logged values (e.g. a live viewer).
        sinks: each is called with every block of rows (an array rows x columns in the order
            of :func:`log_columns`, at most :data:`BLOCK_ROWS` rows) as the run goes, e.g. a
            trajectory file's writer or a metrics accumulator; they see every row.
        keep_rows: the most rows the returned log keeps in memory (None: all of them).
        hold_cog: "x_cog" and/or "z_cog": that command column logs the plant's true CoG at
            t = 0 (a "hold" command), instead of the controller's estimate.
    """
    plant.reset(initial)
    sensor = sensor or PitchSensor(dt=controller.dt)
    sensor.reset()
    meas = sensor.measure(0.0, initial)
    controller.reset(meas)
    guard = getattr(controller, "guard", None)
    if guard is not None:  # a held sample is not a frozen sensor
        guard.expect_hold(sensor.hold_ticks)
    dt = controller.dt
    n_steps = round(duration / dt)
    fall_limit = controller.config.fall_limit
    robot = plant.robot
    extra = estimator_columns(controller)
    names = log_columns(robot.n_arm, extra)
    capacity = n_steps + 1 if keep_rows is None else min(keep_rows, n_steps + 1)
    stream = RowStream(len(names), capacity, sinks)
    kept = stream.kept
    fallen = False
    saturated = 0
    ctrl_time = 0.0
    first_time = 0.0
    t = 0.0
    nan = math.nan
    x_hold = z_hold = None
    # the loop's bookkeeping, bound once: the controller's log entries the row takes (read
    # into one list, no dict), the plant's reduced configuration for its true arm CoG
    log_names = ("q0_cmd", "x_cog_cmd", "z_cog_cmd", *extra[:-1])
    logged = [nan] * len(log_names)
    read_log, step, measure = controller.log_values, controller.step, sensor.measure
    clock, cog_position = time.perf_counter, robot.arm_cog_position
    qr = initial.reduced(robot.R)[0]
    k = 0
    for k in range(n_steps + 1):
        t = k * dt
        state = plant.state
        meas = measure(t, state) if k else meas
        cmd = command(t)
        t0 = clock()
        tau = step(meas, cmd)
        ctrl_time += clock() - t0
        if k == FIRST_TICKS - 1:
            first_time = ctrl_time
        read_log(log_names, logged)
        fallen = fallen or controller.fallen or abs(state.q0) > fall_limit
        # the plant's (payload included), not the controller's belief
        q, dq = state.q, state.dq
        qr[0], qr[1], qr[2:] = state.theta_w, state.q0, q
        x_cog, z_cog = cog_position(qr)
        if k == 0:
            x_hold = x_cog if "x_cog" in hold_cog else None
            z_hold = z_cog if "z_cog" in hold_cog else None
        q0_cmd, x_cmd, z_cmd, *est = logged
        row = [t, state.x, state.theta_w, state.q0, *q.tolist(), state.dx, state.dq0,
               *dq.tolist(), tau.tau_w, *tau.tau_arm.tolist(), q0_cmd, x_cog, z_cog,
               x_cmd if x_hold is None else x_hold, z_cmd if z_hold is None else z_hold,
               nan if cmd.v is None else cmd.v, *est]  # fmt: skip
        if extra:
            row.append(robot.payload_mass)
        stream.add(row)
        if on_tick is not None:
            on_tick(dict(zip(names, row, strict=True)))
        if controller.fallen or k == n_steps or controller.status == "sensor-fault":
            break
        info = plant.step(tau)
        saturated += int(info.saturated)
        if progress is not None and k % 100 == 0:
            progress(t / duration)
    stream.flush()
    if progress is not None:
        progress(t / duration)
    status = "fallen" if fallen else (
        "sensor-fault" if controller.status == "sensor-fault" else "balanced")  # fmt: skip
    faults = fault_records(guard)
    calls = k + 1
    return RunLog(
        columns=kept.columns(names),
        fallen=fallen,
        t_end=t,
        saturated_steps=saturated,
        controller_time=ctrl_time,
        controller_calls=calls,
        status=status,
        first_ticks=min(FIRST_TICKS, calls),
        first_ticks_time=first_time if calls >= FIRST_TICKS else ctrl_time,
        rows=kept.seen,
        stride=kept.stride,
        faults=faults,
        fault_count=0 if guard is None else guard.fault_count,
    )
