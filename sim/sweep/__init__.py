"""Robustness sweeps: one scenario run over a grid or a Monte Carlo draw of its keys, on Dask.

A sweep spec (TOML, :mod:`.spec`) names a base scenario and axes over its keys by dotted path;
:func:`.spec.expand` turns it into points, each a complete scenario TOML dict and a seed.
:mod:`.execute` runs the points in Dask workers (in-process, numba compiled once per worker)
and :mod:`.table` streams one row per point into Parquet; :mod:`.search` bisects a key per
point (e.g. the largest push that is survived); :mod:`.report` writes report.html, PNGs and
the worst cases as scenario files (its labels' units: :mod:`.units`). :mod:`.session` runs one
sweep into its output folder, which :mod:`.lock` keeps to one sweep at a time. Guide:
docs/sweeps.md.

The modules that need Dask or pyarrow import them themselves: :mod:`.spec` and :mod:`.search`
need neither.
"""
