"""One benchmark run: the shared context, the cases, the interleaved timing, the report."""

from __future__ import annotations

from collections.abc import Sequence

from twmm_wbc.errors import TwmmInputError

from .cases import BENCHMARKS
from .framework import BenchContext, Benchmark, time_interleaved
from .report import make_report


def run(
    quick: bool = False,
    rounds: int | None = None,
    benchmarks: Sequence[Benchmark] | None = None,
) -> dict:
    """Run the benchmarks and return the report (the dict that ``--json`` writes).

    Args:
        quick: few rounds and calls (a smoke run).
        rounds: timed rounds per benchmark (None: 20, or 3 if ``quick``).
        benchmarks: the benchmarks to run (None: :data:`~.cases.BENCHMARKS`).

    Returns:
        The report of :func:`~.report.make_report`.

    Raises:
        TwmmInputError: ``rounds`` is not an integer >= 1.
    """
    rounds = (3 if quick else 20) if rounds is None else rounds
    if not isinstance(rounds, int) or isinstance(rounds, bool) or rounds < 1:
        raise TwmmInputError(f"rounds: must be an integer >= 1, got {rounds!r}")
    ctx = BenchContext.default()
    cases = []
    skipped = {}
    for b in BENCHMARKS if benchmarks is None else benchmarks:
        case = b.make(ctx, quick)
        if case is None:  # an optional peer that is not installed
            skipped[b.name] = b.description
            continue
        cases.append((b, case))
    results = time_interleaved(cases, rounds)
    return make_report(results, quick, rounds, skipped)
