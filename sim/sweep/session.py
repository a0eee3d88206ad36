"""One sweep run into its output folder: the folder's lock, the cluster, the rows, the report.

:func:`run_sweep` is what ``twmm sweep`` runs (sim/cli/sweep.py reads the options and prints
the outcome) and what a script or a test calls in-process. The folder is locked for the whole
run (:mod:`.lock`): a second sweep on it is refused at once. Ctrl-C (KeyboardInterrupt) and a
stop signal are never swallowed here: the rows finished are kept as parts (a new folder with
none is removed) and a :class:`SweepInterrupted` saying so is raised; only the command line
turns it into an exit status.
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import pyarrow as pa

from twmm_wbc.errors import TwmmInputError

from ..run.logio import claim_folder, write_reason
from . import table
from .execute import LOCALHOST, connect, run_points, warm_up_workers
from .lock import OutLock, check_free
from .spec import SweepSpec, expand

#: the record of a sweep in its folder (what a resume is checked against)
RECORD = "sweep.json"
#: what to install for the dashboard's pages
BOKEH_HINT = "its pages need bokeh>=3.1: pip install 'twmm-wbc[sweep]'"


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C or a stop signal ended a sweep; what it kept.

    Args:
        out: the output folder; kept: the rows this run wrote (as parts) before it ended;
        removed: whether the folder, new and without rows, was removed; signum: the stop
            signal's number (None: Ctrl-C).

    Attributes:
        resume_command: the command that continues the sweep, for :meth:`detail` (the
            command line sets it; None: "--resume with the same --out").
    """

    def __init__(self, out: Path, kept: int, removed: bool, signum: int | None = None):
        super().__init__(out, kept)
        self.out, self.kept, self.removed, self.signum = out, kept, removed, signum
        self.resume_command: str | None = None

    def detail(self) -> str:
        """What was kept, for one line: ``nothing was written`` or ``N more rows kept in OUT;
        continue with: COMMAND``."""
        if self.removed:
            return "nothing was written"
        how = self.resume_command or f"--resume with --out {self.out}"
        return f"{self.kept} more rows kept in {self.out}; continue with: {how}"

    def __str__(self) -> str:
        return self.detail()


@dataclass
class SweepResult:
    """What a sweep run did.

    Attributes:
        out: the output folder; rows: every point's row (rows.parquet), sorted by point;
        ran: the points run now; done_before: those that had a row before (a resume);
        duplicates: the points that had more than one row (only the first written is kept);
        wall_time: the run's wall time [s]; report: the report's summary (None: not
        written).
    """

    out: Path
    rows: pa.Table
    ran: int
    done_before: int
    duplicates: list[int]
    wall_time: float
    report: dict | None


def record(spec: SweepSpec) -> dict:
    """What ``sweep.json`` holds: the spec, its base scenario and its size."""
    return {"spec": spec.source, "base": spec.base, "size": spec.size}


def check_resume(out: Path, spec: SweepSpec) -> None:
    """Check that ``out`` holds a sweep of ``spec`` (its ``sweep.json``).

    Raises:
        TwmmInputError: no sweep.json in ``out``, or one of another spec or base scenario.
    """
    path = out / RECORD
    if not path.is_file():
        raise TwmmInputError(f"--resume: {out} holds no sweep (no {RECORD}); give its --out")
    if json.loads(path.read_text()) != json.loads(json.dumps(record(spec))):
        raise TwmmInputError(
            f"--resume: the sweep in {out} was run from another spec or base scenario; "
            "give the same spec, or a new --out"
        )


def _create(out: Path, next_free: bool) -> Path:
    """Create the new output folder ``out`` (and its parents), or with ``next_free`` the first
    free one of ``out``, ``<out>-2``, ... (:func:`~twmm_wbc.sim.run.logio.claim_folder`); the folder
    created.

    Raises:
        TwmmInputError: it exists (in use by another sweep, or left by one), or cannot be
            created.
    """
    try:
        return claim_folder(out, next_free=next_free)
    except FileExistsError:
        check_free(out)
        raise TwmmInputError(f"--out: {out} exists already; give a new folder") from None
    except OSError as exc:
        raise _write_error(exc, out) from None


def _write_error(exc: OSError, out: Path) -> TwmmInputError:
    """The one-line error of a write into ``out`` that failed (a full disk, ...)."""
    return TwmmInputError(f"--out: cannot write {exc.filename or out}: {write_reason(exc)}")


