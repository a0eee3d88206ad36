"""The standard library's TOML reader on every supported Python: ``tomllib`` (3.11+) or its
backport ``tomli`` (3.10, a dependency there), under one name.

Every module that reads TOML (presets, scenarios, sweep specs) imports it from here, so the
version check is written once.
"""

from __future__ import annotations

import sys

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised by .ci/run's Python 3.10 job
    import tomli as tomllib

__all__ = ["tomllib"]
