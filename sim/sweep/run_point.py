"""One point of a sweep, run in-process (in a Dask worker, or here): a row of the table.

:func:`run_point` never raises for a bad run: any exception becomes an ``error`` row whose
``error`` column is ``"<ExceptionType>: <message>"``. A row has the point's ``point`` index,
``seed`` and parameters, the run's ``status`` and every metric of run.json, and the timing
columns (:data:`TIMING_COLUMNS`: wall times and the worker; they differ from run to run). One
row for every robot (:func:`_run`): the columns every plant's rows have, the plant's own from
its entry of :data:`~twmm_wbc.sim.run.setup.PLANTS`, the estimator's by its log's names.
"""

from __future__ import annotations

import math
import os
import socket
import time
from typing import Any

from ..run.experiments import run_scenario
from ..run.record import run_numbers
from ..run.setup import PLANTS
from ..scenario.parse import kind_of, parse_scenario
from .search import largest_surviving
from .spec import Point, Search, with_value

#: the rows the in-memory log of a sweep run keeps (the metrics cover every row anyway)
KEEP_ROWS = 16
#: run.json's per-run numbers every plant's rows have, (name, kind) with kind "int" | "float" |
#: "bool" | "str"; a plant's own beside them come from its entry of
#: :data:`~twmm_wbc.sim.run.setup.PLANTS` (``sweep_columns``: a 3D plant's contact event)
RUN_COLUMNS = (("status", "str"), ("error", "str"), ("fallen", "bool"), ("t_end", "float"),
               ("rows", "int"), ("saturated_steps", "int"), ("sensor_fault_count", "int"),
               ("metrics_note", "str"))  # fmt: skip
#: the columns of a search point
SEARCH_COLUMNS = (("search_limit", "float"), ("search_first_fail", "float"),
                  ("search_resolution", "float"), ("search_runs", "int"),
                  ("search_nonmonotone", "int"), ("search_outcome", "str"),
                  ("search_limit_impulse_Ns", "float"))  # fmt: skip
#: the estimator's final values, by the names of its log (NaN without them), for every robot:
#: the inertial estimator's parameters (up to 7 arm links; the paper robot's 3) and the
#: payload's (issue 25), for the report's estimated-against-true scatter
ESTIMATE_KEYS = (*(f"link{k}_dm" for k in range(1, 8)), "payload_mass", "payload_offset",
                 "body_dsx", "body_dsz")  # fmt: skip
ESTIMATE_COLUMNS = tuple(f"est.{k}" for k in ESTIMATE_KEYS)
#: the names before 0.3, when a 3D run's estimate had columns of its own (the same ones now)
ESTIMATE_KEYS_3D, ESTIMATE_COLUMNS_3D = ESTIMATE_KEYS, ESTIMATE_COLUMNS
#: the float metrics of a planar run's rows, and of a 3D run's (their plant entries'
#: ``sweep_metrics``)
FLOAT_METRICS, FLOAT_METRICS_3D = PLANTS["planar"].sweep_metrics, PLANTS["3d"].sweep_metrics
#: a 3D run's contact columns (its plant entry's ``sweep_columns``)
RUN_COLUMNS_3D = PLANTS["3d"].sweep_columns
#: wall-clock columns: not part of a point's result (they differ between identical runs)
TIMING_COLUMNS = (("run_time_s", "float"), ("mean_controller_step_us", "float"),
                  ("controller_first_ticks_ms", "float"), ("worker", "str"))  # fmt: skip


def metric_columns(base: dict) -> tuple[tuple[tuple[str, str], ...], tuple[str, ...]]:
    """The run columns ((name, kind), ...) and float metrics of the rows of a sweep over
    ``base`` (a scenario TOML dict, of any robot): every plant's run columns and its plant
    entry's (``sweep_columns``, ``sweep_metrics``), then the estimator's
    (:data:`ESTIMATE_COLUMNS`)."""
    entry = PLANTS[kind_of(base)]
    return RUN_COLUMNS + entry.sweep_columns, entry.sweep_metrics + ESTIMATE_COLUMNS


def _run(data: dict, name: str) -> dict[str, Any]:
    """Run one scenario TOML dict, of any robot: its run.json numbers
    (:func:`~twmm_wbc.sim.run.record.run_numbers`) as the row's columns (a metric the run
    does not have: NaN)."""
    sc = parse_scenario(data, name)
    numbers = run_numbers(run_scenario(sc, keep_rows=KEEP_ROWS))
    runs, floats = metric_columns(data)
    row: dict[str, Any] = {k: numbers.get(k) for k, _ in runs}
    row.update({k: _number(numbers.get(k)) for k in floats})
    row.update({k: numbers[k] for k, _ in TIMING_COLUMNS if k in numbers})
    return row


def _number(value) -> float:
    """A float metric's cell: NaN for a metric the run does not have (None)."""
    return math.nan if value is None else float(value)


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
