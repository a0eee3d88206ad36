"""The one record of a run (run.json's keys) and its numbers as one row (a sweep's), for every
robot and plant.

:func:`run_record` gives every run the same keys (:data:`RECORD_KEYS`); a figure a run has no
way to have is None (the sagittal plant's contact event and friction, an open-loop schedule's
controller timing). What differs between plants is declared by the plant's entry of
:data:`~.setup.PLANTS` (``controller_name``), not branched on here. :func:`run_numbers` is the
same run's numbers flattened for a row (the metrics with a controlled run's ``control``
figures, the contact event in its own columns, the estimator's final values).
"""

from __future__ import annotations

import math
from typing import Any

from ..scenario.parse import Scenario
from .experiments import RunResult
from .logio import column_units
from .setup import PLANTS

__all__ = ["FALL_LIMIT_DECIMALS", "OPEN_LOOP", "RECORD_KEYS", "run_numbers", "run_record"]

#: The decimals of run.json's ``fall_limit_deg``: the scenario's degrees, back from the
#: radians the run used (30 deg is 30.0, not 29.999999999999996).
FALL_LIMIT_DECIMALS = 9
#: run.json's ``policy`` of a run without a controller (a 3D open-loop torque schedule)
OPEN_LOOP = "open-loop torque schedule"
#: run.json's keys, in its order, for every run (the package versions and the invocation are
#: added when it is written)
RECORD_KEYS = ("scenario", "kind", "robot", "policy", "controller", "status", "t_end", "fallen",
               "wheel", "contact_event", "metrics", "mu", "engine", "fall_limit_deg", "rows",
               "figure_stride", "saturated_steps", "mean_controller_step_us",
               "controller_first_ticks", "controller_first_ticks_ms", "sensor_fault_count",
               "sensor_faults", "columns", "units")  # fmt: skip


def run_record(sc: Scenario, res: RunResult) -> dict:
    """What run.json says about a run of any scenario: the keys of :data:`RECORD_KEYS`.

    scenario (its TOML and name), kind (``sc.kind``: "planar" | "3d"), robot, policy (the
    plant entry's ``controller_name``, or :data:`OPEN_LOOP`), controller
    (:attr:`~.experiments.RunResult.controller_record`: the configuration that ran, every
    gain with it; None: an open-loop schedule), status ("balanced" | "fallen" |
    "sensor-fault" | "slip" | "lift-off"), t_end [s], fallen, wheel and contact_event (the
    plant's first contact event: status, t [s], wheel; None: none, or a plant that reports
    no contact), metrics (a controlled 3D run's tracking figures in metrics.control), mu
    (the ground's friction coefficient; None: no friction limit), engine
    (:data:`~twmm_wbc.sim.plant.engines.PLANTS`), fall_limit_deg [deg], rows (of
    trajectory.csv), figure_stride (1: the figure and the HTML show every tick),
    saturated_steps, the controller's timing (mean_controller_step_us, steady state;
    controller_first_ticks and controller_first_ticks_ms: their count and wall time, where
    numba compiles the kernels on a cold cache; None without a controller), the measurement
    guard's dropouts (sensor_fault_count, sensor_faults: t [s], fields, kind, duration [s];
    None without a controller), columns (trajectory.csv's) and units (column -> unit).
    """
    log = res.log
    timed = log.controller_calls > 0
    controlled = res.controller is not None
    policy = PLANTS[sc.kind].controller_name if sc.controlled else OPEN_LOOP
    out = {
        "scenario": sc.source | {"name": sc.name},
        "kind": sc.kind,
        "robot": sc.robot,
        "policy": policy,
        "controller": res.controller_record,
        "status": log.status,
        "t_end": log.t_end,
        "fallen": log.fallen,
        "wheel": log.wheel,
        "contact_event": log.event,
        "metrics": res.metrics,
        "mu": res.mu,
        "engine": sc.engine,
        "fall_limit_deg": round(math.degrees(log.fall_limit), FALL_LIMIT_DECIMALS),
        "rows": log.rows,
        "figure_stride": log.stride,
        "saturated_steps": log.saturated_steps,
        "mean_controller_step_us": 1e6 * log.mean_step_time if timed else None,
        "controller_first_ticks": log.first_ticks if timed else None,
        "controller_first_ticks_ms": 1e3 * log.first_ticks_time if timed else None,
        "sensor_fault_count": log.fault_count if controlled else None,
        "sensor_faults": log.faults if controlled else None,
        "columns": res.columns,
        "units": column_units(res.columns),
    }
    return out


def run_numbers(res: RunResult) -> dict[str, Any]:
    """A run's numbers as one row's columns, for every plant: the metrics and a controlled
    run's ``metrics.control`` figures (numbers only), how it ended (status, fallen, t_end,
    rows, saturated_steps, metrics_note), the contact event (``contact_event``,
    ``contact_wheel``, ``contact_event_t`` [s]; None: none), the measurement guard's
    ``sensor_fault_count`` (0 without a controller), the controller's timing
    (``mean_controller_step_us``, ``controller_first_ticks_ms``; NaN: not timed) and the
    estimator's final values, ``est.<its log key>`` (none without an estimator)."""
    log, m = res.log, res.metrics
    control = m.get("control", {})
    numbers: dict[str, Any] = {**m, **{k: v for k, v in control.items()
                                       if not isinstance(v, (list, dict))}}  # fmt: skip
    event = log.event or {}
    timed = log.controller_calls > 0
    numbers.update(status=log.status, error=None, fallen=bool(log.fallen), t_end=log.t_end,
                   rows=log.rows, saturated_steps=log.saturated_steps,
                   sensor_fault_count=log.fault_count, metrics_note=m.get("metrics_note"),
                   contact_event=event.get("status"), contact_wheel=event.get("wheel"),
                   contact_event_t=event.get("t"),
                   mean_controller_step_us=1e6 * log.mean_step_time if timed else math.nan,
                   controller_first_ticks_ms=1e3 * log.first_ticks_time if timed else (
                       math.nan))  # fmt: skip
    est = getattr(res.controller, "estimator", None)
    final = est.log() if est is not None else {}
    numbers.update({f"est.{k}": float(v) for k, v in final.items()})
    return numbers
