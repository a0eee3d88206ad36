# Long file: the one runner for every plant, with its log (RunLog), row stream and run record.
"""Closed-loop runs: controller + plant at the control rate, with a log of every tick.

Memory stays flat however long the run: the rows are gathered into blocks of
:data:`BLOCK_ROWS` rows and each full block is handed to the ``sinks`` (a trajectory file
being written, a metrics accumulator, ...) and then dropped. What the :class:`RunLog` keeps
in memory is bounded by ``keep_rows`` (default :data:`KEEP_ROWS`): every row for a run of up
to that many ticks, a decimated copy (every ``stride``-th row, plus the last) for a longer one.
"""

from __future__ import annotations

import array
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.deprecated import warn_renamed
from twmm_wbc.robot.state import State

from ..plant.contact import LIFT_OFF, OK, SLIP
from ..plant.protocol import PlantBackend
from ..plant.sagittal import Plant
from .driver import FIRST_TICKS, ControllerDriver, Driver, estimator_columns
from .log_schema import log_columns
from .sensors import PitchSensor

__all__ = ["BLOCK_ROWS", "FIRST_TICKS", "KEEP_ROWS", "STATUSES", "RowStream", "RunLog",
           "RunRecord", "Sink", "contact_event", "estimator_columns", "fault_records",
           "log_columns", "run", "run_closed_loop"]  # fmt: skip

#: rows gathered before they go to the sinks and the in-memory copy
BLOCK_ROWS = 4096
#: the most rows the in-memory copy of a run keeps (50 s at 1 kHz, about 9 MB for the paper's
#: robot); a longer run keeps every stride-th row, the stride doubling as it goes
KEEP_ROWS = 50_000
#: how a run ended, one word each, for every robot: it ran its duration (``balanced``), the
#: robot fell (|q0| past the fall limit, or the controller saw it), the controller latched a
#: sensor fault and stopped, a wheel slipped or lifted off (the plant's contact status)
STATUSES = ("balanced", "fallen", "sensor-fault", SLIP, LIFT_OFF)
#: the loop's ends (:attr:`RunRecord.end`) that are a run's ``balanced``
_RAN = {"duration": "balanced", "driver": "balanced"}

#: a sink takes one block of rows (rows x columns, in the order of :func:`log_columns`)
Sink = Callable[[np.ndarray], None]


