"""Scenario files: the schema and its parser (:mod:`.parse`), one parser per table, the
commands' signals, the ranges of every number, the robots by name.

``twmm_wbc.sim.scenario`` was the parser's module before 0.3.0: its names still resolve here for
one release, with a ``DeprecationWarning`` (:func:`twmm_wbc.old_paths.package_getattr`); the
parser is :mod:`.parse` now.
"""

from twmm_wbc.old_paths import package_getattr

__getattr__ = package_getattr(__name__)
