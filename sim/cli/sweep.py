"""``twmm sweep SPEC.toml``: a scenario over a grid / Monte Carlo draw of its keys, on Dask.

Writes into ``--out`` (default ``sweeps/<name>-<timestamp>``): ``sweep.json`` (the spec and
its base scenario, to check a ``--resume`` against), ``rows.parquet`` (one row per point),
``report.html``, ``survival.png``, ``metrics.png``, ``heatmap.png`` (a 2-D grid) and
``worst/point-N.toml``. The spec is validated, every point of it, before anything starts: bad
input exits 2 naming the key path and leaves nothing behind. While the sweep runs the finished
rows are written as Parquet parts (``parts/``); an interrupted sweep keeps them and
``--resume`` runs only the missing points. Guide: docs/sweeps.md.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import json
import shutil
import sys
import time
from collections.abc import Iterator
from pathlib import Path

from twmm_wbc.errors import TwmmInputError

from .common import check_out, default_out

INSTALL_HINT = "pip install 'twmm-wbc[sweep]'"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``twmm sweep`` to its parser."""
    p.add_argument("spec", help="a sweep spec TOML file (see docs/sweeps.md)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a Dask scheduler's address, e.g. tcp://host:8786 (default: a LocalCluster)",
    )
    p.add_argument("--workers", metavar="N", type=int, default=None,
                   help="LocalCluster worker processes (default 2)")  # fmt: skip
    p.add_argument(
        "--out",
        metavar="DIR",
        help="output folder (default sweeps/<name>-<timestamp>, or its first free -2, -3, ...)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the sweep in --out: run only the points without a row",
    )
    p.add_argument("--no-report", action="store_true", help="write the rows only")


def _need_dependencies() -> None:
    missing = []
    for mod in ("dask", "distributed", "pyarrow"):
        try:
            __import__(mod)
        except ImportError:
            missing.append(mod)
    if missing:
        raise TwmmInputError(
            f"twmm sweep needs {', '.join(missing)} (not installed): {INSTALL_HINT}"
        )


def _record(spec) -> dict:
    return {"spec": spec.source, "base": spec.base, "size": spec.size}


def _check_resume(out: Path, spec) -> None:
    record = out / "sweep.json"
    if not record.is_file():
        raise TwmmInputError(f"--resume: {out} holds no sweep (no sweep.json); give its --out")
    old = json.loads(record.read_text())
    if old != json.loads(json.dumps(_record(spec))):
        raise TwmmInputError(
            f"--resume: the sweep in {out} was run from another spec or base scenario; "
            "give the same spec, or a new --out"
        )


def run(args: argparse.Namespace) -> int:
    """Run the sweep; print where its outputs are. Returns the exit status.

    Raises:
        TwmmInputError: missing packages, a bad spec or option, an existing --out without
            --resume, an unreachable scheduler, a write error.
    """
    _need_dependencies()
    from ..sweep.spec import expand, load_spec

    spec = load_spec(args.spec)
    if args.scheduler is not None and args.workers is not None:
        raise TwmmInputError("--workers: a scheduler's workers are started with dask-worker; "
                             "give --workers or --scheduler, not both")  # fmt: skip
    workers = 2 if args.workers is None else args.workers
    if not 1 <= workers <= 256:
        raise TwmmInputError(f"--workers: expected 1 to 256 worker processes, got {workers}")
    if args.resume and not args.out:
        raise TwmmInputError("--resume: give the --out folder of the sweep to continue")
    out = Path(args.out) if args.out else default_out(spec.name, "sweeps")
    if args.resume:
        _check_resume(out, spec)
    else:
        check_out(out)
    from ..logio import claim_folder
    from ..sweep import table
    from ..sweep.execute import connect, run_points, warm_up_workers

    sch = table.schema(spec)
    done = table.done_points(out) if args.resume else set()
    todo = [p for p in expand(spec) if p.index not in done]
    try:
        cluster = connect(args.scheduler, workers)
    except OSError as exc:
        raise TwmmInputError(f"--scheduler: cannot reach {args.scheduler}: {exc}") from None
    created = not args.resume
    t0 = time.perf_counter()
    writer = None
    with cluster:
        dash = cluster.dashboard
        if dash is not None and importlib.util.find_spec("bokeh") is None:
            dash += " (its pages need bokeh>=3.1: pip install bokeh)"
        print(f"dask dashboard: {dash or 'not served'}", file=sys.stderr)
        try:
            if created:  # a default name another sweep took first: the next free one
                out = claim_folder(out, next_free=not args.out)
                (out / "sweep.json").write_text(json.dumps(_record(spec), indent=1) + "\n")
            writer = table.RowWriter(out, sch)
            print(f"{spec.name}: {len(todo)} of {spec.size} points to run "
                  f"({len(done)} done) -> {out}", file=sys.stderr)  # fmt: skip
            if todo:
                warm_up_workers(cluster.client)
            run_points(cluster.client, todo, writer.add, spec.name)
            writer.flush()
        except KeyboardInterrupt as exc:
            return _interrupted(exc, out, writer, created, spec, args)
        except OSError as exc:
            raise _write_error(exc, out) from None
    with _writing_out(out):
        rows = table.consolidate(out, sch)
    wall = time.perf_counter() - t0
    line = f"{spec.name}: {rows.num_rows} points"
    if not args.no_report:
        from ..sweep.report import write_report

        with _writing_out(out):
            info = write_report(spec, rows, out, wall_time=wall)
        counts = ", ".join(f"{k} {v}" for k, v in sorted(info["counts"].items()))
        if spec.search is None:
            line += f" ({counts}); survival {info['survival']:.3f}"
        else:
            found = ", ".join(f"{k} {v}" for k, v in sorted(info["search_outcomes"].items()))
            line += f" ({counts}); search limits: {found or 'none'}"
    print(f"{line}; {wall:.1f} s -> {out}")
    return 0


def _write_error(exc: OSError, out: Path) -> TwmmInputError:
    """The one-line error of a write into ``out`` that failed (a full disk, ...)."""
    from ..logio import write_reason

    return TwmmInputError(f"--out: cannot write {exc.filename or out}: {write_reason(exc)}")


@contextlib.contextmanager
def _writing_out(out: Path) -> Iterator[None]:
    """An OSError inside (the rows, the report) is the one-line error of ``--out``."""
    try:
        yield
    except OSError as exc:
        raise _write_error(exc, out) from None


def _interrupted(exc: KeyboardInterrupt, out: Path, writer, created: bool, spec, args) -> int:
    """Ctrl-C / SIGTERM: keep the finished rows (or remove a new folder with none)."""
    kept = 0
    if writer is not None:
        try:
            writer.flush()
        except OSError:
            pass
        kept = writer.written
    signum = getattr(exc, "signum", None)
    what = "interrupted" if signum is None else "stopped"
    if created and kept == 0:
        shutil.rmtree(out, ignore_errors=True)
        print(f"twmm: {what}; nothing was written", file=sys.stderr)
    else:
        print(f"twmm: {what}; {kept} more rows kept in {out}; continue with: twmm sweep "
              f"{args.spec} --out {out} --resume", file=sys.stderr)  # fmt: skip
    return 130 if signum is None else 128 + signum
