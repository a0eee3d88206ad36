"""``twmm bench``: time the controller, the plant and their Pinocchio floor.

The options are shared with ``bench/bench_plant.py``, which runs ``twmm bench``. The benchmarks
themselves are the package :mod:`twmm_wbc.sim.bench`, imported only when the command runs.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from twmm_wbc.errors import TwmmInputError


def _positive_int(text: str) -> int:
    """Parse ``--rounds``: an integer >= 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {n}")
    return n


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``twmm bench`` to its parser."""
    parser.add_argument(
        "--quick", action="store_true", help="few rounds and calls (a smoke run, ~1 s)"
    )
    parser.add_argument("--json", metavar="FILE", help="also write the numbers to FILE as JSON")
    parser.add_argument(
        "--rounds",
        type=_positive_int,
        metavar="N",
        help="timed rounds per benchmark (default 20, or 3 with --quick)",
    )


def check_output_path(path: str | None) -> None:
    """Check, before any timing, that the ``--json`` file can be written.

    Args:
        path: the ``--json`` value, or None (nothing to check).

    Raises:
        TwmmInputError: ``path`` is a directory, or its folder is missing or not writable.
    """
    if path is None:
        return
    p = Path(path)
    if p.is_dir():
        raise TwmmInputError(f"--json: {str(p)!r} is a directory; give a file name")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise TwmmInputError(f"--json: directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise TwmmInputError(f"--json: directory {str(parent)!r} is not writable")


def run(args: argparse.Namespace) -> int:
    """Run the benchmarks: write ``--json``, print the table; return 0.

    Raises:
        TwmmInputError: the ``--json`` file cannot be written there (checked before any
            timing), or writing it failed (e.g. a full disk).
    """
    from ..bench import format_report, write_json
    from ..bench import run as run_benchmarks
    from ..run.logio import write_reason

    check_output_path(args.json)
    report = run_benchmarks(quick=args.quick, rounds=args.rounds)
    if args.json is not None:
        try:
            write_json(report, args.json)
        except OSError as exc:  # e.g. a full disk: the temporary file is gone already
            raise TwmmInputError(f"--json: cannot write {args.json}: {write_reason(exc)}") from None
    print(format_report(report))
    return 0
