"""Micro-benchmarks behind ``twmm bench`` and ``bench/bench_plant.py``.

Every benchmark is timed over several rounds with :func:`time.perf_counter`, the rounds of all
benchmarks interleaved; the report gives the median and the minimum time per call over the
rounds. The package has no command line (that is :mod:`twmm_wbc.sim.cli.bench`):

- :mod:`.framework`: what a benchmark is (:class:`Benchmark`, :class:`Case`) and how it is timed
  (:func:`time_interleaved`, :class:`Result`, the loops' wrappers);
- :mod:`.cases`: the list :data:`BENCHMARKS`, with the factories in one module per layer, each
  for every robot: :mod:`.cases_controller`, :mod:`.cases_loop` and :mod:`.cases_plant`;
- :mod:`.report`: the report dict, its text table (:func:`format_report`) and JSON file
  (:func:`write_json`);
- :mod:`.suite`: :func:`run`, one run of them all.

The numbers are for people: nothing here asserts a time.
"""

from .cases import BENCHMARKS
from .framework import BenchContext, Benchmark, Case, Result, time_interleaved
from .report import RATIOS, format_report, make_report, write_json
from .suite import run

__all__ = [
    "BENCHMARKS",
    "RATIOS",
    "BenchContext",
    "Benchmark",
    "Case",
    "Result",
    "format_report",
    "make_report",
    "run",
    "time_interleaved",
    "write_json",
]
