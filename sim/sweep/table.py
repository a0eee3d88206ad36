"""The rows of a sweep in Parquet: streamed as parts while it runs, one file at the end.

While the sweep runs, finished rows are written in small Parquet files ``parts/part-NNNNN.parquet``
(each written to a hidden name of its own and then linked to its part name, which is never
taken twice: a part is whole or absent and never replaces another; an interrupted or killed
sweep keeps every part written). :func:`consolidate` merges the parts and any earlier
``rows.parquet`` into ``rows.parquet``, one row per point (a point with more than one row keeps
the first written, :func:`first_rows`), sorted by point, and removes the parts. ``--resume``
reads the point numbers of both (:func:`done_points`) and runs only the others. One sweep at a
time writes into a folder (:mod:`.lock`).

The schema is fixed per spec (:func:`schema`): point, seed, the parameter columns, the run
columns and metrics, the search columns of a search, the timing columns.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import time
import uuid
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from .run_point import SEARCH_COLUMNS, TIMING_COLUMNS, metric_columns
from .spec import SweepSpec, expand

ROWS = "rows.parquet"
PARTS = "parts"
_TYPES = {"int": pa.int64(), "float": pa.float64(), "bool": pa.bool_(), "str": pa.string()}


def _kind(values: list) -> str:
    """The column kind of a parameter's values: bool, float (numbers), str, or json."""
    if all(isinstance(v, bool) for v in values):
        return "bool"
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return "float"
    if all(isinstance(v, str) for v in values):
        return "str"
    return "json"


def param_kinds(spec: SweepSpec) -> dict[str, str]:
    """Parameter column -> kind ("bool" | "float" | "str" | "json": a JSON text) over every
    point of ``spec``, in the order of the axes."""
    seen: dict[str, list] = {}
    for point in expand(spec):
        for k, v in point.params.items():
            seen.setdefault(k, []).append(v)
    return {k: _kind(v) for k, v in seen.items()}


def schema(spec: SweepSpec, kinds: dict[str, str] | None = None) -> pa.Schema:
    """The Arrow schema of the rows of ``spec``."""
    kinds = param_kinds(spec) if kinds is None else kinds
    fields = [pa.field("point", pa.int64()), pa.field("seed", pa.int64())]
    fields += [pa.field(k, pa.string() if v == "json" else _TYPES[v]) for k, v in kinds.items()]
    run_columns, float_metrics = metric_columns(spec.base)
    fields += [pa.field(k, _TYPES[t]) for k, t in run_columns]
    fields += [pa.field(k, pa.float64()) for k in float_metrics]
    if spec.search is not None:
        fields += [pa.field(k, _TYPES[t]) for k, t in SEARCH_COLUMNS]
    fields += [pa.field(k, _TYPES[t]) for k, t in TIMING_COLUMNS]
    meta = {"twmm_sweep": json.dumps({"name": spec.name, "size": spec.size})}
    return pa.schema(fields, metadata=meta)


def _cell(value: Any, typ: pa.DataType) -> Any:
    if value is None:
        return None
    if pa.types.is_string(typ) and not isinstance(value, str):
        return json.dumps(value, sort_keys=True)
    if pa.types.is_floating(typ):
        v = float(value)
        return None if math.isnan(v) else v
    return value


def to_table(rows: list[dict], sch: pa.Schema) -> pa.Table:
    """Rows (dicts; missing columns null, NaN as null) as a table of schema ``sch``."""
    cols = {f.name: [_cell(r.get(f.name), f.type) for r in rows] for f in sch}
    return pa.table(cols, schema=sch)


