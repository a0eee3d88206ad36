"""One point of a sweep, run in-process (in a Dask worker, or here): a row of the table.

:func:`run_point` never raises for a bad run: any exception becomes an ``error`` row whose
``error`` column is ``"<ExceptionType>: <message>"``. A row has the point's ``point`` index,
``seed`` and parameters, the run's ``status`` and every metric of run.json, and the timing
columns (:data:`TIMING_COLUMNS`: wall times and the worker; they differ from run to run).
"""

from __future__ import annotations

import math
import os
import socket
import time
from typing import Any

from ..run.experiments import run_scenario
from ..run.metrics import MetricsAccumulator
from ..run.runner import log_columns
from ..scenario.parse import is_3d, parse_scenario
from .search import largest_surviving
from .spec import Point, Search, with_value

#: the rows the in-memory log of a sweep run keeps (the metrics cover every row anyway)
KEEP_ROWS = 16
#: the float metrics of run.json's "metrics" (the accumulator's keys, whatever it reports)
FLOAT_METRICS = tuple(k for k, v in MetricsAccumulator(log_columns(3)).result().items()
                      if isinstance(v, float))  # fmt: skip
#: run.json's other per-run numbers, (name, kind) with kind "int" | "float" | "bool" | "str"
RUN_COLUMNS = (("status", "str"), ("error", "str"), ("fallen", "bool"), ("t_end", "float"),
               ("rows", "int"), ("saturated_steps", "int"), ("sensor_fault_count", "int"),
               ("metrics_note", "str"))  # fmt: skip
#: the columns of a search point
SEARCH_COLUMNS = (("search_limit", "float"), ("search_first_fail", "float"),
                  ("search_resolution", "float"), ("search_runs", "int"),
                  ("search_nonmonotone", "int"), ("search_outcome", "str"),
                  ("search_limit_impulse_Ns", "float"))  # fmt: skip
#: the estimator's final values (its log's keys; NaN without them): the inertial estimator's
#: parameters on the planar robot (issue 25), for the report's estimated-against-true scatter
ESTIMATE_KEYS = ("link1_dm", "link2_dm", "link3_dm", "payload_mass", "payload_offset",
                 "body_dsx", "body_dsz")  # fmt: skip
ESTIMATE_COLUMNS = tuple(f"est.{k}" for k in ESTIMATE_KEYS)
#: a 3D run's estimator values (run.json's ``metrics.control.estimate``; NaN without them):
#: up to 7 arm links
ESTIMATE_KEYS_3D = (*(f"link{k}_dm" for k in range(1, 8)), "payload_mass", "payload_offset",
                    "body_dsx", "body_dsz")  # fmt: skip
ESTIMATE_COLUMNS_3D = tuple(f"est.{k}" for k in ESTIMATE_KEYS_3D)
#: the float metrics of a 3D run's run.json (its ``metrics``, and ``metrics.control``'s of a
#: controlled run), the columns of a sweep over a 3D base
FLOAT_METRICS_3D = ("q0_max_abs_deg", "N_r_min", "N_l_min", "N_min_share_of_weight",
                    "tau_wheel_peak", "dpsi_max_abs_deg_s", "base_travel_m", "path_length_m",
                    "pitch_err_max_deg", "v_err_rms", "w_err_rms", "cog_err_rms_mm",
                    "cog_x_err_rms_mm", "cog_x_err_rms_after3_mm",
                    "contact_event_t")  # fmt: skip
#: a 3D run's contact columns: the plant's first contact event (``slip`` | ``lift-off``;
#: None: none) and its wheel; on the exact plant the run ends there (its status says so),
#: on MuJoCo's it goes on
RUN_COLUMNS_3D = (("contact_event", "str"), ("contact_wheel", "str"))
#: wall-clock columns: not part of a point's result (they differ between identical runs)
TIMING_COLUMNS = (("run_time_s", "float"), ("mean_controller_step_us", "float"),
                  ("controller_first_ticks_ms", "float"), ("worker", "str"))  # fmt: skip


def metric_columns(base: dict) -> tuple[tuple[tuple[str, str], ...], tuple[str, ...]]:
    """The run columns ((name, kind), ...) and float metrics of the rows of a sweep over
    ``base`` (a scenario TOML dict: planar, or 3D with a ``robot`` key)."""
    if is_3d(base):
        return RUN_COLUMNS + RUN_COLUMNS_3D, FLOAT_METRICS_3D + ESTIMATE_COLUMNS_3D
    return RUN_COLUMNS, FLOAT_METRICS + ESTIMATE_COLUMNS