def _connect(scheduler: str | None, workers: int, dashboard_host: str):
    """:func:`~.execute.connect`, its errors as input errors naming the option."""
    try:
        return connect(scheduler, workers, dashboard_host=dashboard_host)
    except OSError as exc:
        if scheduler is not None:
            raise TwmmInputError(f"--scheduler: cannot reach {scheduler}: {exc}") from None
        raise TwmmInputError(f"--dashboard-host: cannot serve the dashboard on "
                             f"{dashboard_host!r}: {exc.strerror or exc}") from None  # fmt: skip


def run_sweep(spec: SweepSpec, out: Path, *, resume: bool = False, next_free: bool = False,
              scheduler: str | None = None, workers: int = 2, dashboard_host: str = LOCALHOST,
              report: bool = True, log: TextIO | None = None) -> SweepResult:  # fmt: skip
    """Run ``spec``'s points (a resume: those without a row) into ``out``; consolidate the
    rows; write the report.

    Args:
        spec: the sweep; out: its output folder (new, or a resume's).
        resume: continue the sweep in ``out`` (checked against its sweep.json).
        next_free: a new sweep whose ``out`` exists takes the first free ``<out>-2``, ... (a
            default name another sweep took first; else the existing ``out`` is an error).
        scheduler: an outside Dask scheduler's address (None: a LocalCluster of ``workers``
            processes, its dashboard on ``dashboard_host``).
        report: write report.html, the PNGs and worst/ (False: the rows only).
        log: where the dashboard's address, the points to run and the progress bar go
            (None: stderr).

    Returns:
        What was run and kept (``out``: the folder written).

    Raises:
        TwmmInputError: ``out`` exists (a new sweep), holds no sweep of ``spec`` (a resume),
            is in use by another sweep, or cannot be written; the scheduler cannot be
            reached; the dashboard cannot listen on ``dashboard_host``.
        SweepInterrupted: Ctrl-C or a stop signal (a KeyboardInterrupt): the rows written
            are kept, a new folder without any is removed.
    """
    log = sys.stderr if log is None else log
    if resume:
        check_resume(out, spec)
    else:
        out = _create(out, next_free)
    writer = None
    t0 = time.perf_counter()
    try:
        with OutLock(out):
            if not resume:
                (out / RECORD).write_text(json.dumps(record(spec), indent=1) + "\n")
            done = table.done_points(out) if resume else set()
            todo = [p for p in expand(spec) if p.index not in done]
            writer = table.RowWriter(out, table.schema(spec))
            with _connect(scheduler, workers, dashboard_host) as cluster:
                _say_start(cluster, scheduler is None, spec, len(todo), len(done), out, log)
                if todo:
                    warm_up_workers(cluster.client)
                run_points(cluster.client, todo, writer.add, spec.name, progress=log)
                writer.flush()
            rows, duplicates = table.consolidate(out, writer.schema)
            wall = time.perf_counter() - t0
            info = _write_report(spec, rows, out, wall) if report else None
    except KeyboardInterrupt as exc:
        raise _interrupted(exc, out, writer, created=not resume) from None
    except OSError as exc:
        _remove_if_empty(out, writer, created=not resume)
        raise _write_error(exc, out) from None
    except BaseException:
        _remove_if_empty(out, writer, created=not resume)
        raise
    return SweepResult(out, rows, len(todo), len(done), duplicates, wall, info)


def _say_start(cluster, local: bool, spec: SweepSpec, todo: int, done: int, out: Path,
               log: TextIO) -> None:  # fmt: skip
    """The two lines a sweep starts with: the dashboard's address, the points to run."""
    shown = cluster.dashboard
    if shown is None and local:
        shown = f"not served ({BOKEH_HINT})"
    print(f"dask dashboard: {shown or 'not served'}", file=log)
    print(f"{spec.name}: {todo} of {spec.size} points to run ({done} done) -> {out}", file=log)


def _write_report(spec: SweepSpec, rows: pa.Table, out: Path, wall: float) -> dict:
    """:func:`~.report.write_report` (imported here: it needs matplotlib)."""
    from .report import write_report

    return write_report(spec, rows, out, wall_time=wall)


def _remove_if_empty(out: Path, writer, created: bool) -> bool:
    """Remove ``out`` if this run created it and wrote no row into it; whether it did."""
    if created and (writer is None or writer.written == 0):
        shutil.rmtree(out, ignore_errors=True)
        return True
    return False


def _interrupted(exc: KeyboardInterrupt, out: Path, writer, created: bool) -> SweepInterrupted:
    """Keep the rows finished (or remove a new folder with none); the exception to raise."""
    if writer is not None:
        try:
            writer.flush()
        except OSError:
            pass  # the parts written are kept; the rows of this one are lost
    removed = _remove_if_empty(out, writer, created)
    return SweepInterrupted(out, 0 if writer is None else writer.written, removed,
                            getattr(exc, "signum", None))  # fmt: skip
