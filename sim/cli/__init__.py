"""The ``twmm`` command line: one module per subcommand, and the entry point.

- :mod:`.app`: :func:`main`, the parser with its subcommands (:data:`~.app.COMMANDS`) and the
  error handling (one line ``twmm: error: ...``, exit status 2);
- :mod:`.model`: ``twmm model``, for every robot (the reports' text: :mod:`.tables`);
  :mod:`.run`: ``twmm run``, one run job for every scenario, run and written by
  :mod:`.execute`; :mod:`.compare`: ``twmm compare``; :mod:`.bench`: ``twmm bench`` (the
  options; the benchmarks are :mod:`twmm_wbc.sim.bench`);
- :mod:`.common`: what run and compare share, among it the controller flags, which set a
  scenario's ``[controller]`` keys for every robot (:func:`~.common.apply_controller_flags`),
  and the one summary line (:func:`~.common.summary_line`).

The console script ``twmm`` is :func:`main`; ``python -m twmm_wbc.sim.cli`` runs it too.
"""

from .app import COMMANDS, PROG, UsageError, build_parser, main
from .model import STATIC_PITCH_LABEL, model_report

__all__ = ["COMMANDS", "PROG", "STATIC_PITCH_LABEL", "UsageError", "build_parser", "main",
           "model_report"]  # fmt: skip