@dataclass
class RunLog:
    """Trajectory of a run (SI units, angles in rad) and how it ended, for every robot and
    driver (the 3D runs' ``RunLog3D`` before).

    Attributes:
        columns: name -> array, the in-memory copy (see the module docstring): every tick when
            ``stride`` is 1, else every ``stride``-th tick and the last one. Always: t, the
            state names (x, theta_w, q0, q1.., dx, dq0, dq1..), tau_w, tau1.., q0_cmd, x_cog,
            z_cog, x_cog_cmd, z_cog_cmd, v_cmd (a planar log); the columns of
            :func:`~.log_schema.log_columns3d` (a 3D log).
        fallen: whether the robot fell (``status == "fallen"``); t_end: last time [s].
        status: how the run ended, one of :data:`STATUSES`: ``"balanced"`` (it ran its
            duration, or its driver ended it standing), ``"fallen"``, ``"sensor-fault"`` (the
            controller latched it and the run stopped there), ``"slip"`` or ``"lift-off"``
            (the first row whose contact was not ok, on a plant that does not simulate it).
        wheel: the wheel that slipped or lifted off (else None).
        event: the plant's first contact event (status, t [s], wheel) or None (none, or a
            plant that reports no contact).
        fall_limit: the |q0| [rad] the run counted as a fall.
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
    wheel: str | None = None
    event: dict | None = None
    fall_limit: float = math.radians(30.0)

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

    @classmethod
    def of_record(cls, rec: RunRecord, plant: PlantBackend, fall_limit: float) -> RunLog:
        """The log of a run of :func:`run` from the loop's record alone (a
        :class:`~.driver.PolicyDriver`'s): its rows, how it ended and the plant's first
        contact event."""
        status = _RAN.get(rec.end, rec.end)
        return cls(columns=rec.columns, fallen=status == "fallen", status=status,
                   t_end=rec.t_end, wheel=rec.wheel, event=contact_event(plant),
                   rows=rec.rows, stride=rec.stride, saturated_steps=rec.saturated_steps,
                   fall_limit=fall_limit)  # fmt: skip

    @classmethod
    def of_controller(cls, rec: RunRecord, driver: ControllerDriver) -> RunLog:
        """The log of a run of :func:`run` with a :class:`~.driver.ControllerDriver`: its
        rows, how it ended (the driver's fall, the controller's latched sensor fault) and
        the controller's step times."""
        ctrl = driver.controller
        fallen = driver.fallen
        status = (
            "fallen"
            if fallen
            else ("sensor-fault" if ctrl.status == "sensor-fault" else _RAN.get(rec.end, rec.end))
        )
        guard = getattr(ctrl, "guard", None)
        calls = driver.calls
        return cls(
            columns=rec.columns,
            fallen=fallen,
            wheel=rec.wheel,
            fall_limit=ctrl.config.fall_limit,
            t_end=rec.t_end,
            saturated_steps=rec.saturated_steps,
            controller_time=driver.controller_time,
            controller_calls=calls,
            status=status,
            first_ticks=min(FIRST_TICKS, calls),
            first_ticks_time=(
                driver.first_ticks_time if calls >= FIRST_TICKS else driver.controller_time
            ),
            rows=rec.rows,
            stride=rec.stride,
            faults=fault_records(guard),
            fault_count=0 if guard is None else guard.fault_count,
        )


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
    """A run's rows on their way: each tick's row (a sequence of floats, the layout's) is
    appended to the current block, a flat ``array.array`` of floats (one C loop over the
    row's floats, cheaper a tick than copying the row into a NumPy row, or than keeping the
    run's rows as Python lists until a block fills), so the row itself is dropped at once;
    every :data:`BLOCK_ROWS` rows the block, as a rows x columns array over the same memory,
    is completed (``complete``: the columns a layout writes a block at a time) and passed to
    every sink and to the bounded in-memory copy (``kept``).

    Args:
        n_cols: columns per row; capacity: rows the in-memory copy keeps before it decimates;
        sinks: callables taking a block (rows x columns).
        block_rows: rows of the first block (at most :data:`BLOCK_ROWS`; a run of fewer
            ticks needs no larger one); later blocks have :data:`BLOCK_ROWS`.
        complete: called with each block before it goes on, to fill in place the columns
            its rows left (the layout's ``complete``; None: the rows are whole).
    """

    def __init__(self, n_cols: int, capacity: int, sinks: Sequence[Sink],
                 block_rows: int = BLOCK_ROWS,
                 complete: Callable[[np.ndarray], None] | None = None):  # fmt: skip
        self.kept = _Kept(capacity, n_cols)
        self.sinks = tuple(sinks)
        self.n_cols = n_cols
        self.complete = complete
        self._size = max(1, min(block_rows, BLOCK_ROWS)) * n_cols  # the block's floats
        self._new_block()

    def _new_block(self) -> None:
        self._block = array.array("d")
        self._append = self._block.fromlist

    def add(self, row: list[float]) -> None:
        """Add one row (a tick: a list of ``n_cols`` floats, copied into the block); a full
        block goes on."""
        if len(row) != self.n_cols:  # (a row of another length would shift every later one)
            raise ValueError(f"expected rows of {self.n_cols} values, got {len(row)}")
        self._append(row)
        if len(self._block) == self._size:
            self.flush()

    def flush(self) -> None:
        """Pass on the rows gathered so far as one block (rows x columns; none: nothing),
        completed. A sink may keep the block: the next rows go into a new one."""
        if not len(self._block):
            return
        block = np.frombuffer(self._block).reshape(-1, self.n_cols)
        self._new_block()
        self._size = BLOCK_ROWS * self.n_cols
        if self.complete is not None:
            self.complete(block)
        for sink in self.sinks:
            sink(block)
        self.kept.add(block)


def contact_event(plant: PlantBackend) -> dict | None:
    """The plant's first contact event as a log and run.json have it (status, t [s], wheel),
    None without one (or on a plant that reports no contact)."""
    ev = getattr(plant, "contact_event", None)
    return None if ev is None else {"status": ev.status, "t": ev.t, "wheel": ev.wheel}


def fault_records(guard) -> list[dict]:
    """The measurement guard's dropouts as a run's log and run.json have them, for every
    robot: t [s], fields, kind, duration [s] (none without a guard)."""
    if guard is None:
        return []
    return [{"t": f.t, "fields": f.fields, "kind": f.kind, "duration": f.duration}
            for f in guard.faults]  # fmt: skip


@dataclass
class RunRecord:
    """What the one loop (:func:`run`) reports of a run, whatever its plant and driver.

    Attributes:
        columns: name -> array, the in-memory copy (see the module docstring).
        names: the columns' names in their order. rows: ticks logged. stride: the decimation.
        t_end: the last logged time [s]. saturated_steps: ticks in which a torque limit
            clipped.
        end: why the run ended: ``"duration"``, ``"driver"`` (the driver stopped it),
            ``"fallen"`` (|q0| beyond the run's fall limit), or the contact status that
            ended it (``"slip"``, ``"lift-off"``).
        wheel: the wheel of that contact status (else None).
    """

    columns: dict[str, np.ndarray]
    names: list[str]
    rows: int
    stride: int
    t_end: float
    saturated_steps: int
    end: str
    wheel: str | None = None


