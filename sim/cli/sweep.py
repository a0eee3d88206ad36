"""``twmm sweep SPEC.toml``: a scenario over a grid / Monte Carlo draw of its keys, on Dask.

Writes into ``--out`` (default ``sweeps/<name>-<timestamp>``, or its first free ``-2``, ``-3``,
...): ``sweep.json`` (the spec and
its base scenario, to check a ``--resume`` against), ``rows.parquet`` (one row per point),
``report.html``, ``survival.png``, ``metrics.png``, ``heatmap.png`` (a 2-D grid) and
``worst/point-N.toml``. The spec is validated, every point of it, before anything starts: bad
input exits 2 naming the key path and leaves nothing behind. While the sweep runs the finished
rows are written as Parquet parts (``parts/``); an interrupted sweep keeps them and
``--resume`` runs only the missing points. The folder is locked while a sweep runs in it
(``sweep.lock``): a second sweep on it exits 2 at once. The sweep itself is
:func:`twmm_wbc.sim.sweep.session.run_sweep`; this module reads the options and says what came
of it. Guide: docs/sweeps.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from twmm_wbc.errors import TwmmInputError

from ..hosts import check_host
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
    p.add_argument("--dashboard-host", metavar="HOST", default=None,
                   help="the interface the LocalCluster's Dask dashboard listens on (default "
                        "127.0.0.1, this machine only; 0.0.0.0: every interface)")  # fmt: skip
    p.add_argument("--out", metavar="DIR",
                   help="output folder (default sweeps/<name>-<timestamp>, or its first free "
                        "-2, -3, ...); one sweep at a time: a second sweep on it is "
                        "refused")  # fmt: skip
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


def _cluster_options(args: argparse.Namespace) -> tuple[int, str | None]:
    """The LocalCluster's workers and dashboard host, checked against --scheduler.

    Raises:
        TwmmInputError: --workers or --dashboard-host with --scheduler, a number of workers
            out of range, a host that is not a host name or address.
    """
    for given, option in ((args.workers, "--workers"), (args.dashboard_host, "--dashboard-host")):
        if args.scheduler is not None and given is not None:
            raise TwmmInputError(f"{option}: a scheduler's workers and dashboard are started "
                                 f"with Dask's commands; give {option} or --scheduler, not "
                                 "both")  # fmt: skip
    workers = 2 if args.workers is None else args.workers
    if not 1 <= workers <= 256:
        raise TwmmInputError(f"--workers: expected 1 to 256 worker processes, got {workers}")
    host = args.dashboard_host
    if host is not None:
        check_host(host, "--dashboard-host")
    return workers, host


def run(args: argparse.Namespace) -> int:
    """Run the sweep; print where its outputs are. Returns the exit status.

    Raises:
        TwmmInputError: missing packages, a bad spec or option, an existing --out without
            --resume, an --out in use by another sweep, an unreachable scheduler, a write
            error.
        KeyboardInterrupt: Ctrl-C or a stop signal, as a
            :class:`~twmm_wbc.sim.sweep.session.SweepInterrupted` whose ``detail()`` says
            what was kept and how to continue (:func:`~.app.main` prints it, exit 130).
    """
    _need_dependencies()
    from ..hosts import LOCALHOST
    from ..sweep.lock import check_free
    from ..sweep.session import SweepInterrupted, run_sweep
    from ..sweep.spec import load_spec

    spec = load_spec(args.spec)
    workers, host = _cluster_options(args)
    if args.resume and not args.out:
        raise TwmmInputError("--resume: give the --out folder of the sweep to continue")
    out = Path(args.out) if args.out else default_out(spec.name, "sweeps")
    if not args.resume:
        if out.is_dir():
            check_free(out)  # "in use by another sweep" says more than "exists"
        check_out(out)
    try:
        result = run_sweep(spec, out, resume=args.resume, next_free=not args.out,
                           scheduler=args.scheduler, workers=workers,
                           dashboard_host=host or LOCALHOST, report=not args.no_report)  # fmt: skip
    except SweepInterrupted as exc:
        exc.resume_command = f"twmm sweep {args.spec} --out {exc.out} --resume"
        raise
    if result.duplicates:
        shown = ", ".join(map(str, result.duplicates[:10]))
        more = ", ..." if len(result.duplicates) > 10 else ""
        print(f"{spec.name}: {len(result.duplicates)} points had more than one row ({shown}"
              f"{more}); the first written of each is kept", file=sys.stderr)  # fmt: skip
    line = f"{spec.name}: {result.rows.num_rows} points"
    info = result.report
    if info is not None:
        counts = ", ".join(f"{k} {v}" for k, v in sorted(info["counts"].items()))
        if spec.search is None:
            line += f" ({counts}); survival {info['survival']:.3f}"
        else:
            found = ", ".join(f"{k} {v}" for k, v in sorted(info["search_outcomes"].items()))
            line += f" ({counts}); search limits: {found or 'none'}"
    print(f"{line}; {result.wall_time:.1f} s -> {result.out}")
    return 0
