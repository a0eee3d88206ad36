"""The ``twmm`` command line: one module per subcommand, and the entry point.

- :mod:`.app`: :func:`main`, the parser with its subcommands (:data:`~.app.COMMANDS`) and the
  error handling (one line ``twmm: error: ...``, exit status 2);
- :mod:`.model`: ``twmm model`` (the 3D robot's report: :mod:`.model3d`; their text helpers:
  :mod:`.tables`); :mod:`.run`: ``twmm run``, which hands a scenario to its robot's runner
  (:mod:`.run_planar`, :mod:`.run3d`) and runs the job by :mod:`.execute`; :mod:`.compare`:
  ``twmm compare``; :mod:`.bench`: ``twmm bench`` (the options; the benchmarks are
  :mod:`twmm_wbc.sim.bench`);
- :mod:`.common`: what run and compare share, among it the mapping of ``--controller`` /
  ``--cog`` / ``--backend`` to controller options (:func:`~.common.controller_overrides`).

The console script ``twmm`` is :func:`main`; ``python -m twmm_wbc.sim.cli`` runs it too.
"""

from .app import COMMANDS, PROG, UsageError, build_parser, main
from .model import STATIC_PITCH_LABEL, model_report

__all__ = ["COMMANDS", "PROG", "STATIC_PITCH_LABEL", "UsageError", "build_parser", "main",
           "model_report"]  # fmt: skip