def _row3d(res) -> dict[str, Any]:
    """A 3D scenario's run: its run.json numbers as row columns (the contact event in its own
    columns)."""
    log, m = res.log, res.metrics
    control = m.get("control", {})
    flat = {**m, **{k: v for k, v in control.items() if not isinstance(v, (list, dict))}}
    row: dict[str, Any] = {k: flat.get(k) for k in FLOAT_METRICS_3D}
    event = log.event or {}
    row.update(status=log.status, error=None,
               fallen=bool(log.fallen), t_end=log.t_end, rows=log.rows,
               saturated_steps=log.saturated_steps,
               sensor_fault_count=control.get("sensor_fault_count", 0), metrics_note=None,
               contact_event=event.get("status"), contact_wheel=event.get("wheel"),
               contact_event_t=event.get("t"),
               mean_controller_step_us=math.nan,  # (not timed in a 3D run)
               controller_first_ticks_ms=math.nan)  # fmt: skip
    final = control.get("estimate", {})
    row.update({c: float(final.get(k, math.nan)) for k, c in zip(ESTIMATE_KEYS_3D,
                                                                 ESTIMATE_COLUMNS_3D,
                                                                 strict=True)})  # fmt: skip
    return row


def _run(data: dict, name: str) -> dict[str, Any]:
    """Run one scenario TOML dict: its run.json numbers as row columns."""
    sc = parse_scenario(data, name)
    res = run_scenario(sc, keep_rows=KEEP_ROWS)
    if sc.kind == "3d":
        return _row3d(res)
    log = res.log
    row: dict[str, Any] = {k: res.metrics.get(k, math.nan) for k in FLOAT_METRICS}
    row.update(status=log.status, error=None, fallen=bool(log.fallen), t_end=log.t_end,
               rows=log.rows, saturated_steps=log.saturated_steps,
               sensor_fault_count=log.fault_count, metrics_note=res.metrics.get("metrics_note"),
               mean_controller_step_us=1e6 * log.mean_step_time,
               controller_first_ticks_ms=1e3 * log.first_ticks_time)  # fmt: skip
    est = getattr(res.controller, "estimator", None)
    final = est.log() if est is not None else {}
    row.update({c: float(final.get(k, math.nan)) for k, c in zip(ESTIMATE_KEYS, ESTIMATE_COLUMNS,
                                                                 strict=True)})  # fmt: skip
    return row


def _search(point: Point, search: Search, name: str) -> dict[str, Any]:
    def evaluate(value: float) -> tuple[bool, dict]:
        row = _run(with_value(point.scenario, search.tokens, value), name)
        return row["status"] in search.survive, row

    found = largest_surviving(evaluate, search.low, search.high, search.grid, search.tolerance)
    row = dict(found.result)
    impulse = math.nan
    if search.impulse_duration_path is not None and found.limit is not None:
        duration = parse_scenario(point.scenario).disturbances
        k = int(search.path.split("[", 1)[1].split("]", 1)[0])
        impulse = abs(found.limit) * duration[k].duration
    row.update(search_limit=found.limit if found.limit is not None else math.nan,
               search_first_fail=math.nan if found.first_fail is None else found.first_fail,
               search_resolution=found.resolution, search_runs=found.runs,
               search_nonmonotone=found.nonmonotone, search_outcome=found.outcome,
               search_limit_impulse_Ns=impulse)  # fmt: skip
    return row


def replay_scenario(point: Point, row: dict | None = None) -> dict:
    """The scenario TOML dict whose run gave ``row``'s metrics: the point's, with a search's
    key at the limit found (at ``low`` when even that failed)."""
    if point.search is None or row is None:
        return point.scenario
    limit = row.get("search_limit")
    value = point.search.low if limit is None or math.isnan(limit) else limit
    return with_value(point.scenario, point.search.tokens, value)


def run_point(point: Point, name: str = "sweep") -> dict[str, Any]:
    """Run one point; its row (an ``error`` row if anything raised).

    Args:
        point: from :func:`~twmm_wbc.sim.sweep.spec.expand`; name: the scenario's name when
            the point's TOML has none.
    """
    t0 = time.perf_counter()
    row: dict[str, Any] = {"point": point.index, "seed": point.seed, **point.params}
    try:
        if point.search is None:
            row.update(_run(point.scenario, name))
        else:
            row.update(_search(point, point.search, name))
    except Exception as exc:  # a run that raises is a row, never a crashed sweep
        row.update(status="error", error=error_text(exc))
    row["run_time_s"] = time.perf_counter() - t0
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row


def error_text(exc: BaseException) -> str:
    """``"<ExceptionType>: <message>"`` on one line."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def warm_up() -> float:
    """Run a 0.2 s scenario so that numba's kernels are compiled in this process; the wall
    time it took [s]."""
    t0 = time.perf_counter()
    q0 = {"kind": "constant", "value": 0.0, "unit": "deg"}
    _run({"duration": 0.2, "commands": {"q0": q0}}, "warm-up")
    return time.perf_counter() - t0
