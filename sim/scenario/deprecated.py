"""The 3D names of the scenario schema before 0.3, kept for one release.

Every scenario file, on the sagittal plant or a 3D one, is read by
:func:`~.parse.parse_scenario` into one :class:`~.parse.Scenario` (README.md, "Scenario
files" and "3D scenarios"; the tables in :mod:`.tables`, the commands in
:mod:`.commands` and :mod:`.controlled`). ``Scenario3D`` and
:func:`parse_scenario3d` are deprecated names of those; the others are re-exported from
where they live now.
"""

from __future__ import annotations

from pathlib import Path

from twmm_wbc.deprecated import warn_renamed

from .commands import ARM_GRAVITY_HOLD
from .parse import Scenario, is_3d, parse_scenario
from .tables import EQUILIBRIUM, spatial_limits

#: (``Scenario3D``, deprecated, is served by the module's ``__getattr__``)
__all__ = ["ARM_GRAVITY_HOLD", "EQUILIBRIUM", "is_3d", "parse_scenario3d", "spatial_limits"]


def __getattr__(name: str):
    """``Scenario3D``: the deprecated name of :class:`~.parse.Scenario` (0.3: one scenario
    class for every robot; removed after 0.3)."""
    if name == "Scenario3D":
        warn_renamed("sim.scenario3d.Scenario3D", "sim.scenario.parse.Scenario")
        return Scenario
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def parse_scenario3d(data: dict, name: str = "scenario", base: Path | None = None) -> Scenario:
    """Deprecated: :func:`~.parse.parse_scenario`, which reads every scenario (removed
    after 0.3)."""
    warn_renamed("sim.scenario3d.parse_scenario3d", "sim.scenario.parse.parse_scenario")
    return parse_scenario(data, name, base)