def run(
    plant: PlantBackend,
    driver: Driver,
    initial: State,
    duration: float,
    progress: Callable[[float], None] | None = None,
    on_tick: Callable[[dict], None] | None = None,
    sinks: Sequence[Sink] = (),
    keep_rows: int | None = KEEP_ROWS,
    rows=None,
):
    """The one run loop: ``driver`` gives each tick's torques, ``plant`` steps with them and
    the driver's rows (a layout of :mod:`.log_schema`) write each tick into the log.

    Per tick: the plant's state, the driver's torques, then, for a layout of applied torques
    (``rows.applied``), the step (on the last row: the clipping and the ground forces without
    a step) before the row, else the row before the step. The run stops, without raising, at
    the end of ``duration``, when the driver stops it (``driver.stop``), at the first row
    whose |q0| exceeds ``driver.fall_limit``, or at the first row whose contact is not ``ok``
    (a layout with applied torques on a plant that reports contact and does not simulate it
    itself; a plant that reports none, ``reports_contact`` False, has NaN contact columns).

    Args:
        plant: the plant (a :class:`~twmm_wbc.sim.plant.protocol.PlantBackend`; reset to
            ``initial``).
        driver: the torques (a :class:`~.driver.Driver`: :class:`~.driver.ControllerDriver`,
            :class:`~.driver.PolicyDriver`; reset with ``initial``).
        initial: the initial state. duration: [s], at the driver's tick (None: the plant's).
        progress: called with the fraction done every 100 ticks and at the end.
        on_tick: called every tick with the row as a dict (a live viewer).
        sinks: each gets every block of rows (rows x columns in the order of the layout's
            ``names``, at most :data:`BLOCK_ROWS` rows) as the run goes: a trajectory file's
            writer, a metrics accumulator; they see every row.
        keep_rows: the most rows the log keeps in memory (None: all of them).
        rows: the row layout (None: the driver's, ``driver.rows(plant.robot)``): one with a
            ``complete(block)`` is started ``per_tick`` (its rows whole when made) with
            ``on_tick`` or on a plant whose model changes during the run (payload events),
            else its ``complete`` makes each block whole.

    Returns:
        The driver's log of the run (``driver.log(record, plant)``, a :class:`RunLog` for
        every driver: :meth:`RunLog.of_controller`, :meth:`RunLog.of_record`).
    """
    rows = driver.rows(plant.robot) if rows is None else rows
    dt, fall_limit = driver.dt, driver.fall_limit
    plant.reset(initial)
    driver.reset(initial)
    # a row's columns a layout writes a block at a time need the plant's model as it is
    # all the block long, and a live viewer each whole row: else every row whole at once
    complete = getattr(rows, "complete", None)  # (a layout without it: rows whole when made)
    if complete is None:
        rows.start(initial)
    else:
        rows.start(initial, per_tick=on_tick is not None or bool(getattr(plant, "payloads", ())))
    names = rows.names
    dt = plant.dt if dt is None else dt
    n_steps = round(duration / dt)
    capacity = n_steps + 1 if keep_rows is None else min(keep_rows, n_steps + 1)
    stream = RowStream(len(names), capacity, sinks, n_steps + 1, complete)
    applied = rows.applied
    reports = getattr(plant, "reports_contact", True)  # (the sagittal plant's: none)
    ends_on_contact = applied and reports and not getattr(plant, "simulates_contact", False)
    limit = math.inf if fall_limit is None else fall_limit
    make_row, drive, add, plant_step = rows.row, driver.step, stream.add, plant.step
    end, wheel, t, saturated = "duration", None, 0.0, 0
    info = contact = None
    for k in range(n_steps + 1):
        t = k * dt
        state = plant.state
        tau = drive(t, state)
        fell = abs(state.q0) > limit
        last = fell or driver.stop or k == n_steps  # (the driver's stop: after its step)
        if applied:
            if last:  # the forces of this state, no step
                info = plant.saturate(tau)
                contact = plant.contact_forces(tau) if reports else None
            else:
                info = plant_step(tau)
                contact = info.contact
                if info.saturated:
                    saturated += 1
        row = make_row(t, state, tau, info, contact, driver.values)
        add(row)
        if on_tick is not None:
            on_tick(dict(zip(names, map(float, row), strict=True)))
        if ends_on_contact and contact.status != OK:
            end, wheel = contact.status, contact.wheel
            break
        if last:
            end = "fallen" if fell else ("driver" if driver.stop else end)
            break
        if not applied and plant_step(tau).saturated:
            saturated += 1
        if progress is not None and k % 100 == 0:
            progress(t / duration)
    stream.flush()
    if progress is not None:
        progress(t / duration)
    kept = stream.kept
    record = RunRecord(columns=kept.columns(names), names=names, rows=kept.seen,
                       stride=kept.stride, t_end=t, saturated_steps=saturated, end=end,
                       wheel=wheel)  # fmt: skip
    return driver.log(record, plant)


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
    """Deprecated (removed after 0.3): ``run(plant, ControllerDriver(controller, command,
    sensor, hold_cog), initial, duration, ...)``, which this calls.

    ``command(t)`` gives the command of each tick; ``hold_cog`` ("x_cog" and/or "z_cog"):
    that command column logs the plant's true CoG at t = 0 (a "hold" command). The other
    arguments are :func:`run`'s and :class:`~.driver.ControllerDriver`'s.
    """
    warn_renamed(
        "sim.runner.run_closed_loop", "sim.run.runner.run with a sim.run.driver.ControllerDriver"
    )
    driver = ControllerDriver(controller, command, sensor, hold_cog)
    return run(plant, driver, initial, duration, progress, on_tick, sinks, keep_rows)