def _staged(table: pa.Table, path: Path) -> Path:
    """``table`` written to a hidden file of its own next to ``path``; its path."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}.tmp")
    try:
        pq.write_table(table, tmp)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    return tmp


def _write_atomic(table: pa.Table, path: Path) -> None:
    """Write ``table`` to ``path``, replacing it whole (never half-written)."""
    tmp = _staged(table, path)
    try:
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def _write_new(table: pa.Table, path: Path) -> bool:
    """Write ``table`` to ``path`` whole if no file has that name; False (nothing written)
    if one has."""
    tmp = _staged(table, path)
    try:
        os.link(tmp, path)  # fails if the name is taken, unlike a rename
    except FileExistsError:
        return False
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
    return True


def _part_number(path: Path) -> int:
    return int(path.stem.split("-")[1])


class RowWriter:
    """Collects rows and writes them as parts (every ``every_rows`` rows or ``every_s``
    seconds, and on :meth:`flush`). A part takes the next free number: a part number another
    writer has taken meanwhile is skipped, never written over.

    Args:
        folder: the sweep's output folder; sch: :func:`schema`; every_rows, every_s: how
            often a part is written.
    """

    def __init__(self, folder: Path, sch: pa.Schema, every_rows: int = 50, every_s: float = 5.0):
        self.parts = Path(folder) / PARTS
        self.parts.mkdir(parents=True, exist_ok=True)
        self.schema = sch
        self.every_rows, self.every_s = every_rows, every_s
        self.buffer: list[dict] = []
        self.written = 0
        self._last = time.monotonic()
        self._next = 1 + max(map(_part_number, self.parts.glob("part-*.parquet")), default=-1)

    def add(self, row: dict) -> None:
        """Buffer a row; write a part if it is time."""
        self.buffer.append(row)
        if len(self.buffer) >= self.every_rows or time.monotonic() - self._last >= self.every_s:
            self.flush()

    def flush(self) -> None:
        """Write the buffered rows as one part (nothing when there are none)."""
        self._last = time.monotonic()
        if not self.buffer:
            return
        part = to_table(self.buffer, self.schema)
        while not _write_new(part, self.parts / f"part-{self._next:05d}.parquet"):
            self._next += 1
        self._next += 1
        self.written += len(self.buffer)
        self.buffer = []


def _files(folder: Path) -> list[Path]:
    """rows.parquet, then the parts in the order they were written."""
    folder = Path(folder)
    parts = (folder / PARTS).glob("part-*.parquet") if (folder / PARTS).is_dir() else []
    files = sorted(parts, key=_part_number)
    return ([folder / ROWS] if (folder / ROWS).is_file() else []) + files


def first_rows(table: pa.Table) -> tuple[pa.Table, list[int]]:
    """One row per point, sorted by point: of a point's rows the first in ``table``'s order
    (the first written, in the order of :func:`_files`) is kept.

    Args:
        table: rows in the order they were written.

    Returns:
        The rows kept, and the points that had more than one row (sorted).
    """
    points = table.column("point").to_numpy(zero_copy_only=False)
    unique, first, counts = np.unique(points, return_index=True, return_counts=True)
    return table.take(first), [int(p) for p in unique[counts > 1]]


def read_rows(folder: Path, sch: pa.Schema | None = None) -> pa.Table:
    """Every point's row written so far (rows.parquet and the parts; one row per point, see
    :func:`first_rows`), sorted by point.

    Args:
        folder: the sweep's output folder; sch: cast to this schema (None: the files').
    """
    return _merged(folder, sch)[0]


def _merged(folder: Path, sch: pa.Schema | None) -> tuple[pa.Table, list[int]]:
    """:func:`first_rows` of every file of ``folder``."""
    tables = [pq.read_table(f) for f in _files(folder)]
    if not tables:
        if sch is None:
            raise FileNotFoundError(f"no rows in {folder}")
        return sch.empty_table(), []
    return first_rows(pa.concat_tables([t.cast(sch) if sch is not None else t for t in tables]))


def done_points(folder: Path) -> set[int]:
    """The point numbers with a row in ``folder``."""
    out: set[int] = set()
    for f in _files(folder):
        out.update(pq.read_table(f, columns=["point"]).column("point").to_pylist())
    return out


def consolidate(folder: Path, sch: pa.Schema) -> tuple[pa.Table, list[int]]:
    """Merge rows.parquet and the parts into rows.parquet, one row per point (a point's first
    row written; :func:`first_rows`), sorted by point; remove the parts.

    Returns:
        The merged table, and the points that had more than one row (their later rows are
        not kept).
    """
    folder = Path(folder)
    table, dups = _merged(folder, sch)
    _write_atomic(table, folder / ROWS)
    for f in _files(folder)[1:] if (folder / ROWS).is_file() else []:
        if f.name != ROWS:
            f.unlink()
    with contextlib.suppress(OSError):
        (folder / PARTS).rmdir()
    return table, dups
